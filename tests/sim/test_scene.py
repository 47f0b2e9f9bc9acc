"""Scene files: schema, overrides, geometry, and every bad input named by the issue."""

from pathlib import Path

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.sim.scene import geometry
from colorshift.sim.scene.docs import render_markdown
from colorshift.sim.scene.resolve import resolve
from colorshift.sim.scene.spec import apply_override, check_scene_dict, load_scene, parse_override

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "scenes").glob("*.toml")) + sorted((ROOT / "scenes" / "thesis").glob("*.toml"))


def _minimal(**camera):
    return {"camera": {"depth_m": 5.0, "range_m": 2.0, **camera},
            "objects": [{"kind": "plane", "size_m": [4.0, 4.0]}]}


def test_readme_is_generated_from_the_schema():
    assert (ROOT / "scenes" / "README.md").read_text() == render_markdown()


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_scenes_load_and_resolve(path):
    spec = load_scene(path)
    r = resolve(spec)
    assert r.meshes and r.reflectance.shape[1] == 471


def test_thesis_cases_are_the_five_of_the_thesis():
    cases = {(load_scene(p)["camera"]["depth_m"], load_scene(p)["camera"]["range_m"])
             for p in (ROOT / "scenes" / "thesis").glob("*.toml")}
    assert cases == {(8.3, 2.0), (10.0, 2.0), (8.3, 5.0), (5.0, 2.0), (5.0, 8.3)}
    for p in (ROOT / "scenes" / "thesis").glob("*.toml"):
        s = load_scene(p)
        assert s["water"]["temperature_c"] == 27.55 and s["water"]["salinity_psu"] == 34.60
        assert s["camera"]["filters"] == ["flip4-dive", "flip4-deep"]
        kinds = {o["kind"] for o in s["objects"]}
        assert {"wall", "coral", "line", "sand"} <= kinds


def test_defaults_are_filled_and_overrides_apply():
    spec = check_scene_dict(_minimal())
    assert spec["render"]["integrator"] == "full-transport" and spec["isp"]["bit_depth"] == 8
    raw = _minimal()
    for text in ("camera.depth_m=7.5", 'objects.0.material="grey18"', 'camera.filters=["flip4-deep"]',
                 "render.spp=3", "water.type=IB"):
        apply_override(raw, *parse_override(text))
    spec = check_scene_dict(raw)
    assert spec["camera"]["depth_m"] == 7.5 and spec["objects"][0]["material"] == "grey18"
    assert spec["camera"]["filters"] == ["flip4-deep"] and spec["render"]["spp"] == 3
    assert spec["water"]["type"] == "IB"


def test_geometry_is_seeded():
    cam = {"depth_m": 5.0, "range_m": 2.0}
    obj = check_scene_dict({"camera": cam, "objects": [{"kind": "coral", "center_m": [0, 1.8],
                                                        "depth_m": 5.0, "seed": 3}]})["objects"][0]
    a, b = geometry.build(obj, cam), geometry.build(obj, cam)
    assert np.array_equal(a[0].mesh.vertices, b[0].mesh.vertices)
    other = geometry.build({**obj, "seed": 4}, cam)
    assert not np.array_equal(a[0].mesh.vertices, other[0].mesh.vertices)


def test_user_mesh(tmp_path):
    import trimesh

    trimesh.creation.box(extents=[1, 1, 1]).export(tmp_path / "box.ply")
    raw = _minimal()
    raw["objects"] = [{"kind": "mesh", "file": "box.ply", "position_m": [0, 2, 5], "material": 0.3}]
    (tmp_path / "s.toml").write_text(
        "[camera]\ndepth_m = 5.0\nrange_m = 2.0\n[[objects]]\nkind = \"mesh\"\nfile = \"box.ply\"\n"
        "position_m = [0.0, 2.0, 5.0]\nmaterial = 0.3\n")
    r = resolve(load_scene(tmp_path / "s.toml"))
    assert len(r.meshes) == 1 and np.isclose(r.meshes[0].part.mesh.vertices[:, 2].max(), -4.5)


