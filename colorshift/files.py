"""Atomic writing of files and folders: the one implementation every command uses.

* Files (:func:`atomic_write_bytes`, ``_text``, ``_json``, ``_csv``): a file is written under a temporary name in the same folder, flushed and fsync'ed, then renamed
over the target with :func:`os.replace`, which is atomic on POSIX and Windows: a reader (or a
resumed run after a kill) sees either the old file or the complete new one, never a torn one.
Temporary names start with ``.`` and end with ``.tmp`` so that globbing for results skips them.
* Folders (:func:`atomic_folder`): a command that writes a whole folder in one pass (``render``,
  ``estimate``, ``demo``) fills a temporary sibling ``.NAME.XXXX.tmp`` and renames it to ``NAME``
  only when everything is in it; an existing folder is swapped out in two renames. Resumable
  commands (``validate``, ``dataset generate``) instead write every file atomically into their
  folder and resume from what is complete.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def atomic_write_bytes(path, data: bytes) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())     # mkstemp makes it 0600: the file a user gets follows the umask
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def _json_safe(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if hasattr(x, "item") and callable(x.item):  # numpy scalars
        return _json_safe(x.item())
    return x


def restore_value(x):
    """Undo :func:`atomic_write_json`'s encoding: null -> NaN, "inf"/"-inf" -> infinities."""
    if x is None:
        return float("nan")
    if isinstance(x, str) and x in ("inf", "-inf"):
        return float(x)
    return x


def atomic_write_json(path, obj) -> Path:
    """JSON with NaN written as null and infinities as "inf"/"-inf" (strict JSON)."""
    return atomic_write_text(path, json.dumps(_json_safe(obj), indent=1, sort_keys=True,
                                              allow_nan=False) + "\n")


def read_json(path):
    return json.loads(Path(path).read_text())


def format_csv_value(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(float(v))
    if hasattr(v, "item") and callable(v.item):
        return format_csv_value(v.item())
    return str(v)


def atomic_write_csv(path, rows, columns) -> Path:
    """CSV with the given column order; missing values are empty, floats at full precision."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([format_csv_value(row.get(c)) for c in columns])
    return atomic_write_text(path, buf.getvalue())


def read_csv(path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def check_output_folder(out, *, overwrite: bool, flag: str = "--overwrite") -> Path:
    """Refuse an existing, non-empty ``out`` unless ``overwrite``; refuse a file. Call it before any work."""
    from colorshift.errors import InputError

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"output folder {out} is a file; choose a folder")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise InputError(f"output folder {out} exists and is not empty; choose another or pass {flag}")
    return out


@contextmanager
def atomic_folder(out, *, overwrite: bool = False, flag: str = "--overwrite") -> Iterator[Path]:
    """``with atomic_folder(out) as tmp:`` write everything into ``tmp``; on a clean exit ``tmp``
    becomes ``out`` (replacing it when ``overwrite``), on any exception it is removed and ``out`` is
    left as it was."""
    out = check_output_folder(out, overwrite=overwrite, flag=flag)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    os.chmod(tmp, 0o777 & ~_umask())         # mkdtemp makes it 0700: the folder a user gets follows the umask
    try:
        yield tmp
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
            os.replace(out, old / out.name)
            os.replace(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
