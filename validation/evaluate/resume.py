"""Resuming ``colorshift evaluate``: one finished file per sample, reused when nothing changed.

``OUT/samples/<sample_id>.json`` holds the sample's rows, the *fingerprint* they were computed
from and a SHA-256 of its own content. The fingerprint is the SHA-256 of the sample's manifest row
(which carries the SHA-256 of every image and map of the sample) and, for a prediction folder,
of the prediction file's bytes; so an edited prediction, a regenerated sample or a hand-edited
or torn row file is scored again, and anything else is reused. Which methods, inputs and options
a run uses is the run's key (:func:`run_key`), recorded in the folder's
:data:`colorshift.files.RUN_MARKER`: a folder of another evaluation is refused, never mixed.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from colorshift.files import _json_safe, atomic_write_json, read_json, restore_value

SAMPLES_FOLDER = "samples"
_SCALAR = (str, int, float, bool, type(None))


def _sha256(obj) -> str:
    text = json.dumps(_json_safe(obj), sort_keys=True, allow_nan=False, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def run_key(**what) -> str:
    """The identity of an evaluation (dataset, methods, prediction folder, options): SHA-256."""
    return _sha256(what)[:16]


def sample_fingerprint(manifest_row: dict, prediction_file: Path | None) -> str:
    parts = {"row": manifest_row}
    if prediction_file is not None:
        parts["prediction"] = hashlib.sha256(Path(prediction_file).read_bytes()).hexdigest()
    return _sha256(parts)


def rows_file(out: Path, sample_id: str) -> Path:
    return Path(out) / SAMPLES_FOLDER / f"{sample_id}.json"


def write_rows(path: Path, fingerprint: str, rows: list) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(path, {"fingerprint": fingerprint, "rows": rows,
                             "sha256": _sha256({"fingerprint": fingerprint, "rows": rows})})


def load_rows(path: Path, fingerprint: str) -> list | None:
    """The rows of a finished sample, or None (absent, damaged, edited, or another fingerprint)."""
    try:
        doc = read_json(path)
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(doc, dict) or doc.get("fingerprint") != fingerprint or not isinstance(doc.get("rows"), list):
        return None
    if doc.get("sha256") != _sha256({"fingerprint": doc["fingerprint"], "rows": doc["rows"]}):
        return None
    if not all(isinstance(r, dict) and all(isinstance(v, _SCALAR) for v in r.values()) for r in doc["rows"]):
        return None
    return [{k: restore_value(v) for k, v in r.items()} for r in doc["rows"]]
