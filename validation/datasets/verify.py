"""``verify``: is a dataset whole? Every file against the manifest, then every file's content.

Checks, each failure one :class:`Problem` naming the file:

* the dataset: ``dataset.json`` readable, ``manifest.parquet`` and ``manifest.csv`` present,
  readable and in agreement, one row per sample (indices 0 to n-1), no leftover temporary
  folders of a killed run, no sample folder or file the manifest does not list;
* every listed file: present, the size and sha256 of the manifest;
* readability and shapes: JSON files parse, ``meta.json`` passes :mod:`colorshift.metadata`'s checks
  (the field at fault named), ``sample.json`` agrees with the manifest, EXR and
  PNG/JPEG files decode, linear images and processed images are height x width x 3 (of the
  manifest), processed pixels have the dtype of the ISP's bit depth, ``ground_truth.exr`` has
  exactly the maps of :data:`~colorshift.validation.datasets.manifest.GROUND_TRUTH_MAPS`;
* ground-truth ranges: every map finite; ``valid`` 0 or 1, every map 0 (``material`` -1) where it is 0;
  ``range``, ``z``, ``depth``, ``sun_path`` >= 0; ``z`` <= ``range``; ``path`` = ``sun_path +
  range``; normals no longer than 1; ``object_id`` between 0 and the number of objects; linear
  images finite and >= 0.

Tolerances are float32 rounding (relative 1e-5), because maps are averages of samples.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from colorshift.errors import InputError

from colorshift.validation.datasets.manifest import (DATASET_JSON, GROUND_TRUTH_MAPS, LOCK_FILE, MANIFEST_CSV, MANIFEST_PARQUET,
                               SAMPLE_JSON, SAMPLES_DIR, UNCHECKSUMMED, read_dataset_json, sha256_file)
from colorshift.files import read_csv

REL_TOL = 1e-5
ABS_TOL_M = 1e-5


@dataclass(frozen=True)
class Problem:
    path: str          # relative to the dataset folder
    what: str

    def __str__(self) -> str:
        return f"{self.path}: {self.what}"


def verify(root, *, progress: bool = False) -> list[Problem]:
    """Every problem of the dataset in ``root`` (empty: the dataset is whole)."""
    root = Path(root)
    if not root.is_dir():
        raise InputError(f"dataset folder {root} does not exist")
    if not (root / DATASET_JSON).is_file() and not (root / MANIFEST_PARQUET).is_file():
        raise InputError(f"{root} is not a dataset: it has neither {DATASET_JSON} nor {MANIFEST_PARQUET}")
    problems: list[Problem] = []
    info = None
    try:
        info = read_dataset_json(root)
    except InputError as exc:
        problems.append(Problem(DATASET_JSON, str(exc)))
    rows = _manifest_rows(root, problems)
    if rows is None:
        return problems
    if info is not None and not isinstance(info, dict):
        problems.append(Problem(DATASET_JSON, "is not a JSON object"))
        info = None
    good = []
    for i, row in enumerate(rows):
        bad = _row_problem(row)
        if bad:
            problems.append(Problem(MANIFEST_PARQUET, f"row {i}: {bad}"))
        else:
            good.append(row)
    _guard(MANIFEST_PARQUET, problems, _check_rows_index, rows, info, problems)
    _guard(SAMPLES_DIR, problems, _check_unlisted, root, good, problems)
    from tqdm import tqdm

    for row in tqdm(good, unit="sample", desc="verify", disable=not progress, delay=1.0):
        _guard(str(row.get("dir")), problems, _check_sample, root, row, problems)
    return problems


def _guard(where: str, problems: list, check, *args) -> None:
    """Run one check; whatever it trips over becomes a Problem, so that verify reports every
    problem it finds instead of stopping at the first damaged file."""
    try:
        check(*args)
    except Exception as exc:  # noqa: BLE001 - a damaged file may make any library raise
        problems.append(Problem(where, f"cannot be checked: {type(exc).__name__}: {exc}"[:400]))


def _row_problem(row) -> str | None:
    """Why a manifest row cannot be used (None if it can): the fields verify reads."""
    if not isinstance(row, dict):
        return "is not a record"
    for key in ("dir", "files", "sample_id", "width", "height"):
        if row.get(key) is None:
            return f"has no {key}"
    rel = str(row["dir"])
    if rel.startswith("/") or ".." in Path(rel).parts or not rel.startswith(f"{SAMPLES_DIR}/"):
        return f"dir {rel!r} is not a folder under {SAMPLES_DIR}/"
    try:
        files = json.loads(row["files"])
    except (TypeError, ValueError):
        return "files is not JSON"
    if not isinstance(files, dict) or not all(
            isinstance(k, str) and "/" not in k and isinstance(v, dict) and isinstance(v.get("bytes"), int)
            and isinstance(v.get("sha256"), str) for k, v in files.items()):
        return "files is not a map of file name to {bytes, sha256}"
    try:
        if int(row["width"]) < 1 or int(row["height"]) < 1:
            return "width and height must be >= 1"
    except (TypeError, ValueError):
        return "width and height must be whole numbers"
    return None


def _manifest_rows(root: Path, problems: list) -> list[dict] | None:
    import pyarrow.parquet as pq

    path = root / MANIFEST_PARQUET
    if not path.is_file():
        problems.append(Problem(MANIFEST_PARQUET, "missing: the dataset is incomplete (an interrupted run?); "
                                                  "run the same generate command again"))
        return None
    try:
        rows = pq.read_table(path).to_pylist()
    except Exception as exc:     # pyarrow: ArrowInvalid, OSError
        problems.append(Problem(MANIFEST_PARQUET, f"unreadable: {exc}"))
        return None
    csv_path = root / MANIFEST_CSV
    if not csv_path.is_file():
        problems.append(Problem(MANIFEST_CSV, "missing"))
    else:
        try:
            csv_rows = read_csv(csv_path)
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            csv_rows = None
            problems.append(Problem(MANIFEST_CSV, f"unreadable: {exc}"))
        if csv_rows is not None:
            key = [(r.get("sample_id"), r.get("files")) for r in csv_rows]
            if key != [(r["sample_id"], r["files"]) for r in rows]:
                problems.append(Problem(MANIFEST_CSV, f"disagrees with {MANIFEST_PARQUET} (sample ids or checksums)"))
    return rows


def _check_rows_index(rows, info, problems):
    indices = [r.get("index") for r in rows]
    n = info.get("n_samples") if info else len(rows)
    if indices != list(range(len(rows))):
        problems.append(Problem(MANIFEST_PARQUET, "rows are not samples 0 to n-1 in order"))
    if n != len(rows):
        problems.append(Problem(MANIFEST_PARQUET, f"lists {len(rows)} samples; {DATASET_JSON} says {n}"))


def _check_unlisted(root: Path, rows, problems):
    listed = {r["dir"]: set(json.loads(r["files"])) for r in rows}
    samples = root / SAMPLES_DIR
    if samples.is_dir():
        for p in sorted(samples.iterdir()):
            rel = f"{SAMPLES_DIR}/{p.name}"
            if p.name.startswith("."):
                problems.append(Problem(rel, "temporary folder of an unfinished write (a killed run); run "
                                             "generate again to finish and remove it"))
            elif rel not in listed:
                problems.append(Problem(rel, "not in the manifest"))
            elif p.is_dir():
                for f in sorted(p.iterdir()):
                    if f.name not in listed[rel] and f.name not in UNCHECKSUMMED:
                        problems.append(Problem(f"{rel}/{f.name}", "not in the manifest"))
    for p in sorted(root.iterdir()):
        if p.name not in (DATASET_JSON, MANIFEST_PARQUET, MANIFEST_CSV, SAMPLES_DIR, LOCK_FILE) \
                and not p.name.startswith("."):
            problems.append(Problem(p.name, "not part of a dataset"))


def _check_sample(root: Path, row: dict, problems: list) -> None:
    rel = row["dir"]
    folder = root / rel
    if not folder.is_dir():
        problems.append(Problem(rel, "sample folder missing"))
        return
    files = json.loads(row["files"])
    for name, want in files.items():
        p = folder / name
        where = f"{rel}/{name}"
        if not p.is_file():
            problems.append(Problem(where, "missing"))
            continue
        size = p.stat().st_size
        if size != want["bytes"]:
            problems.append(Problem(where, f"{size} bytes, the manifest says {want['bytes']} (truncated or altered)"))
        elif sha256_file(p) != want["sha256"]:
            problems.append(Problem(where, "sha256 differs from the manifest (altered)"))
    _check_content(folder, rel, row, files, problems)


def _read_json(p: Path, where: str, problems: list):
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError, RecursionError) as exc:
        problems.append(Problem(where, f"unreadable JSON: {exc}"))
        return None


def _read_meta(p: Path, where: str, problems: list) -> dict | None:
    """meta.json checked against :mod:`colorshift.metadata`; a bad field is a Problem naming it."""
    from colorshift.metadata import PairMetadata

    data = _read_json(p, where, problems)
    if data is None:
        return None
    try:
        return PairMetadata.from_json(data, source=where).to_json()
    except InputError as exc:
        problems.append(Problem(where, str(exc).removeprefix(f"{where}: ")))
        return None


def _check_content(folder: Path, rel: str, row: dict, files: dict, problems: list) -> None:
    from colorshift import imageio

    h, w = int(row["height"]), int(row["width"])
    meta = _read_meta(folder / "meta.json", f"{rel}/meta.json", problems) if (folder / "meta.json").is_file() else None
    sample = _read_json(folder / SAMPLE_JSON, f"{rel}/{SAMPLE_JSON}", problems) \
        if (folder / SAMPLE_JSON).is_file() else None
    if sample is not None and not isinstance(sample, dict):
        problems.append(Problem(f"{rel}/{SAMPLE_JSON}", "is not a JSON object"))
        sample = None
    if sample is not None:
        listed = {k: v for k, v in files.items() if k != SAMPLE_JSON}
        if sample.get("files") != listed or sample.get("sample_id") != row["sample_id"]:
            problems.append(Problem(f"{rel}/{SAMPLE_JSON}", "disagrees with the manifest"))
    images = {k: v for k, v in ((meta or {}).get("images") or {}).items() if isinstance(v, dict)}
    for name in files:
        p = folder / name
        where = f"{rel}/{name}"
        if not p.is_file():
            continue
        try:
            if name == "ground_truth.exr":
                _check_ground_truth(imageio.read_exr(p), where, h, w, _legend(meta),
                                    problems)
            elif name.endswith(".exr"):
                lin = imageio.read_exr_rgb(p)
                if lin.shape != (h, w, 3):
                    problems.append(Problem(where, f"shape {lin.shape}, expected {(h, w, 3)}"))
                elif not np.all(np.isfinite(lin)) or lin.min() < 0:
                    problems.append(Problem(where, "linear image has negative or non-finite values"))
            elif name.endswith((".png", ".jpg")):
                px = imageio.read_image(p)
                bits = next((i.get("bit_depth") for i in images.values() if i.get("file") == name), None)
                dtype = np.uint8 if bits in (None, 8) else np.uint16
                if px.shape != (h, w, 3):
                    problems.append(Problem(where, f"shape {px.shape}, expected {(h, w, 3)}"))
                elif px.dtype != dtype:
                    problems.append(Problem(where, f"pixels are {px.dtype}, expected {np.dtype(dtype)} "
                                                   f"({bits}-bit)"))
            elif name.endswith(".json") and name not in ("meta.json", SAMPLE_JSON):
                _read_json(p, where, problems)
        except InputError as exc:
            problems.append(Problem(where, f"unreadable: {exc}"))
        except Exception as exc:  # noqa: BLE001 - OpenEXR, Pillow and numpy raise their own types
            problems.append(Problem(where, f"unreadable: {type(exc).__name__}: {exc}"[:400]))


def _legend(meta) -> tuple[set | None, int | None]:
    """Object ids and the number of materials that meta.json declares (None if it does not)."""
    if not meta:
        return None, None
    ids = {int(k) for k in meta.get("objects", {})} or None
    n_mat = len(meta["materials"]) if "materials" in meta else None
    return ids, n_mat


def _check_ground_truth(gt: dict, where: str, h: int, w: int, legend, problems: list) -> None:
    object_ids, n_materials = legend
    if set(gt) != set(GROUND_TRUTH_MAPS):
        missing = sorted(set(GROUND_TRUTH_MAPS) - set(gt))
        extra = sorted(set(gt) - set(GROUND_TRUTH_MAPS))
        problems.append(Problem(where, f"maps missing {missing} / unexpected {extra}"))
        return
    bad = [k for k, a in gt.items() if a.shape != (h, w)]
    if bad:
        problems.append(Problem(where, f"map {bad[0]} has shape {gt[bad[0]].shape}, expected {(h, w)}"))
        return
    m = {k: gt[k].astype(np.float64) for k in gt}
    checks = []
    if not all(np.all(np.isfinite(a)) for a in m.values()):
        problems.append(Problem(where, "non-finite values"))
        return
    valid = m["valid"]
    tol = lambda x: REL_TOL * np.abs(x) + ABS_TOL_M  # noqa: E731  float32 rounding of averages
    checks.append(("valid is not 0 or 1", (valid != 0) & (valid != 1)))
    others = [a for k, a in m.items() if k != "material"]
    checks.append(("a map is not 0 where valid = 0", (valid == 0)[..., None] & (np.stack(others, -1) != 0)))
    checks.append(("material is not -1 where valid = 0", (valid == 0) & (m["material"] != -1)))
    top = n_materials if n_materials is not None else np.inf
    checks.append(("material outside 0 to the number of materials - 1",
                   (valid == 1) & ((m["material"] < 0) | (m["material"] > top - 1))))
    for k in ("range", "z", "depth", "sun_path"):
        checks.append((f"{k} < 0", m[k] < 0))
    checks.append(("z > range", m["z"] > m["range"] + tol(m["range"])))
    checks.append(("path != sun_path + range", np.abs(m["path"] - m["sun_path"] - m["range"]) > tol(m["path"])))
    norm = np.sqrt(m["normal.X"] ** 2 + m["normal.Y"] ** 2 + m["normal.Z"] ** 2)
    checks.append(("normal longer than 1", norm > 1 + 1e-4))
    if object_ids is None:
        unknown = (valid == 1) & (m["object_id"] < 1)
    else:
        unknown = (valid == 1) & ~np.isin(m["object_id"], sorted(object_ids))
    checks.append(("object_id not in the legend of meta.json", unknown))
    for what, mask in checks:
        n = int(np.count_nonzero(mask))
        if n:
            problems.append(Problem(where, f"ground truth out of range: {what} at {n} pixel(s)"))