@pytest.mark.parametrize("mutate, match", [
    (lambda s: s["camera"].update(dpeth_m=3), "unknown key camera.dpeth_m .did you mean 'depth_m'"),
    (lambda s: s.update(camrea={}), r"unknown section \[camrea\] .did you mean 'camera'"),
    (lambda s: s["camera"].pop("range_m"), "missing required key camera.range_m"),
    (lambda s: s.pop("camera"), r"missing required section \[camera\]"),
    (lambda s: s["camera"].update(depth_m=-1.0), "camera must be below the surface"),
    (lambda s: s["camera"].update(depth_m=0.0), "camera must be below the surface"),
    (lambda s: s["camera"].update(range_m=0.0), "range to the target must be > 0"),
    (lambda s: s["camera"].update(range_m=-2.0), "range to the target must be > 0"),
    (lambda s: s.update(render={"spp": 0}), r"render.spp = 0 is outside the allowed range"),
    (lambda s: s.update(render={"spp": -4}), r"render.spp = -4 is outside"),
    (lambda s: s.update(render={"integrator": "path"}), "choose one of: full-transport"),
    (lambda s: s["objects"][0].update(kind="cube"), "is not a kind"),
    (lambda s: s["objects"][0].update(sise_m=[1, 1]), "did you mean 'size_m'"),
    (lambda s: s.update(water={"temperature_c": 50}), "water.temperature_c = 50 is outside"),
    (lambda s: s.update(isp={"jpeg_quality": 80, "bit_depth": 12}), "jpeg_quality needs"),
    (lambda s: s["camera"].update(filters=[]), "at least one filter"),
    (lambda s: s["camera"].update(width="wide"), "must be an integer"),
])
def test_bad_scene_input(mutate, match):
    raw = _minimal()
    mutate(raw)
    with pytest.raises(InputError, match=match):
        resolve(check_scene_dict(raw))


@pytest.mark.parametrize("mutate, match", [
    (lambda s: s["camera"].update(yaw_deg=89.0, pitch_deg=0.0, depth_m=5.0), None),  # still in front
    (lambda s: s["objects"][0].update(center_m=[0, 2, 0.5]), "above the surface"),
    (lambda s: s["camera"].update(sensitivity="GoPro"), "unknown camera"),
    (lambda s: s["camera"].update(filters=["flip4-shallow"]), "unknown filter"),
    (lambda s: s["objects"][0].update(material="coralline"), "unknown material"),
    (lambda s: s.update(sun={"enabled": False}, sky={"enabled": False}), "black"),
    (lambda s: s.update(objects=[]), "no \\[\\[objects\\]\\]"),
])
def test_bad_physics_or_geometry(mutate, match):
    raw = _minimal()
    mutate(raw)
    if match is None:
        resolve(check_scene_dict(raw))
        return
    with pytest.raises(InputError, match=match):
        resolve(check_scene_dict(raw))


def test_unreadable_mesh_and_files(tmp_path):
    (tmp_path / "broken.ply").write_text("this is not a mesh")
    (tmp_path / "s.toml").write_text("[camera]\ndepth_m = 5.0\nrange_m = 2.0\n[[objects]]\nkind = \"mesh\"\n"
                                     "file = \"broken.ply\"\nposition_m = [0.0, 2.0, 5.0]\n")
    with pytest.raises(InputError, match="cannot read mesh"):
        resolve(load_scene(tmp_path / "s.toml"))
    with pytest.raises(InputError, match="does not exist"):
        load_scene(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("[camera\ndepth_m = ")
    with pytest.raises(InputError, match="not valid TOML"):
        load_scene(tmp_path / "bad.toml")
    with pytest.raises(InputError, match="KEY.PATH=VALUE"):
        parse_override("camera.depth_m")


def test_csv_paths_resolve_next_to_the_scene_file(tmp_path, monkeypatch):
    (tmp_path / "refl.csv").write_text("wavelength_nm,reflectance\n360,0.2\n830,0.4\n")
    (tmp_path / "filt.csv").write_text("wavelength_nm,transmittance\n360,0.5\n830,0.9\n")
    (tmp_path / "s.toml").write_text('[camera]\ndepth_m = 5.0\nrange_m = 2.0\nfilters = ["filt.csv"]\n'
                                     '[[objects]]\nkind = "plane"\nsize_m = [2.0, 2.0]\nmaterial = "refl.csv"\n')
    monkeypatch.chdir(ROOT)  # not the scene's folder
    r = resolve(load_scene(tmp_path / "s.toml"))
    assert r.responses.image_names == ("none", "filt")
    assert np.isclose(r.reflectance[0][0], 0.2)
