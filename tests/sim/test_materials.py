"""Measured material library, spatially varying materials (material_mix), the refracted sun disk."""

from pathlib import Path

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.sim import tables
from colorshift.sim.scene import material_library as lib
from colorshift.sim.scene import materials, texture
from colorshift.sim.scene.resolve import resolve
from colorshift.sim.scene.spec import check_scene_dict
from colorshift.sim.spectral import GRID_NM

ROOT = Path(__file__).resolve().parents[2]
DATA = sorted((ROOT / "sim" / "data" / "reflectance").glob("*.csv"))
HEADER_KEYS = ("quantity", "citation", "doi", "units", "provenance", "caveat")


def test_every_data_file_is_in_the_library_and_every_entry_has_a_file():
    stems = {p.stem for p in DATA}
    assert stems == {m.stem for m in lib.LIBRARY}
    assert len(lib.MEASURED) == len(set(lib.MEASURED)) >= 40


@pytest.mark.parametrize("path", DATA, ids=lambda p: p.stem)
def test_data_file_header_and_range(path):
    t = tables.load(f"reflectance/{path.stem}")
    for key in HEADER_KEYS:
        assert t.meta.get(key), f"{path.name}: no '# {key}:' line"
    assert "commit" in t.meta["provenance"] and "licence" in t.meta["provenance"]
    assert t.meta["doi"].startswith("10.") or "https://" in t.meta["doi"]
    assert "reflectance as a fraction" in t.meta["units"]
    assert any(w in t.meta["caveat"] for w in ("in water", "in air", "not stated", "not documented"))
    wl, r = np.asarray(t["wavelength_nm"]), np.asarray(t["reflectance"])
    assert wl[0] <= 400.0 and wl[-1] >= 700.0 and np.all(np.diff(wl) > 0)
    assert np.all(np.isfinite(r)) and r.min() >= 0.0 and r.max() <= 1.0


@pytest.mark.parametrize("name", lib.MEASURED)
def test_measured_spectrum_on_the_grid(name):
    rho = materials.reflectance(name)
    t = lib.table(name)
    wl, r = np.asarray(t["wavelength_nm"]), np.asarray(t["reflectance"])
    assert rho.shape == GRID_NM.shape and rho.min() >= 0 and rho.max() <= 1
    inside = (GRID_NM >= wl[0]) & (GRID_NM <= wl[-1])
    np.testing.assert_allclose(rho[inside], np.interp(GRID_NM[inside], wl, r))
    assert np.all(rho[GRID_NM < wl[0]] == r[0]) and np.all(rho[GRID_NM > wl[-1]] == r[-1])
    assert materials.describe(name)["citation"]


def test_a_short_or_out_of_range_table_is_refused():
    short = tables.Table("short", {}, {"wavelength_nm": np.array([450.0, 650.0]), "reflectance": np.array([0.1, 0.2])})
    with pytest.raises(InputError, match="cover 400-700"):
        lib.checked(short)
    bright = tables.Table("bright", {}, {"wavelength_nm": np.array([380.0, 720.0]), "reflectance": np.array([0.1, 1.2])})
    with pytest.raises(InputError, match=r"\[0, 1\]"):
        lib.checked(bright)


def test_old_names_keep_their_spectra_and_unknown_names_are_refused():
    assert np.allclose(materials.reflectance("grey18"), 0.18)
    assert materials.describe("coral")["kind"] == "modelled"
    with pytest.raises(InputError, match="did you mean|choose one of"):
        materials.reflectance("coral-inwatr")


def test_docs_list_every_material():
    text = (ROOT / "docs" / "materials.md").read_text()
    for name in lib.MEASURED:
        assert f"`{name}`" in text


def test_cli_lists_the_materials(run_cli):
    code, out, _ = run_cli("materials", "--kind", "measured")
    assert code == 0
    for name in lib.MEASURED:
        assert name in out


# -- material_mix --------------------------------------------------------------------------

def _sphere():
    import trimesh

    return trimesh.creation.icosphere(subdivisions=4, radius=1.0)


