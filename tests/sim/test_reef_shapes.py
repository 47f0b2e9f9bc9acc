"""The reef generators (colorshift.sim.scene.shapes): seeded, watertight, bounded, and ground truth
that is the geometry's own ray-cast distance."""

from pathlib import Path

import numpy as np
import pytest
import trimesh

from colorshift.errors import InputError
from colorshift.sim.scene import geometry
from colorshift.sim.scene.shapes import SCHEMAS
from colorshift.sim.scene.shapes.base import merge
from colorshift.sim.scene.spec import check_scene_dict, load_scene

ROOT = Path(__file__).resolve().parents[2]
CAMERA = {"depth_m": 5.0, "range_m": 2.0}
#: One small example of every kind (budgets kept small so the fast suite stays fast).
EXAMPLES = {
    "massive-coral": {"base_m": [0.0, 2.0, 5.0], "max_faces": 5120},
    "branching-coral": {"base_m": [0.0, 2.0, 5.0], "levels": 3, "max_faces": 4000},
    "plate-coral": {"base_m": [0.0, 2.0, 5.0], "tilt_deg": 60.0, "max_faces": 5248},
    "encrusting-coral": {"base_m": [0.0, 2.0, 5.0], "tilt_deg": 90.0, "max_faces": 1280},
    "fractal-rock": {"base_m": [0.0, 2.0, 5.0], "max_faces": 5120},
    "rubble": {"center_m": [0.0, 2.0], "depth_m": 5.0, "count": 12, "max_faces": 4000},
    "ripples": {"depth_m": 5.5, "size_m": [2.0, 2.0], "center_m": [0.0, 1.5], "max_faces": 20000},
    "colonies": {"base_m": [0.0, 2.0, 5.3], "area_m": [0.6, 0.6], "count": 4, "max_faces": 6000},
    "nursery-tree": {"base_m": [0.6, 2.5, 5.6], "height_m": 1.0, "arms": 1, "fragments_per_arm": 2,
                     "arm_length_m": 0.6, "max_faces": 7200},
}
SOLIDS = [k for k in SCHEMAS if k != "ripples"]


def _obj(kind, **extra):
    raw = {"camera": CAMERA, "objects": [{"kind": kind, **EXAMPLES[kind], **extra}]}
    return check_scene_dict(raw)["objects"][0]


def _mesh(kind, **extra):
    parts = geometry.build(_obj(kind, **extra), CAMERA)
    assert len(parts) == 1 or kind in ("colonies", "nursery-tree")   # a part per colony, or per piece
    return merge([p.mesh for p in parts])


def test_every_kind_has_an_example():
    assert set(EXAMPLES) == set(SCHEMAS)


@pytest.mark.parametrize("kind", list(SCHEMAS))
def test_same_seed_same_vertices_other_seed_other_vertices(kind):
    a, b = _mesh(kind, seed=7), _mesh(kind, seed=7)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
    c = _mesh(kind, seed=8)
    assert c.vertices.shape != a.vertices.shape or not np.array_equal(a.vertices, c.vertices)


@pytest.mark.parametrize("kind", SOLIDS)
def test_solids_are_watertight_outward_and_shadeable(kind):
    m = _mesh(kind, seed=3)
    assert m.is_watertight
    assert m.volume > 0                                      # faces wound outwards
    n = np.linalg.norm(np.asarray(m.vertex_normals), axis=1)
    assert np.all(np.isfinite(n)) and np.all(n > 0.5)        # every vertex has a normal to shade with
    # Negative control: the same mesh with one face taken out is not watertight.
    assert not trimesh.Trimesh(m.vertices, m.faces[1:], process=False).is_watertight


def test_ripples_are_an_open_height_field_facing_up():
    m = _mesh("ripples", seed=3)
    assert np.all(m.face_normals[:, 2] > 0)
    assert np.all(m.vertices[:, 2] < 0)


