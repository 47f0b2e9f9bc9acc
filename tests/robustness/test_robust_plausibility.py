"""Category "exit 0 on bad input or a silently wrong result": physical limits shared by render and
estimate (one place), sizes, metadata of another pair, an empty sweep, edited case files."""

import json

import pytest

from colorshift import limits
from colorshift.errors import InputError
from robust_helpers import ROOT, SMALL, cli, one_line_error

SMOKE = ROOT / "scenes" / "smoke.toml"


def _scene(**camera):
    return {"camera": {"depth_m": 5.0, "range_m": 2.0, **camera},
            "objects": [{"kind": "plane", "size_m": [4.0, 4.0]}]}


def test_render_and_estimate_share_one_depth_limit():
    from colorshift.estimator.geometry import Camera
    from colorshift.sim.scene.spec import check_scene_dict

    hi = limits.CAMERA_DEPTH_M[1]
    check_scene_dict(_scene(depth_m=hi))
    Camera(depth_m=hi, width=4, height=4, fov_deg=60)
    for bad in (hi * 1.001, 1e6):
        with pytest.raises(InputError, match="camera.depth_m"):
            check_scene_dict(_scene(depth_m=bad))
        with pytest.raises(InputError, match="camera depth"):
            Camera(depth_m=bad, width=4, height=4, fov_deg=60)


def test_range_beyond_the_optics_is_refused():
    from colorshift.sim.scene.spec import check_scene_dict

    check_scene_dict(_scene(range_m=limits.RANGE_M[1]))
    with pytest.raises(InputError, match="camera.range_m"):
        check_scene_dict(_scene(range_m=limits.RANGE_M[1] + 1))


@pytest.mark.parametrize("size", [[-30.0, 30.0], [0.0, 5.0], [30.0, 1e9]])
def test_a_sand_bed_or_plane_of_impossible_size_is_refused(size):
    from colorshift.sim.scene.spec import check_scene_dict

    for kind in ("sand", "plane"):
        raw = _scene()
        raw["objects"] = [{"kind": kind, "size_m": size, **({"depth_m": 8.0} if kind == "sand" else {})}]
        with pytest.raises(InputError, match="size_m"):
            check_scene_dict(raw)


def test_render_cli_refuses_a_depth_of_a_million_metres(tmp_path):
    code, _, err = cli("render", SMOKE, "--out", tmp_path / "o", "--set", "camera.depth_m=1e6")
    one_line_error(code, err, match="camera.depth_m")


@pytest.fixture(scope="module")
def two_pairs(tmp_path_factory):
    root = tmp_path_factory.mktemp("pairs")
    over = sum((["--set", s] for s in SMALL), [])
    for name, depth in (("a", "5"), ("b", "9")):
        code, _, err = cli("render", SMOKE, "--out", root / name, "--quiet", *over, "--set", f"camera.depth_m={depth}")
        assert code == 0, err
    return root / "a", root / "b"


def test_estimate_refuses_the_metadata_of_another_render(tmp_path, two_pairs):
    a, b = two_pairs
    code, _, err = cli("estimate", "--unfiltered", a / "unfiltered.png", "--filtered", a / "filtered.png",
                       "--meta", b / "meta.json", "--method", "beer-lambert", "--out", tmp_path / "e", "--quiet")
    one_line_error(code, err, match="different image")
    # negative control: its own metadata works
    code, _, err = cli("estimate", "--unfiltered", a / "unfiltered.png", "--filtered", a / "filtered.png",
                       "--meta", a / "meta.json", "--method", "beer-lambert", "--out", tmp_path / "ok", "--quiet",
                       "--no-figures")
    assert code == 0, err


def test_estimate_refuses_metadata_of_another_size(tmp_path, two_pairs):
    a, _ = two_pairs
    meta = json.loads((a / "meta.json").read_text())
    meta["camera"]["width"] = 32
    meta["camera"].pop("K", None)
    meta["camera"].pop("camera_to_world", None)
    m = tmp_path / "meta.json"
    m.write_text(json.dumps(meta))
    code, _, err = cli("estimate", "--unfiltered", a / "unfiltered.png", "--filtered", a / "filtered.png",
                       "--meta", m, "--method", "beer-lambert", "--out", tmp_path / "e", "--quiet")
    one_line_error(code, err)


def test_an_empty_sweep_spec_is_refused(tmp_path):
    spec = tmp_path / "empty.toml"
    spec.write_text("# nothing\n")
    code, _, err = cli("validate", spec, "--out", tmp_path / "o", "--quiet")
    one_line_error(code, err, match="is empty")