def test_mix_is_seeded_and_meets_the_fractions():
    mesh = _sphere()
    m = texture.mix({"turf": 3, "coral-inwater": 6, "reef-rock": 1}, patch_m=0.3, seed=7)
    a = texture.assign(mesh.triangles_center, mesh.area_faces, m)
    b = texture.assign(mesh.triangles_center, mesh.area_faces, m)
    c = texture.assign(mesh.triangles_center, mesh.area_faces, texture.mix(
        {"turf": 3, "coral-inwater": 6, "reef-rock": 1}, patch_m=0.3, seed=8))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    frac = np.bincount(a, weights=mesh.area_faces, minlength=3) / mesh.area
    assert np.all(np.abs(frac - np.array([0.3, 0.6, 0.1])) <= texture.FRACTION_TOLERANCE + 1e-9)


def _plane_points(n: int, pitch_m: float):
    """Centres and areas of an n x n grid of square cells (a flat wall as 'faces')."""
    yy, xx = np.mgrid[0:n, 0:n]
    pts = np.stack([xx.ravel() + 0.5, yy.ravel() + 0.5, np.zeros(n * n)], 1) * pitch_m
    return pts, np.full(n * n, pitch_m ** 2)


def test_dead_leaves_radii_follow_the_inverse_cube_law():
    rng = np.random.default_rng(0)
    r = texture.leaf_radii(rng, 200_000, 0.01, 0.5)
    assert r.min() >= 0.01 and r.max() <= 0.5
    # p(r) ~ r^-3: the count per octave falls 4x per octave (chi-square-free check: 5 sigma)
    c1, c2 = np.sum((r >= 0.01) & (r < 0.02)), np.sum((r >= 0.02) & (r < 0.04))
    assert abs(c1 / c2 - 4.0) < 5 * 4.0 * np.sqrt(1 / c1 + 1 / c2)


def test_dead_leaves_are_seeded_and_cover_every_face():
    pts, areas = _plane_points(96, 0.01)
    m = texture.mix({"turf": 1, "coral-inwater": 1, "reef-rock": 1}, patch_m=0.2, seed=3,
                    pattern="dead-leaves", patch_min_m=0.015)
    a, b = texture.assign(pts, areas, m), texture.assign(pts, areas, m)
    c = texture.assign(pts, areas, texture.mix({"turf": 1, "coral-inwater": 1, "reef-rock": 1}, patch_m=0.2,
                                               seed=4, pattern="dead-leaves", patch_min_m=0.015))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a.min() >= 0 and a.max() <= 2


def test_dead_leaves_meet_the_fractions_in_expectation():
    pts, areas = _plane_points(128, 0.01)
    fracs = []
    for seed in range(12):
        m = texture.mix({"turf": 3, "coral-inwater": 1}, patch_m=0.1, seed=seed, pattern="dead-leaves",
                        patch_min_m=0.01)
        fracs.append(np.mean(texture.assign(pts, areas, m) == 0))
    fracs = np.asarray(fracs)
    se = fracs.std(ddof=1) / np.sqrt(len(fracs))
    assert abs(fracs.mean() - 0.75) < max(4 * se, 0.01)


def test_dead_leaves_are_scale_invariant_where_noise_patches_are_not():
    """Lee, Mumford & Huang (2001): dead leaves with p(r) ~ r^-3 give a 1/f^2 power spectrum. A
    two-material texture on a flat grid, read as an image: its slope alpha is near 2; the
    noise-field pattern (the control) is much steeper (smooth patches with edges at one scale)."""
    from colorshift.validation import image_stats

    pts, areas = _plane_points(256, 0.01)

    def alpha(pattern):
        out = []
        for seed in range(4):
            m = texture.mix({"turf": 1, "sand-inwater": 1}, patch_m=0.64, seed=seed, pattern=pattern,
                            patch_min_m=0.02)
            out.append(image_stats.spectral_slope(texture.assign(pts, areas, m).reshape(256, 256).astype(float)))
        return float(np.mean(out))

    leaves, noise = alpha("dead-leaves"), alpha("noise")
    assert 1.8 <= leaves <= 2.5, leaves
    assert noise > 2.7, noise