@pytest.mark.parametrize("kind", list(SCHEMAS))
def test_face_count_is_bounded_by_max_faces(kind):
    for budget in (EXAMPLES[kind]["max_faces"], EXAMPLES[kind]["max_faces"] // 3):
        try:
            m = _mesh(kind, max_faces=budget)
        except InputError:
            continue                      # refused budgets are tested below
        assert 0 < len(m.faces) <= budget
    small, big = _mesh(kind, max_faces=EXAMPLES[kind]["max_faces"] // 3), _mesh(kind)
    assert len(small.faces) <= len(big.faces)


@pytest.mark.parametrize("kind, match", [("plate-coral", "too small"), ("branching-coral", "too small"),
                                         ("rubble", "too small"), ("ripples", "quarter wavelength"),
                                         ("colonies", "too small for count"), ("nursery-tree", "too small")])
def test_a_budget_too_small_is_refused_in_one_line(kind, match):
    with pytest.raises(InputError, match=match):
        _mesh(kind, max_faces=20)


def test_anchor_moves_the_object_with_the_camera():
    obj = _obj("fractal-rock", anchor_m=[2.0, 5.0], seed=1)
    here = geometry.build(obj, CAMERA)[0].mesh
    moved = geometry.build(obj, {"depth_m": 6.5, "range_m": 3.0})[0].mesh
    assert np.allclose(moved.vertices - here.vertices, [0.0, 1.0, -1.5])
    plain = geometry.build({**obj, "anchor_m": None}, {"depth_m": 6.5, "range_m": 3.0})[0].mesh
    assert np.array_equal(plain.vertices, here.vertices)


def test_wall_fine_relief_leaves_old_walls_unchanged():
    raw = {"camera": CAMERA, "objects": [{"kind": "wall", "width_m": 2.0, "cell_m": 0.1, "seed": 4}]}
    wall = check_scene_dict(raw)["objects"][0]
    old = geometry.build(wall, CAMERA)[0].mesh
    assert np.array_equal(old.vertices, geometry.build({**wall, "fine_relief_m": 0.0}, CAMERA)[0].mesh.vertices)
    rough = geometry.build({**wall, "fine_relief_m": 0.02}, CAMERA)[0].mesh
    dy = rough.vertices[:, 1] - old.vertices[:, 1]
    assert 0.005 < np.std(dy) < 0.05 and np.array_equal(rough.vertices[:, [0, 2]], old.vertices[:, [0, 2]])


def _tiny_reef():
    objects = [{"kind": k, **EXAMPLES[k], "seed": i + 1} for i, k in enumerate(SCHEMAS)]
    objects[0]["base_m"] = [-0.5, 2.2, 5.3]
    objects[1]["base_m"] = [0.5, 1.8, 5.4]
    objects[2]["base_m"] = [0.0, 2.4, 4.8]
    objects[3]["base_m"] = [-0.7, 2.6, 4.7]
    objects[4]["base_m"] = [0.8, 2.5, 5.0]
    raw = {"camera": {**CAMERA, "width": 24, "height": 16, "fov_deg": 60.0, "pitch_deg": -10.0,
                      "filters": ["flip4-dive"]},
           "render": {"integrator": "analytic"}, "isp": {"noise": False}, "objects": objects}
    return check_scene_dict(raw)


def _ray_cast(mesh, origin, dirs):
    """First-hit distance of each ray (inf: none), Moller-Trumbore in float64 over every triangle."""
    tri = np.asarray(mesh.vertices, dtype=float)[np.asarray(mesh.faces)]
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    s = origin - v0
    q = np.cross(s, e1)
    out = np.full(len(dirs), np.inf)
    for i, d in enumerate(dirs):
        p = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, p)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            u = np.einsum("ij,ij->i", s, p) * inv
            v = (q @ d) * inv
            t = np.einsum("ij,ij->i", e2, q) * inv
        ok = (np.abs(det) > 1e-15) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-6)
        if ok.any():
            out[i] = t[ok].min()
    return out


def test_ground_truth_range_is_the_ray_cast_distance_on_the_reef_geometry():
    """The renderer's range AOV (analytic integrator: Mitsuba's ray_intersect at pixel centres) equals
    the distance trimesh's own ray cast finds on the generated meshes, to float32 precision."""
    from colorshift.sim.render.render import render
    from colorshift.sim.scene.resolve import resolve

    resolved = resolve(_tiny_reef())
    gt = render(resolved, progress=False).ground_truth
    union = trimesh.util.concatenate([sm.part.mesh for sm in resolved.meshes])
    d = resolved.pose.ray_directions().reshape(-1, 3)
    o = np.asarray(resolved.pose.origin, dtype=float)
    t = _ray_cast(union, o, d)
    hit = np.isfinite(t)
    valid = gt["valid"].reshape(-1) == 1.0
    assert hit.mean() > 0.6                                  # the reef fills most of the view
    agree = valid == hit
    assert agree.mean() >= 0.99                              # at most a grazing silhouette ray differs
    both = valid & hit
    r = gt["range"].reshape(-1).astype(float)
    err = np.abs(r[both] - t[both])
    assert err.max() <= 4e-6 * t[both].max()                 # float32: 2^-23 relative, a few ulps
    # Negative control: the same comparison against the meshes moved 1 mm fails.
    shifted = union.copy()
    shifted.apply_translation([0.0, 0.001, 0.0])
    t2 = _ray_cast(shifted, o, d)
    both2 = both & np.isfinite(t2)
    assert np.abs(r[both2] - t2[both2]).max() > 100 * 4e-6 * t[both].max()


