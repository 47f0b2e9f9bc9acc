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


#: The largest text input (scene, sweep or dataset spec, meta.json, case file) read, bytes.
MAX_INPUT_BYTES = 64 << 20


def read_input_text(path, *, what: str, max_bytes: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text of a regular file, or :class:`InputError` naming ``what`` and why.

    Checked with ``stat`` before it is opened: a FIFO would block for ever and ``/dev/zero``
    would fill the memory; a binary file is refused instead of a ``UnicodeDecodeError``.
    """
    import stat as st

    from colorshift.errors import InputError

    path = Path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"cannot read {what} {path}: it does not exist") from None
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if st.S_ISDIR(info.st_mode):
        raise InputError(f"{what} {path} is a folder; give a file")
    if not st.S_ISREG(info.st_mode):
        raise InputError(f"{what} {path} is not a regular file (a pipe or device); give a file")
    if info.st_size > max_bytes:
        raise InputError(f"{what} {path} is {info.st_size} bytes, more than the {max_bytes} allowed")
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} {path} is not UTF-8 text (byte {exc.start}); is it a binary file?") from None


def read_input_json(path, *, what: str):
    """JSON from :func:`read_input_text`; a syntax error is an :class:`InputError` with the line."""
    from colorshift.errors import InputError

    text = read_input_text(path, what=what)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{what} {path} is not valid JSON: {exc.msg} at line {exc.lineno}") from None
    except RecursionError:
        raise InputError(f"{what} {path} is nested too deeply") from None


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