@pytest.mark.parametrize("changes, match", [
    ({"mix_pattern": "voronoi"}, "mix_pattern"),
    ({"mix_pattern": "dead-leaves", "patch_m": 0.1, "patch_min_m": 0.2}, "patch_min_m"),
])
def test_a_bad_mix_pattern_is_refused_naming_the_key(changes, match):
    with pytest.raises(InputError, match=match):
        resolve(_mixed_scene(**changes))


def test_split_partitions_the_faces_and_keeps_the_normals():
    mesh = _sphere()
    parts = texture.split(mesh, texture.mix({"turf": 1, "sand-inwater": 1}, patch_m=0.5, seed=1))
    faces = np.sort(np.concatenate([f for _, _, f in parts]))
    assert np.array_equal(faces, np.arange(len(mesh.faces)))
    for sub, _, f in parts:
        np.testing.assert_allclose(sub.triangles, mesh.triangles[f])
        used = np.unique(np.asarray(mesh.faces)[f])
        np.testing.assert_allclose(sub.vertex_normals, mesh.vertex_normals[used], atol=1e-12)


def _mixed_scene(**obj):
    return check_scene_dict({"camera": {"depth_m": 5.0, "range_m": 2.0, "width": 16, "height": 9},
                             "objects": [{"kind": "wall", "material": "reef-rock", "cell_m": 0.2,
                                          "material_mix": {"coral-inwater": 0.5, "turf": 0.5}, **obj}]})


def test_a_mixed_object_is_one_object_with_several_materials():
    r = resolve(_mixed_scene())
    assert set(r.material_names) == {"coral-inwater", "turf"}
    assert len(r.meshes) == 2 and {sm.object_id for sm in r.meshes} == {1}
    r2 = resolve(_mixed_scene())
    assert all(np.array_equal(a.part.mesh.faces, b.part.mesh.faces) for a, b in zip(r.meshes, r2.meshes))


@pytest.mark.parametrize("mix, match", [({"coral-inwatr": 1.0}, "unknown material"),
                                        ({"turf": -1.0}, "positive weight"), ({}, "positive weight")])
def test_bad_material_mix_is_refused(mix, match):
    with pytest.raises(InputError, match=match):
        resolve(_mixed_scene(material_mix=mix))


# -- the refracted sun disk ----------------------------------------------------------------

def _refract(d_air_down, n):
    """Refract a downward travel direction at the flat surface z = 0 (air -> water)."""
    i = np.asarray(d_air_down, float) / np.linalg.norm(d_air_down)
    cos_i = -i[2]
    k = 1.0 / n
    cos_t = np.sqrt(1 - k * k * (1 - cos_i * cos_i))
    return k * i + (k * cos_i - cos_t) * np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize("zenith_deg", [0.0, 30.0, 60.0])
def test_refracted_disk_matches_snells_law(zenith_deg):
    from colorshift.sim.render.integrators.common import refracted_sun_disk

    n, r_air = 1.34, np.radians(0.2666)
    za, az = np.radians(zenith_deg), np.radians(20.0)
    to_sun_air = np.array([np.sin(za) * np.sin(az), np.sin(za) * np.cos(az), np.cos(za)])
    to_sun = -_refract(-to_sun_air, n)
    e_r, e_phi, a_r, a_phi, omega = refracted_sun_disk(to_sun=to_sun, half_angle_air_rad=r_air, refractive_index=n)
    # The disk's edge in air, refracted point by point, lies on the predicted ellipse.
    h = np.array([np.sin(az), np.cos(az), 0.0])
    er_air = np.cos(za) * h - np.sin(za) * np.array([0, 0, 1.0]) if zenith_deg else np.array([1.0, 0, 0])
    ephi_air = np.cross(to_sun_air, er_air)
    for t in np.linspace(0, 2 * np.pi, 13):
        edge_air = to_sun_air + r_air * (np.cos(t) * er_air + np.sin(t) * ephi_air)
        edge = -_refract(-edge_air / np.linalg.norm(edge_air), n)
        x, y = edge @ e_r / a_r, edge @ e_phi / a_phi
        # first order in the disk's size: at 60 deg the Snell map's curvature moves the near and
        # far edges by ~0.3 % of the semi-axis
        assert abs(x * x + y * y - 1.0) < 1e-2
    assert omega == pytest.approx(np.pi * a_r * a_phi)