@pytest.mark.parametrize("path", sorted((ROOT / "scenes" / "families").glob("*.toml")), ids=lambda p: p.name)
def test_family_scenes_are_reef_geometry_that_follows_the_camera(path):
    from colorshift.sim.scene.resolve import resolve

    spec = load_scene(path, ["camera.width=8", "camera.height=6"])
    kinds = {o["kind"] for o in spec["objects"]}
    assert kinds & set(SCHEMAS)
    assert all(o["anchor_m"] is not None for o in spec["objects"])
    deeper = load_scene(path, ["camera.width=8", "camera.height=6", f"camera.depth_m={spec['camera']['depth_m'] + 2}"])
    a, b = resolve(spec), resolve(deeper)
    za = min(float(sm.part.mesh.vertices[:, 2].min()) for sm in a.meshes)
    zb = min(float(sm.part.mesh.vertices[:, 2].min()) for sm in b.meshes)
    assert zb == pytest.approx(za - 2.0)


# ---- colony fields (kind = "colonies") ----------------------------------------------------------

def _wall_with_colonies(*, on="face", base_y=1.98, area=(0.8, 0.6), count=30, seed=5, relief=0.03):
    """A wall 2 m away (the surface named "face"; rough unless relief = 0) and a colony field
    growing out of it towards the camera."""
    raw = {"camera": CAMERA, "objects": [
        {"kind": "wall", "name": "face", "width_m": 1.2, "top_depth_m": 4.5, "bottom_depth_m": 5.5,
         "cell_m": 0.02, "relief_m": relief, "fine_relief_m": 2 * relief / 3, "ridges": 0, "seed": 2},
        {"kind": "colonies", "name": "field", "on": on, "base_m": [0.0, base_y, 5.0], "tilt_deg": 90.0,
         "area_m": list(area), "count": count, "median_diameter_m": 0.06, "max_faces": 400 * count, "seed": seed}]}
    spec = check_scene_dict(raw)
    wall = geometry.build(spec["objects"][0], CAMERA)
    surfaces = {"face": np.concatenate([p.mesh.vertices for p in wall])}
    return wall[0].mesh, [p.mesh for p in geometry.build(spec["objects"][1], CAMERA, surfaces=surfaces)]


def test_colonies_are_set_down_on_a_flat_face_from_a_plane_behind_it():
    _, colonies = _wall_with_colonies(base_y=2.2, relief=0.0)     # field plane 20 cm behind the face at y = 2
    assert len(colonies) >= 20
    for c in colonies:
        y = np.asarray(c.vertices)[:, 1]
        # The foot on the face: its squeezed layer, or a plate's stalk rooted 1 cm x scale into it.
        assert 2.0 - 1e-3 <= y.max() <= 2.0 + 5e-3
        assert y.min() < 2.0 - 1e-4                               # the colony in front of it
    # Negative control: without "on" the field stays on its plane, buried behind the face.
    _, buried = _wall_with_colonies(on="", base_y=2.2, relief=0.0)
    assert all(np.asarray(c.vertices)[:, 1].max() > 2.19 for c in buried)


def test_colonies_on_a_rough_face_reach_its_relief_and_stand_out_of_it():
    wall, colonies = _wall_with_colonies()
    w = np.asarray(wall.vertices)
    assert len(colonies) >= 20
    for c in colonies:
        v = np.asarray(c.vertices)
        x, z = v[:, 0].mean(), v[:, 2].mean()
        r = 0.5 * max(np.ptp(v[:, 0]), np.ptp(v[:, 2]))
        under = w[np.hypot(w[:, 0] - x, w[:, 2] - z) <= r, 1]     # the relief behind the colony
        assert v[:, 1].max() >= under.min() - 1e-3                # no gap: its foot reaches the relief
        assert v[:, 1].min() < np.median(under)                  # not sunk into it


def test_colonies_with_no_surface_under_them_are_left_out():
    wall, colonies = _wall_with_colonies(area=(3.0, 0.6), count=60)      # twice as wide as the wall
    xs = [float(np.asarray(c.vertices)[:, 0].mean()) for c in colonies]
    assert max(np.abs(xs)) < 0.6 + 0.05 and 10 < len(colonies) < 60


def test_colonies_on_no_earlier_object_is_refused_in_one_line():
    wall = {"kind": "wall", "name": "face", "width_m": 1.0, "cell_m": 0.1}
    field = {"kind": "colonies", "on": "face", "base_m": [0.0, 2.0, 5.0]}
    check_scene_dict({"camera": CAMERA, "objects": [wall, field]})            # named before it: accepted
    for objects in ([field], [field, wall], [{**wall, "name": "wall"}, field]):
        with pytest.raises(InputError, match=r"objects\.\d\.on = 'face' names no earlier object") as e:
            check_scene_dict({"camera": CAMERA, "objects": objects})
        assert "\n" not in str(e.value)
    # The geometry refuses it too (a spec built in code, not loaded from a file).
    obj = check_scene_dict({"camera": CAMERA, "objects": [{**field, "on": ""}]})["objects"][0]
    with pytest.raises(InputError, match="names no earlier object"):
        geometry.build({**obj, "on": "face"}, CAMERA, surfaces={"rock": np.zeros((3, 3))})


