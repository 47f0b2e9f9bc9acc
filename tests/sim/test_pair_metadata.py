"""The one writer of pair metadata: what every producer writes reads back equal through the schema,
carries schema_version, and rebuilds the optics it describes."""

import json
from pathlib import Path

import numpy as np
import pytest

from colorshift import pinhole, seeds
from colorshift.metadata import SCHEMA_VERSION, PairMetadata, read_metadata

ROOT = Path(__file__).resolve().parents[2]


def _round_trips(meta_json: dict) -> PairMetadata:
    meta = PairMetadata.from_json(meta_json)
    assert PairMetadata.from_json(meta.to_json()) == meta
    assert meta.to_json() == meta_json          # the writers hand out exactly the schema's dict
    assert meta_json["schema_version"] == SCHEMA_VERSION
    return meta


def _check_camera(meta: PairMetadata) -> None:
    c = meta.camera
    K = pinhole.intrinsics(width=c.width, height=c.height, fov_deg=c.fov_deg, fov_axis=c.fov_axis)
    np.testing.assert_allclose(c.K, K)
    pose = np.asarray(c.camera_to_world)
    np.testing.assert_allclose(pose[:3, 3], c.origin_m)
    np.testing.assert_allclose(pose[:3, 2], c.forward)          # OpenCV z = optical axis
    assert c.origin_m == (0.0, 0.0, -c.depth_m)


def test_a_mitsuba_render_writes_schema_metadata(run_cli, tmp_path):
    out = tmp_path / "pair"
    code, _, err = run_cli("render", ROOT / "scenes" / "smoke.toml", "--out", out, "--quiet",
                           "--set", "camera.width=8", "--set", "camera.height=6", "--set", "render.spp=2")
    assert code == 0, err
    on_disk = json.loads((out / "meta.json").read_text())
    assert on_disk["schema_version"] == SCHEMA_VERSION and on_disk["schema"] == "colorshift.render/1"
    meta = read_metadata(out / "meta.json")
    assert PairMetadata.from_json(meta.to_json()) == meta and meta.to_json() == on_disk
    _check_camera(meta)
    assert meta.filters == ("flip4-dive", "flip4-deep") and meta.render.spp == 2
    assert set(meta.images) == {"unfiltered", "filtered", "filtered-flip4-dive", "filtered-flip4-deep"}
    for img in meta.images.values():
        assert (out / img.file).is_file() and (out / img.linear_file).is_file()
    assert meta.objects["1"].kind == "wall" and meta.timings_s["render_s"] > 0
    assert meta.isp.seed == 1 and meta.illumination.refractive_index == pytest.approx(1.34)


def test_analytic_pairs_write_schema_metadata():
    from colorshift.validation.cases.synthetic import plane_pair
    from colorshift.sim.camera.isp import ISPSettings

    linear = _round_trips(plane_pair(width=6, height=4, pitch_deg=10.0, azimuth_deg=20.0).meta)
    assert linear.isp is None and linear.images is None
    _check_camera(linear)
    np.testing.assert_allclose(linear.camera.forward, pinhole.forward_from_angles(20.0, 10.0))
    processed = _round_trips(plane_pair(width=6, height=4, isp=ISPSettings(bit_depth=16), seed=5).meta)
    assert processed.isp.seed == 5 and processed.images["filtered"].bit_depth == 16


@pytest.mark.parametrize("render", [{"integrator": "analytic"}, {"integrator": "beer-lambert", "spp": 2}],
                         ids=["fast", "rendered"])
def test_sweep_cases_write_schema_metadata(render):
    """Fast (analytic) and rendered sweep cases both go through the renderer's one writer."""
    from colorshift.sim.scene.spec import check_scene_dict
    from colorshift.validation.cases.render import image_case
    from colorshift.validation.cases.scene import scene_dict

    raw = scene_dict({"width": 8, "height": 6, "relief": False}, base=None, waters={}, isps={}, render=render)
    out = image_case(check_scene_dict(raw), seed=7, realisations=2)
    for i, (_, _, meta_json) in enumerate(out["realisations"]):
        meta = _round_trips(meta_json)
        _check_camera(meta)
        assert meta.filters == ("flip4-dive",) and meta.images["filtered"].filter == "flip4-dive"
        assert meta.isp.seed == seeds.derive(7, "noise", i)


