import json
from pathlib import Path

import numpy as np
import pytest

from colorshift import imageio

ROOT = Path(__file__).resolve().parents[2]


def test_render_writes_every_file_and_meta(run_cli, tmp_path):
    out = tmp_path / "pair"
    code, stdout, err = run_cli("render", ROOT / "scenes" / "smoke.toml", "--out", out, "--quiet",
                                "--set", "camera.width=32", "--set", "camera.height=18")
    assert code == 0, err
    names = {p.name for p in out.iterdir()}
    assert names == {"unfiltered.exr", "filtered.exr", "filtered-flip4-dive.exr", "filtered-flip4-deep.exr",
                     "unfiltered.png", "filtered.png", "filtered-flip4-dive.png", "filtered-flip4-deep.png",
                     "ground_truth.exr", "meta.json"}
    meta = json.loads((out / "meta.json").read_text())
    assert meta["camera"]["depth_m"] == 8.3 and meta["filters"] == ["flip4-dive", "flip4-deep"]
    assert meta["render"]["seed"] == 1 and "mitsuba" in meta["versions"]
    for key in ("unfiltered", "filtered", "filtered-flip4-deep"):
        assert meta["images"][key]["exposure_scale"] > 0
    gt = imageio.read_exr(out / "ground_truth.exr")
    assert set(gt) == {"range", "z", "depth", "sun_path", "path", "normal.X", "normal.Y", "normal.Z",
                       "object_id", "material", "valid"}
    v = gt["valid"] == 1
    assert set(np.unique(gt["valid"])) <= {0.0, 1.0} and v.mean() > 0.5
    assert np.all(gt["object_id"][v] == np.round(gt["object_id"][v])) and np.all(gt["object_id"][v] >= 1)
    assert np.all(gt["material"][~v] == -1) and np.all(gt["range"][~v] == 0)
    lin = imageio.read_exr_rgb(out / "filtered.exr")
    assert lin.shape == (18, 32, 3) and np.all(np.isfinite(lin))
    assert np.array_equal(lin, imageio.read_exr_rgb(out / "filtered-flip4-dive.exr"))
    # the alias is the first filter's file under a second name, not a second file
    assert (out / "filtered.exr").samefile(out / "filtered-flip4-dive.exr")
    assert (out / "filtered.png").samefile(out / "filtered-flip4-dive.png")
    assert not (out / "filtered-flip4-deep.exr").samefile(out / "filtered-flip4-dive.exr")
    png = imageio.read_image(out / "unfiltered.png")
    assert png.shape == (18, 32, 3) and png.dtype == np.uint8


def test_render_jpeg_and_16bit(run_cli, tmp_path):
    code, _, err = run_cli("render", ROOT / "scenes" / "smoke.toml", "--out", tmp_path / "j", "--quiet",
                           "--set", "camera.width=16", "--set", "camera.height=9", "--set", "isp.jpeg_quality=80")
    assert code == 0, err
    assert (tmp_path / "j" / "unfiltered.jpg").exists() and not (tmp_path / "j" / "unfiltered.png").exists()
    code, _, err = run_cli("render", ROOT / "scenes" / "smoke.toml", "--out", tmp_path / "r", "--quiet",
                           "--set", "camera.width=16", "--set", "camera.height=9", "--set", "isp.bit_depth=16",
                           "--set", 'isp.encoding="linear"')
    assert code == 0, err
    px = imageio.read_image(tmp_path / "r" / "filtered.png")
    assert px.dtype == np.uint16 and px.max() > 255


@pytest.mark.parametrize("args, match", [
    (["--set", "camera.depth_m=-2"], "below the surface"),
    (["--set", "camera.range_m=0"], "range to the target"),
    (["--set", "render.spp=0"], "render.spp"),
    (["--set", "camera.dpeth_m=3"], "did you mean 'depth_m'"),
    (["--set", "camera.yaw_deg=120"], "camera.yaw_deg = 120"),
    (["--set", "objects.0.kind=\"cube\""], "is not a kind"),
    (["--set", "objects.7.material=1"], "no object '7'"),
])
def test_render_bad_input_leaves_nothing(run_cli, tmp_path, args, match):
    out = tmp_path / "never"
    code, stdout, err = run_cli("render", ROOT / "scenes" / "smoke.toml", "--out", out, "--quiet", *args)
    assert code == 2
    assert match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
    assert [p for p in tmp_path.iterdir()] == []  # no temporary folder left either


def test_render_refuses_a_non_empty_out(run_cli, tmp_path):
    (tmp_path / "keep.txt").write_text("x")
    code, _, err = run_cli("render", ROOT / "scenes" / "smoke.toml", "--out", tmp_path, "--quiet")
    assert code == 2 and "--overwrite" in err
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


def test_render_missing_scene(run_cli, tmp_path):
    code, _, err = run_cli("render", tmp_path / "nope.toml", "--out", tmp_path / "o")
    assert code == 2 and "does not exist" in err
