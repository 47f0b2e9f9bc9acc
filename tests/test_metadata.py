"""colorshift.metadata: the schema refuses bad or hand-edited meta.json with one line naming the
field, reads files of version 0, and its committed JSON Schema is the generated one."""

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from colorshift.errors import InputError
from colorshift.metadata import (SCHEMA_VERSION, PairMetadata, dumps, json_schema, json_schema_text,
                                 read_metadata, write_metadata)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def analytic_meta() -> dict:
    """The meta.json dict of a small analytic pair with ISP (the cheapest writer with every section)."""
    from colorshift.validation.cases.synthetic import plane_pair
    from colorshift.sim.camera.isp import ISPSettings

    return plane_pair(width=6, height=4, isp=ISPSettings(), seed=3).meta


def _edit(meta: dict, path: str, value) -> dict:
    """A copy of meta with the key at dotted ``path`` set to value (``DELETE`` removes it)."""
    out = copy.deepcopy(meta)
    *parents, last = path.split(".")
    node = out
    for key in parents:
        node = node[key]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value
    return out


DELETE = object()


@pytest.mark.parametrize("path, value, match", [
    ("camera.depth_m", "x", "camera.depth_m = 'x' is not a number"),
    ("camera.depth_m", -1.0, "camera.depth_m = -1.0 is out of range"),
    ("camera.depth_m", math.nan, "camera.depth_m = nan is not a finite number"),
    ("camera.depth_m", math.inf, "camera.depth_m = inf is not a finite number"),
    ("camera.depth_m", True, "camera.depth_m = True is not a number"),
    ("camera.depth_m", DELETE, "camera.depth_m is missing; it is required"),
    ("camera.depth_m", None, "camera.depth_m is null; it is required"),
    ("camera.width", 6.5, "camera.width = 6.5 is not a whole number"),
    ("camera.width", 0, "camera.width = 0 is out of range"),
    ("camera.fov_deg", 0.0, "camera.fov_deg = 0.0 is out of range"),
    ("camera.fov_axis", "z", "camera.fov_axis = 'z' is not one of x, y"),
    ("camera.dpeth_m", 3.0, "camera.dpeth_m is not a field of camera (did you mean 'depth_m'?)"),
    ("camera.K", [[1, 0, 0], [0, 1, 0]], "camera.K has 2 rows, not 3"),
    ("camera.K", [[1, 0, 3], [0, 1, 2], [0, 0, 1]], "camera.K disagrees with camera.width"),
    ("camera.forward", [0.0, 2.0, 0.0], "camera.forward = [0.0, 2.0, 0.0] is not a unit vector"),
    ("camera.origin_m", [0.0, 0.0, -9.0], "camera.camera_to_world disagrees with camera.origin_m"),
    ("camera", "deep", "camera = 'deep' is not an object"),
    ("filters", [], "filters is an empty list"),
    ("filters", "flip4-dive", "filters = 'flip4-dive' is not a list"),
    ("filters", ["flip4-dive", 3], "filters[1] = 3 is not a string"),
    ("water.temperature_c", 80.0, "water.temperature_c = 80.0 is out of range; allowed: from -2 to 40 C"),
    ("water.type", DELETE, "water.type is missing"),
    ("water", DELETE, "water is missing"),
    ("sun.zenith_deg", "30", "sun.zenith_deg = '30' is not a number"),
    ("sun.enabled", "yes", "sun.enabled = 'yes' is not true or false"),
    ("sky.radiance_560_w_m2_sr_nm", -0.1, "sky.radiance_560_w_m2_sr_nm = -0.1 is out of range"),
    ("isp.bit_depth", 9, "isp.bit_depth = 9 is not one of 8, 10, 12, 14, 16"),
    ("isp.exposure", "manual", "isp.exposure = 'manual' is not one of auto, locked"),
    ("isp.white_balance", [1.0, 1.0], "isp.white_balance has 2 numbers, not 3"),
    ("images.filtered.exposure_scale", 0.0, "images.filtered.exposure_scale = 0.0 is out of range"),
    ("images.filtered.white_balance_gains", [1, "g", 1], "images.filtered.white_balance_gains[1] = 'g'"),
    ("images.filtered", [], "images.filtered = [] is not an object"),
    ("objects", {"zero": {"kind": "wall", "name": "w"}}, "objects.zero: object ids are whole numbers >= 1"),
    ("versions", {"numpy": 2}, "versions.numpy = 2 is not a string"),
    ("timings_s", {"render_s": -1.0}, "timings_s.render_s = -1.0 is out of range"),
    ("scene", {"x": math.nan}, "scene is not plain JSON"),
    ("colour", 1, "colour is not a field of the metadata"),
    ("schema_version", 99, f"schema_version = 99 is newer than this colorshift reads ({SCHEMA_VERSION})"),
    ("schema_version", -1, "schema_version = -1 is unknown"),
    ("schema_version", "1", "schema_version = '1' is unknown"),
])
def test_bad_metadata_is_refused_naming_the_field(analytic_meta, path, value, match):
    bad = _edit(analytic_meta, path, value)
    with pytest.raises(InputError) as exc:
        PairMetadata.from_json(bad, source="meta.json")
    msg = str(exc.value)
    assert msg.startswith("meta.json: ") and match in msg, msg
    assert "\n" not in msg


