"""The layout of a dataset on disk: ``dataset.json``, per-sample ``sample.json``, the manifest.

::

    DIR/dataset.json              spec, base scene, root seed, schema version, what each map means
    DIR/manifest.parquet          one row per sample (written when every sample is there)
    DIR/manifest.csv              the same rows
    DIR/samples/<id>/             the files of ``colorshift render`` (meta.json without timings),
                                  sample.json (seeds, parameters, checksums of the other files)
                                  and timing.json (wall-clock timings and host: not checksummed)

What the checksums cover, and why: every file of a sample folder except ``timing.json`` has its
sha256 in the manifest (``sample.json`` included), and all of them depend only on the spec, the
root seed and the sample's index, so two runs of the same spec and seed, with any number of
workers or a Dask cluster, give byte-identical files. ``dataset.json``, ``manifest.csv`` and
``manifest.parquet`` are deterministic too (no timestamps, no host names, no absolute paths).
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import os
from pathlib import Path

from colorshift.errors import InputError

from colorshift.files import atomic_write_bytes, atomic_write_csv, read_json

DATASET_SCHEMA = "colorshift.dataset/1"
SAMPLE_SCHEMA = "colorshift.dataset-sample/1"
DATASET_JSON = "dataset.json"
MANIFEST_PARQUET = "manifest.parquet"
MANIFEST_CSV = "manifest.csv"
SAMPLES_DIR = "samples"
SAMPLE_JSON = "sample.json"
TIMING_JSON = "timing.json"
LOCK_FILE = ".generate.lock"
#: Files of a sample folder that the checksums leave out (wall-clock time, host facts).
UNCHECKSUMMED = (TIMING_JSON,)

#: What each ground-truth map is. Pixel values are averages over the pixel's samples where valid = 1,
#: and 0 where valid = 0 (the pixel's samples saw nothing, or more than one object).
GROUND_TRUTH_MAPS = {
    "range": {"kind": "distance from the camera's centre of projection to the seen point, along the pixel's ray",
              "unit": "m"},
    "z": {"kind": "distance to the seen point along the camera's optical axis (a computer-vision depth map)",
          "unit": "m"},
    "depth": {"kind": "depth of the seen point below the flat water surface", "unit": "m"},
    "sun_path": {"kind": "water path of the refracted sunlight from the surface down to the seen point",
                 "unit": "m"},
    "path": {"kind": "sun_path + range: the total water path the light travels (what colour shift measures)",
             "unit": "m"},
    "normal.X": {"kind": "surface normal facing the camera, world x (right)", "unit": "unit vector component"},
    "normal.Y": {"kind": "surface normal facing the camera, world y (forward)", "unit": "unit vector component"},
    "normal.Z": {"kind": "surface normal facing the camera, world z (up)", "unit": "unit vector component"},
    "object_id": {"kind": "object id (legend: meta.json objects; default the 1-based [[objects]] position), "
                           "0 = nothing; read as uint16", "unit": "index"},
    "material": {"kind": "0-based index into meta.json materials, -1 = nothing; read as int16", "unit": "index"},
    "valid": {"kind": "1 where every sample of the pixel hit one and the same object, else 0 (then every "
                      "other map is 0)", "unit": "0 or 1"},
}

#: Standard files of every sample, by manifest column: (image role in meta.json, which file).
ROLES = {
    "unfiltered_exr": ("unfiltered", "linear_file"),
    "filtered_exr": ("filtered", "linear_file"),
    "unfiltered_image": ("unfiltered", "file"),
    "filtered_image": ("filtered", "file"),
    "ground_truth_exr": (None, "ground_truth.exr"),
    "meta_json": (None, "meta.json"),
    "sample_json": (None, SAMPLE_JSON),
}

BASE_COLUMNS = ("index", "sample_id", "dir", "grid_point", "repeat", "seed_root", "seed_spawn_key",
                "render_seed", "isp_seed", "depth_m", "range_m", "water_type", "width", "height", "spp",
                "integrator", "filters", "split", "K", "camera_to_world")
TAIL_COLUMNS = ("files", "n_files", "bytes", "ground_truth_maps")
VERSION_PACKAGES = ("colorshift", "mitsuba", "drjit", "numpy", "colour-science", "jerlov", "trimesh")


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """sha256 over the simulator's code and data (``sim/``) and the modules that shape a sample's
    files: a resume, and every worker, must run the same code as the run that started a dataset,
    or its samples would silently mix two versions (``versions()`` alone says 0.1.0 for both)."""
    import colorshift.sim

    sim_root = Path(colorshift.sim.__file__).parent
    here = Path(__file__).parent
    files = sorted(p for p in sim_root.rglob("*") if p.is_file() and p.suffix in (".py", ".csv"))
    files += [here / f"{m}.py" for m in ("spec", "manifest", "worker")]
    h = hashlib.sha256()
    for p in files:
        rel = p.relative_to(sim_root.parent) if p.is_relative_to(sim_root.parent) else Path(p.name)
        h.update(str(rel).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def sha256_file(path, *, chunk_bytes: int = 1 << 20) -> str:
    h = hashlib.sha256()
    with Path(path).open("rb") as f:
        while block := f.read(chunk_bytes):
            h.update(block)
    return h.hexdigest()


def sample_dir(root, sample_id: str) -> Path:
    return Path(root) / SAMPLES_DIR / sample_id


def checksum_folder(folder: Path) -> dict[str, dict]:
    """sha256 and size of every checksummed file in a sample folder (not sample.json itself)."""
    out = {}
    for p in sorted(folder.iterdir()):
        if p.is_file() and p.name not in UNCHECKSUMMED and p.name != SAMPLE_JSON:
            out[p.name] = {"sha256": sha256_file(p), "bytes": p.stat().st_size}
    return out


def sample_record(plan, meta: dict, files: dict) -> dict:
    """The content of sample.json: what the manifest row of this sample is built from."""
    scene = plan.scene
    return {
        "schema": SAMPLE_SCHEMA,
        "index": plan.index,
        "sample_id": plan.sample_id,
        "grid_point": plan.grid_point,
        "repeat": plan.repeat,
        "seeds": plan.seeds,
        "params": plan.params,
        "summary": {"depth_m": scene["camera"]["depth_m"], "range_m": scene["camera"]["range_m"],
                    "water_type": scene["water"]["type"], "width": scene["camera"]["width"],
                    "height": scene["camera"]["height"], "spp": scene["render"]["spp"],
                    "integrator": scene["render"]["integrator"], "filters": list(scene["camera"]["filters"])},
        "split": plan.split,
        "camera": {"K": meta["camera"]["K"], "camera_to_world": meta["camera"]["camera_to_world"]},
        "images": meta["images"],
        "files": files,
        "versions": meta["versions"],
    }


def write_json_file(path: Path, obj) -> None:
    """Deterministic JSON (sorted keys, fixed indent), flushed to disk."""
    data = (json.dumps(obj, indent=1, sort_keys=True, allow_nan=False) + "\n").encode()
    with open(path, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def fsync_folder_files(folder: Path) -> None:
    """Flush every file of a folder, so a rename that follows never exposes empty files after a crash."""
    for p in folder.iterdir():
        if p.is_file():
            fd = os.open(p, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)


# --- manifest -----------------------------------------------------------------------------------

def manifest_row(root: Path, record: dict, sample_json_sha256: str, sample_json_bytes: int) -> dict:
    sid = record["sample_id"]
    rel = f"{SAMPLES_DIR}/{sid}"
    files = dict(record["files"])
    files[SAMPLE_JSON] = {"sha256": sample_json_sha256, "bytes": sample_json_bytes}
    s = record["summary"]
    row = {"index": record["index"], "sample_id": sid, "dir": rel, "grid_point": record["grid_point"],
           "repeat": record["repeat"], "seed_root": record["seeds"]["root"],
           "seed_spawn_key": record["seeds"]["spawn_key"][0], "render_seed": record["seeds"]["render"],
           "isp_seed": record["seeds"]["isp"], "depth_m": float(s["depth_m"]), "range_m": float(s["range_m"]),
           "water_type": s["water_type"], "width": s["width"], "height": s["height"], "spp": s["spp"],
           "integrator": s["integrator"], "filters": ",".join(s["filters"]), "split": record["split"],
           # JSON text of the 3 x 3 intrinsics (px) and the 4 x 4 camera-to-world pose (m, OpenCV axes)
           "K": json.dumps(record["camera"]["K"]), "camera_to_world": json.dumps(record["camera"]["camera_to_world"])}
    for k, v in record["params"].items():
        row[f"param.{k}"] = v
    for col, (role, which) in ROLES.items():
        name = record["images"][role][which] if role else which
        row[col] = f"{rel}/{name}"
        row[f"sha256.{col}"] = files[name]["sha256"]
    row["files"] = json.dumps(files, sort_keys=True)
    row["n_files"] = len(files)
    row["bytes"] = sum(f["bytes"] for f in files.values())
    row["ground_truth_maps"] = json.dumps(GROUND_TRUTH_MAPS, sort_keys=True)
    for pkg in VERSION_PACKAGES:
        row[f"version.{pkg}"] = record["versions"].get(pkg, "unknown")
    return row


def columns(param_keys) -> list[str]:
    return (list(BASE_COLUMNS) + [f"param.{k}" for k in param_keys]
            + [c for col in ROLES for c in (col, f"sha256.{col}")] + list(TAIL_COLUMNS)
            + [f"version.{p}" for p in VERSION_PACKAGES])


def _param_type(values):
    """Arrow type of a parameter column; lists, tables and mixed types become JSON text."""
    import pyarrow as pa

    if all(isinstance(v, bool) for v in values):
        return pa.bool_(), values
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return pa.int64(), values
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return pa.float64(), [float(v) for v in values]
    if all(isinstance(v, str) for v in values):
        return pa.string(), values
    return pa.string(), [json.dumps(v, sort_keys=True) for v in values]


_INT_COLUMNS = {"index", "grid_point", "repeat", "seed_root", "seed_spawn_key", "render_seed", "isp_seed",
                "width", "height", "spp", "n_files", "bytes"}
_FLOAT_COLUMNS = {"depth_m", "range_m"}


def manifest_table(rows: list[dict], param_keys):
    """The manifest as a pyarrow Table with fixed column order and types."""
    import pyarrow as pa

    arrays, fields = [], []
    for col in columns(param_keys):
        values = [r[col] for r in rows]
        if col.startswith("param."):
            typ, values = _param_type(values)
        elif col in _INT_COLUMNS:
            typ = pa.int64()
        elif col in _FLOAT_COLUMNS:
            typ = pa.float64()
        else:
            typ = pa.string()
        arrays.append(pa.array(values, type=typ))
        fields.append(pa.field(col, typ))
    schema = pa.schema(fields, metadata={"colorshift.schema": DATASET_SCHEMA})
    return pa.Table.from_arrays(arrays, schema=schema)


def write_manifest(root: Path, rows: list[dict], param_keys) -> None:
    """manifest.parquet and manifest.csv, each written atomically, rows in index order."""
    import pyarrow.parquet as pq

    rows = sorted(rows, key=lambda r: r["index"])
    table = manifest_table(rows, param_keys)
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd")
    csv_rows = [dict(zip(table.column_names, vals)) for vals in zip(*[c.to_pylist() for c in table.columns])]
    atomic_write_csv(root / MANIFEST_CSV, csv_rows, table.column_names)
    atomic_write_bytes(root / MANIFEST_PARQUET, buf.getvalue())


def read_manifest(root: Path) -> list[dict]:
    """The manifest's rows (from the parquet file), or a one-line error saying why there are none."""
    import pyarrow.parquet as pq

    path = Path(root) / MANIFEST_PARQUET
    if not path.is_file():
        raise InputError(f"{root} has no {MANIFEST_PARQUET}: the dataset is incomplete (an interrupted run?); "
                         "run the same `colorshift dataset generate` command again to finish it")
    try:
        return pq.read_table(path).to_pylist()
    except Exception as exc:   # pyarrow raises ArrowInvalid, OSError, ...
        raise InputError(f"cannot read {path}: {exc}") from None


def read_dataset_json(root: Path) -> dict:
    path = Path(root) / DATASET_JSON
    if not path.is_file():
        raise InputError(f"{root} is not a dataset: it has no {DATASET_JSON}")
    try:
        info = read_json(path)
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read {path}: {exc}") from None
    if not isinstance(info, dict) or info.get("schema") != DATASET_SCHEMA:
        raise InputError(f"{path} is not a {DATASET_SCHEMA} file (schema {info.get('schema') if isinstance(info, dict) else None!r})")
    return info
