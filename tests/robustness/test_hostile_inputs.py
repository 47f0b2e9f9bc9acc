"""Property-based: mutated scene dicts, sweep specs and pair metadata fed to the public entry
points either work or raise the project's InputError - never any other exception.

A mutation replaces the value at a random key path with a hostile value (NaN, infinities, huge
integers, wrong types, empty or nested containers, long text), deletes a key, or adds an unknown
one; up to three at once. Seeds: hypothesis's database is off and ``derandomize=True`` makes the
examples the same on every run (reproducible in CI); ``max_examples`` is stated per test.
"""

from __future__ import annotations

import copy
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from colorshift.errors import InputError

HOSTILE = st.one_of(
    st.sampled_from([None, math.nan, math.inf, -math.inf, 0, -1, 1e308, -1e308, 2 ** 70, 10 ** 300,
                     True, False, "", "x", "nan", "none", "../../etc/passwd", "\x00", [], {}, [1, 2],
                     [math.nan, 1.0, 2.0], [1, 2, 3], {"a": 1}, [[1]], 1e-320, 0.5, 3, 7.0]),
    st.integers(), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=20), st.lists(st.floats(), max_size=4),
)
DELETE = object()
ADD = object()


def _paths(node, prefix=()):
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, prefix + (i,))
    return out


def _mutate(base: dict, data) -> dict:
    doc = copy.deepcopy(base)
    for _ in range(data.draw(st.integers(1, 3), label="n_mutations")):
        paths = _paths(doc)
        if not paths:
            break
        path = data.draw(st.sampled_from(paths), label="path")
        action = data.draw(st.sampled_from(["set", "set", "set", DELETE, ADD]), label="action")
        node = doc
        for key in path[:-1]:
            node = node[key]
        last = path[-1]
        if action is DELETE:
            del node[last]
        elif action is ADD and isinstance(node, dict):
            node[data.draw(st.sampled_from(["bogus", "depth", "kind", "0"]), label="new key")] = \
                copy.deepcopy(data.draw(HOSTILE, label="new value"))
        else:
            # A copy: sampled_from hands out the same list objects every time, and a later
            # mutation inside one would change it for every other example (or make it cyclic).
            node[last] = copy.deepcopy(data.draw(HOSTILE, label="value"))
    return doc


SCENE = {
    "scene": {"name": "hostile"},
    "water": {"type": "IB", "temperature_c": 20.0, "salinity_psu": 35.0, "scattering": False},
    "sun": {"zenith_deg": 30.0, "azimuth_deg": 0.0},
    "camera": {"depth_m": 5.0, "range_m": 2.0, "width": 16, "height": 9, "fov_deg": 75.0,
               "filters": ["flip4-dive"]},
    "isp": {"exposure": "auto", "white_balance": "none", "bit_depth": 8},
    "render": {"spp": 4, "integrator": "analytic", "seed": 1},
    "objects": [{"kind": "wall", "material": "rock"},
                {"kind": "sand", "depth_m": 8.0, "size_m": [10.0, 10.0]},
                {"kind": "sphere", "center_m": [0.0, 2.0, 5.0], "radius_m": 0.3}],
}

FAST = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@FAST
@given(st.data())
def test_mutated_scene_dicts_are_checked_or_refused(data):
    from colorshift.sim.render.budget import check_budget
    from colorshift.sim.scene.spec import check_scene_dict

    raw = _mutate(SCENE, data)
    try:
        spec = check_scene_dict(raw)
        check_budget(spec)
    except InputError:
        return


@settings(max_examples=40, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.data())
def test_mutated_scene_dicts_resolve_or_are_refused(data):
    """The checked scene goes on to resolve (meshes, materials, optics): still only InputError."""
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import check_scene_dict

    raw = _mutate(SCENE, data)
    try:
        resolve(check_scene_dict(raw))
    except InputError:
        return


@pytest.mark.parametrize("text", ["camera.depth_m=nan", "camera.depth_m.x=5", "camera=5", "objects.9.kind=1",
                                  "objects.0=3", "objects.x.kind=1", "camera.width=1e400", "render.spp=-0",
                                  "camera.filters=[1, 2]", "objects.0.size_m=[-1, 2]", "=", "camera.depth_m"])
def test_overrides_are_applied_or_refused(text):
    from colorshift.sim.scene.spec import apply_override, check_scene_dict, parse_override

    raw = copy.deepcopy(SCENE)
    try:
        apply_override(raw, *parse_override(text))
        check_scene_dict(raw)
    except InputError:
        return


SWEEP = {
    "name": "hostile", "fast": True, "methods": ["beer-lambert"],
    "case": {"width": 16, "height": 9},
    "grid": {"depth_m": [5.0, 8.0], "range_m": [2.0], "water": ["IB"]},
}


@FAST
@given(st.data())
def test_mutated_sweep_specs_are_checked_or_refused(data):
    from colorshift.validation.sweeps.grid import expand
    from colorshift.validation.sweeps.spec import parse_spec

    raw = _mutate(SWEEP, data)
    try:
        expand(parse_spec(raw))
    except InputError:
        return


@pytest.fixture(scope="module")
def meta_dict() -> dict:
    from colorshift.sim.camera.isp import ISPSettings
    from colorshift.validation.cases.synthetic import plane_pair

    return plane_pair(width=6, height=4, isp=ISPSettings(), seed=3).meta


@settings(max_examples=150, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_metadata_is_read_or_refused(meta_dict, data):
    """What ``estimate --meta`` does with a hand-edited meta.json: schema, then the prior."""
    from colorshift.metadata import PairMetadata
    from colorshift.validation.priors import prior_from_meta

    raw = _mutate(meta_dict, data)
    try:
        meta = PairMetadata.from_json(raw, source="meta.json")
        prior_from_meta(meta.to_json())
    except InputError:
        return