@pytest.mark.parametrize("data", [[], "meta", 3, None])
def test_metadata_that_is_not_an_object_is_refused(data):
    with pytest.raises(InputError, match=r"^m\.json: the metadata must be a JSON object"):
        PairMetadata.from_json(data, source="m.json")


def test_read_metadata_refuses_unreadable_files(tmp_path, analytic_meta):
    with pytest.raises(InputError, match="cannot read meta file"):
        read_metadata(tmp_path / "nope.json")
    p = tmp_path / "meta.json"
    p.write_text("{not json")
    with pytest.raises(InputError, match="is not valid JSON"):
        read_metadata(p)
    p.write_text(json.dumps(_edit(analytic_meta, "camera.depth_m", math.nan)))   # Python writes NaN
    with pytest.raises(InputError, match="NaN is not a JSON number"):
        read_metadata(p)
    p.write_text(json.dumps(_edit(analytic_meta, "sun.zenith_deg", "high")))
    with pytest.raises(InputError, match=rf"^{p}: sun.zenith_deg = 'high' is not a number"):
        read_metadata(p)


def test_write_then_read_is_the_same_and_carries_the_version(tmp_path, analytic_meta):
    meta = PairMetadata.from_json(analytic_meta)
    p = write_metadata(tmp_path / "meta.json", meta)
    on_disk = json.loads(p.read_text())
    assert on_disk["schema_version"] == SCHEMA_VERSION and list(on_disk)[0] == "schema_version"
    back = read_metadata(p)
    assert back == meta and back.schema_version == SCHEMA_VERSION
    assert dumps(back) == p.read_text()
    assert [x.name for x in tmp_path.iterdir()] == ["meta.json"]          # no temporary file left
    with pytest.raises(InputError, match="takes a PairMetadata"):
        write_metadata(tmp_path / "m2.json", analytic_meta)


def test_version_0_files_are_read_with_the_same_checks(analytic_meta):
    """A file written before schema_version existed: accepted as version 0; writing it stamps 1."""
    old = {k: v for k, v in analytic_meta.items() if k != "schema_version"}
    for key in ("K", "camera_to_world", "origin_m", "forward", "up"):   # what older writers lacked
        old["camera"] = {k: v for k, v in old["camera"].items() if k != key}
    meta = PairMetadata.from_json(old)
    assert meta.schema_version == 0 and meta.camera.K is None
    assert meta.to_json()["schema_version"] == SCHEMA_VERSION
    with pytest.raises(InputError, match="camera.depth_m = 'x'"):
        PairMetadata.from_json(_edit(old, "camera.depth_m", "x"))


def test_optional_null_is_unknown_and_left_out(analytic_meta):
    d = _edit(analytic_meta, "sun.cct_k", None)
    meta = PairMetadata.from_json(d)
    assert meta.sun.cct_k is None and "cct_k" not in meta.to_json()["sun"]


def test_the_committed_json_schema_is_the_generated_one():
    committed = (ROOT / "docs" / "pair-metadata.schema.json").read_text()
    assert committed == json_schema_text(), \
        "regenerate it: python -m colorshift.metadata > docs/pair-metadata.schema.json"
    schema = json_schema()
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert set(schema["required"]) == {"camera", "filters", "water", "sun", "sky"}
    assert schema["properties"]["schema_version"]["maximum"] == SCHEMA_VERSION
    cam = schema["$defs"]["Camera"]
    assert cam["properties"]["depth_m"]["minimum"] == 0.0 and "[m]" in cam["properties"]["depth_m"]["description"]
    assert cam["additionalProperties"] is False


def test_the_module_prints_the_schema():
    res = subprocess.run([sys.executable, "-m", "colorshift.metadata"], capture_output=True, text=True,
                         timeout=60, cwd=ROOT)
    assert res.returncode == 0 and res.stdout == json_schema_text()


def test_the_schema_package_imports_nothing_of_sim_estimator_or_validation():
    code = ("import sys, colorshift.metadata\n"
            "bad = [m for m in sys.modules if m.startswith(('colorshift.sim', 'colorshift.estimator', "
            "'colorshift.validation'))]\n"
            "print(bad); sys.exit(1 if bad else 0)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr


def test_the_field_tables_of_the_docs_are_the_generated_ones():
    from colorshift.metadata.docs import field_tables

    page = (ROOT / "docs" / "metadata.md").read_text()
    assert field_tables() in page, "regenerate the tables: python -m colorshift.metadata --markdown"