def test_colony_diameters_are_log_normal_with_the_stated_median_and_spread():
    from colorshift.sim.scene.shapes.colonies import _diameters

    n = 4000
    obj = {"count": n, "median_diameter_m": 0.12, "diameter_sigma": 0.5, "diameter_range_m": [1e-4, 100.0]}
    ln = np.log(_diameters(np.random.default_rng(3), obj))
    assert abs(np.median(ln) - np.log(0.12)) < 4 * 1.25 * 0.5 / np.sqrt(n)     # median's SE: 1.25 sigma / sqrt(n)
    assert abs(np.std(ln) - 0.5) < 4 * 0.5 / np.sqrt(2 * n)
    clipped = _diameters(np.random.default_rng(3), {**obj, "count": 500, "diameter_range_m": [0.1, 0.2]})
    assert clipped.min() >= 0.1 and clipped.max() <= 0.2


def test_mix_pattern_whole_gives_each_part_one_material_drawn_with_the_fractions():
    from colorshift.sim.scene import texture

    centroids, areas = np.random.default_rng(0).normal(size=(50, 3)), np.ones(50)
    picks = []
    for seed in range(400):
        m = texture.Mix(("a", "b"), (0.25, 0.75), 0.3, seed, pattern="whole")
        idx = texture.assign(centroids, areas, m)
        assert np.all(idx == idx[0])
        picks.append(idx[0])
    share = np.mean(np.asarray(picks) == 0)
    assert abs(share - 0.25) < 4 * np.sqrt(0.25 * 0.75 / 400)


# ---- coral nursery trees (kind = "nursery-tree") --------------------------------------------------

def test_a_nursery_tree_is_a_trunk_arms_lines_and_fragments_each_of_its_own_material():
    obj = _obj("nursery-tree", arms=3, fragments_per_arm=4, max_faces=40000, material="plastic-pipe-blue",
               fragment_materials=["coral-pavona", "coral-montipora"], line_material="webbing-yellow", seed=9)
    parts = geometry.build(obj, CAMERA)
    materials = [p.material for p in parts]
    assert materials.count("plastic-pipe-blue") == 1 + 3                 # the trunk and its arms
    assert materials.count("webbing-yellow") == 3 * 4                    # a line per fragment
    fragments = [p for p in parts if p.material in ("coral-pavona", "coral-montipora")]
    assert len(fragments) == 3 * 4 and {p.material for p in fragments} == {"coral-pavona", "coral-montipora"}
    assert all(p.mesh.is_watertight and p.mesh.volume > 0 for p in parts)
    # The trunk stands on base_m (depth 5.6) and rises height_m (its cap a radius beyond); the lowest
    # point is at most the longest line and the tallest fragment below the lowest arm (15 % up); a
    # branching coral's height_m is approximate: its branches reach at most 1.41 of it (0.7 per level).
    lo, hi = merge([p.mesh for p in parts]).bounds
    assert hi[2] == pytest.approx(-5.6 + 1.0 + 0.025)
    assert lo[2] >= -5.6 + 0.15 - 0.16 - 1.45 * 0.3
    for f in fragments:
        assert f.mesh.bounds[1][2] < -5.6 + 0.9 * 1.0                     # hung below the top arm
    # material_mix (fouling) replaces the pipes' material only, never a fragment's or a line's.
    from colorshift.sim.scene.resolve import _textured
    mixed = _textured(parts, {**obj, "material_mix": {"turf": 0.5, "limestone": 0.5}, "mix_pattern": "noise",
                              "patch_m": 0.05}, "", where="objects.0")
    names = {p.material for p in mixed}
    assert {"turf", "limestone"} <= names and "plastic-pipe-blue" not in names
    assert {"webbing-yellow", "coral-pavona", "coral-montipora"} <= names


@pytest.mark.parametrize("key, value, match", [
    ("fragment_materials", [], "at least one material"),
    ("line_length_range_m", [0.2, 0.1], "shortest, longest"),
    ("fragment_height_range_m", [0.0, 0.1], "smallest"),
])
def test_a_nursery_tree_refuses_bad_keys_in_one_line(key, value, match):
    with pytest.raises(InputError, match=match) as err:
        _mesh("nursery-tree", **{key: value})
    assert "\n" not in str(err.value)