def test_the_metadata_rebuilds_the_optics():
    """pair_metadata -> water_from_meta / illumination_from_meta give back the same optics."""
    from colorshift.validation.priors import illumination_from_meta, water_from_meta
    from colorshift.sim.light.illumination import illumination
    from colorshift.sim.pair_metadata import pair_metadata
    from colorshift.sim.water import water_body

    for w in (water_body("IB", temperature_c=27.55, salinity_psu=34.6).without_scattering(),
              water_body("custom", chlorophyll_mg_m3=0.5, cdom_a440_per_m=0.05),
              water_body("pure", salinity_psu=0.0)):
        il = illumination(sun_zenith_deg=40.0, sun_azimuth_deg=90.0, sky_enabled=False)
        meta = pair_metadata(sensitivity="Nikon 5100 (NPL)", filters=["flip4-deep"], water=w,
                             illumination=il, depth_m=3.0, fov_deg=60.0, width=4, height=3).to_json()
        w2 = water_from_meta(meta)
        np.testing.assert_allclose(w2.attenuation_per_m, w.attenuation_per_m, rtol=1e-12)
        il2 = illumination_from_meta(meta)
        np.testing.assert_allclose(il2.sun_underwater_irradiance_w_m2_nm,
                                   il.sun_underwater_irradiance_w_m2_nm, rtol=1e-12)
        assert not il2.has_sky


def test_estimate_refuses_a_hand_edited_meta_naming_the_field(run_cli, tmp_path):
    from PIL import Image

    from colorshift.validation.cases.synthetic import plane_pair
    from colorshift.sim.camera.isp import ISPSettings

    p = plane_pair(width=8, height=6, isp=ISPSettings())
    Image.fromarray(p.unfiltered).save(tmp_path / "u.png")
    Image.fromarray(p.filtered).save(tmp_path / "f.png")
    bad = dict(p.meta, camera={**p.meta["camera"], "depth_m": "deep"})
    (tmp_path / "meta.json").write_text(json.dumps(bad))
    code, _, err = run_cli("estimate", "--unfiltered", tmp_path / "u.png", "--filtered", tmp_path / "f.png",
                           "--meta", tmp_path / "meta.json", "--method", "beer-lambert",
                           "--out", tmp_path / "maps", "--quiet")
    assert code == 2 and "camera.depth_m = 'deep' is not a number" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "maps").exists()


@pytest.mark.slow
def test_dataset_samples_carry_schema_metadata_and_verify_names_a_bad_field(tmp_path, run_cli):
    from colorshift.validation import datasets

    spec = tmp_path / "tiny.toml"
    spec.write_text(f'name = "tiny"\nscene = "{ROOT / "scenes" / "smoke.toml"}"\nseed = 5\nsamples_per_point = 2\n'
                    '[set]\n"camera.width" = 8\n"camera.height" = 6\n"render.spp" = 2\n')
    out = tmp_path / "ds"
    datasets.generate(spec, out, workers=1, progress=False)
    ds = datasets.open(out, parts=())
    for s in ds:
        meta = _round_trips(s.meta)
        assert s.metadata == meta and meta.timings_s is None          # timings go to timing.json
        assert read_metadata(s.path / "meta.json") == meta
    assert datasets.verify(out) == []
    path = out / "samples" / "s000001" / "meta.json"
    path.write_text(path.read_text().replace('"schema_version": 1', '"schema_version": 7'))
    problems = [str(p) for p in datasets.verify(out)]
    assert "samples/s000001/meta.json: schema_version = 7 is newer than this colorshift reads (1); " \
           "upgrade colorshift to read it" in problems