def _disk_consts(zenith_deg, radius_deg):
    from colorshift.sim.render.variants import use_variant

    use_variant("auto")
    from colorshift.sim.render.integrators.common import SceneConstants

    za = np.radians(zenith_deg)
    tw = np.arcsin(np.sin(za) / 1.34)
    to_sun = np.array([0.0, np.sin(tw), np.cos(tw)])
    return SceneConstants(shape_ids=[0], material_of_shape=[0], object_of_shape=[1], origin=[0, 0, -5],
                          forward=[0, 1, 0], to_sun=to_sun, sun_travel=-to_sun, sun_sec=1 / np.cos(tw),
                          refractive_index=1.34, window_half_angle=np.arcsin(1 / 1.34),
                          sun_angular_radius_deg=radius_deg)


@pytest.mark.parametrize("zenith_deg", [0.0, 40.0])
def test_disk_weight_integrates_to_one_and_samples_fall_in_the_disk(zenith_deg):
    """Z-test: directions uniform in a cone of half-angle 2 a_r about the sun; the mean of the
    disk weight times the cone's solid angle must be 1 (sigma from the binomial count). Negative
    control: the unrefracted disk (solid angle pi r_air^2) fails the same test."""
    import drjit as dr
    import mitsuba as mi

    c = _disk_consts(zenith_deg, 0.2666)
    cone = 2.0 * max(c.sun_a_r, c.sun_a_phi)
    N = 200_000
    rng = np.random.default_rng(3)
    cos_t = 1 - rng.random(N) * (1 - np.cos(cone))
    phi = rng.random(N) * 2 * np.pi
    sin_t = np.sqrt(1 - cos_t**2)
    s0 = np.array([c.to_sun.x[0], c.to_sun.y[0], c.to_sun.z[0]])
    e1 = np.array([c.sun_e_r.x[0], c.sun_e_r.y[0], c.sun_e_r.z[0]])
    e2 = np.cross(s0, e1)
    d = (sin_t * np.cos(phi))[:, None] * e1 + (sin_t * np.sin(phi))[:, None] * e2 + cos_t[:, None] * s0
    w = np.asarray(c.sun_disk_weight(mi.Vector3f(*[mi.Float(d[:, i].astype(np.float32)) for i in range(3)])))
    cone_sr = 2 * np.pi * (1 - np.cos(cone))
    p = np.mean(w > 0)
    estimate = p * cone_sr / c.sun_disk_solid_angle_sr
    sigma = np.sqrt(p * (1 - p) / N) / p
    assert abs(estimate - 1.0) < 4 * sigma + 2e-3       # float32 directions: 2e-3 allowance
    wrong = p * cone_sr / (np.pi * np.radians(0.2666) ** 2)
    assert abs(wrong - 1.0) > 4 * sigma + 2e-3
    u = mi.Point2f(mi.Float(rng.random(1000).astype(np.float32)), mi.Float(rng.random(1000).astype(np.float32)))
    s = c.sample_sun(u)
    inside = np.asarray(c.sun_disk_weight(dr.normalize(s - 1e-4 * (s - c.to_sun))) > 0)
    assert inside.all()


def test_a_point_sun_has_no_disk():
    c = _disk_consts(30.0, 0.0)
    assert not c.sun_disk


@pytest.mark.slow
def test_a_mixed_wall_renders_with_a_per_face_material_map():
    from colorshift.sim.render.render import render

    spec = _mixed_scene(patch_m=0.3)
    spec["render"]["spp"] = 2
    res = render(resolve(spec), progress=False)
    valid = res.ground_truth["valid"] > 0
    mats = set(np.unique(res.ground_truth["material"][valid]).tolist())
    assert {0.0, 1.0} <= mats                       # both materials seen on the one wall
    assert set(np.unique(res.ground_truth["object_id"][valid]).tolist()) == {1.0}
