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
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path


def atomic_write_bytes(path, data: bytes) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # The pid in the name lets clean_stale() remove the file if this process is killed mid-write.
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.cs{os.getpid()}.", suffix=".tmp", dir=path.parent)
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


def read_input_toml(path, *, what: str) -> dict:
    """TOML from :func:`read_input_text`; a syntax error is an :class:`InputError` with the reason.
    ``what`` names the kind of file in messages ("scene file", "sweep spec")."""
    import tomllib

    from colorshift.errors import InputError

    text = read_input_text(path, what=what)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{what} {path} is not valid TOML: {exc}") from None
    except RecursionError:
        raise InputError(f"{what} {path} is nested too deeply to be a {what}") from None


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


def _is_within(child: Path, parent: Path) -> bool:
    try:
        child.relative_to(parent)
        return True
    except ValueError:
        return False


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_output_folder(out, *, overwrite: bool, flag: str = "--overwrite", inputs=(),
                        need_bytes: int = 0) -> Path:
    """Check ``out`` before any work is done; returns it as a ``Path``.

    Refused with one :class:`InputError` line: a file; an existing, non-empty folder unless
    ``overwrite``; the file-system root, the folder the command runs in or one above it (replacing
    it would remove the user's work); a folder that is or contains one of ``inputs`` (the command's
    own input files, which replacing it would destroy); a place where no folder can be created
    (``/proc``, a read-only or full file system: probed by creating and removing a temporary
    folder); less free space than ``need_bytes``.
    """
    from colorshift.errors import InputError

    out = Path(out)
    real = Path(os.path.realpath(out))
    if real == Path(real.anchor):
        raise InputError(f"output folder {out} is the file-system root; choose a new folder")
    cwd = Path(os.path.realpath(os.getcwd()))
    if _is_within(cwd, real):
        raise InputError(f"output folder {out} is the current folder or one above it; choose a new folder "
                         "(e.g. --out results)")
    for given in inputs:
        if given is None:
            continue
        inp = Path(os.path.realpath(given))
        if inp == real or _is_within(inp, real):
            raise InputError(f"output folder {out} contains the input {given}; writing there would destroy "
                             "it: choose another folder")
    if out.exists() and not out.is_dir():
        raise InputError(f"output folder {out} is a file; choose a folder")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise InputError(f"output folder {out} exists and is not empty; choose another or pass {flag}")
    probe_dir = _nearest_existing(real.parent if not real.exists() else real.parent)
    if not probe_dir.is_dir():
        raise InputError(f"cannot create output folder {out}: {probe_dir} is not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".colorshift-probe.", dir=probe_dir))
    except OSError as exc:
        raise InputError(f"cannot create output folder {out} in {probe_dir}: {exc.strerror or exc}") from None
    if need_bytes:
        free = shutil.disk_usage(probe_dir).free
        if free < need_bytes:
            raise InputError(f"output folder {out}: {free / 2**20:.0f} MiB free in {probe_dir}, the output "
                             f"needs about {need_bytes / 2**20:.0f} MiB")
    return out


def _process_start(pid: int) -> str | None:
    """The start time of process ``pid`` in clock ticks since boot (Linux), to tell a reused pid."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        return stat.rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _alive(pid: int, start: str | None = None) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True           # someone else's live process
    except OSError:
        return True
    if start is not None:
        now = _process_start(pid)
        if now is not None and now != start:
            return False       # the pid was reused by another process
    return True


def make_temp_folder(parent, name: str, suffix: str = ".tmp") -> Path:
    """A new temporary folder ``.NAME.csPID-START.XXXX<suffix>`` in ``parent``: its name records
    the owning process (pid and start time), so that :func:`clean_stale` can remove it once that
    process is gone. Nothing is written inside: callers list what they put there."""
    parent = Path(parent)
    start = _process_start(os.getpid()) or "0"
    return Path(tempfile.mkdtemp(prefix=f".{name}.cs{os.getpid()}-{start}.", suffix=suffix, dir=parent))


_STALE = None


def clean_stale(folder) -> list[Path]:
    """Remove this project's temporary leftovers in ``folder`` whose process is gone; returns them.

    Only names this module makes are looked at: folders ``.NAME.csPID-START.XXXX.tmp`` / ``.old``
    (:func:`make_temp_folder`) and files ``.NAME.csPID.XXXX.tmp`` (:func:`atomic_write_bytes`), and
    only when the process is dead (or the pid now belongs to a process started at another time). A
    live run's files are never touched; anything else (a user's dot-files) is never touched. The
    check is local: a folder shared by several hosts may hold a live run of another host (don't
    share one output folder between machines).
    """
    import re

    global _STALE
    if _STALE is None:
        _STALE = re.compile(r"^\..+\.cs(\d+)(?:-(\d+))?\.[A-Za-z0-9_]+\.(tmp|old)$")
    folder = Path(folder)
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for e in entries:
        m = _STALE.match(e.name)
        if not m:
            continue
        pid, start = int(m.group(1)), m.group(2)
        try:
            if e.is_dir(follow_symlinks=False):
                if start is None or _alive(pid, start):
                    continue
                shutil.rmtree(e.path, ignore_errors=True)
            elif e.is_file(follow_symlinks=False):
                if _alive(pid, start):
                    continue
                os.unlink(e.path)
            else:
                continue
        except OSError:
            continue
        removed.append(Path(e.path))
    return removed


def replace_folder(tmp: Path, out: Path) -> None:
    """Move the complete folder ``tmp`` to ``out``, swapping an existing ``out`` out in two renames."""
    if out.exists():
        old = make_temp_folder(out.parent, out.name, suffix=".old")
        os.replace(out, old / out.name)
        os.replace(tmp, out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, out)


@contextmanager
def atomic_folder(out, *, overwrite: bool = False, flag: str = "--overwrite", inputs=()) -> Iterator[Path]:
    """``with atomic_folder(out) as tmp:`` write everything into ``tmp``; on a clean exit ``tmp``
    becomes ``out`` (replacing it when ``overwrite``), on any exception it is removed and ``out`` is
    left as it was. Leftovers of killed runs in ``out``'s parent are cleaned first."""
    out = check_output_folder(out, overwrite=overwrite, flag=flag, inputs=inputs)
    out.parent.mkdir(parents=True, exist_ok=True)
    clean_stale(out.parent)
    tmp = make_temp_folder(out.parent, out.name)
    os.chmod(tmp, 0o777 & ~_umask())         # mkdtemp makes it 0700: the folder a user gets follows the umask
    try:
        yield tmp
        replace_folder(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: The marker of a resumable command's folder: which command and which spec wrote it.
RUN_MARKER = ".colorshift-run.json"


def claim_run_folder(out, *, command: str, key: str, overwrite: bool = False, inputs=(),
                     legacy: Callable[[Path], bool] | None = None) -> str:
    """Make ``out`` the folder of a resumable run of ``command`` for the spec ``key`` (its hash).

    Returns ``"new"`` (empty or created), ``"resume"`` (the folder's :data:`RUN_MARKER` names the
    same command and key, or ``legacy(out)`` says it is such a run from before markers) or
    ``"replaced"`` (``overwrite``: the old folder moved aside and removed). A non-empty folder that
    is not this run is refused, so that ``validate`` never writes into an unrelated folder (it
    once overwrote a user's results.csv and report.html, and ``--out /`` filled the root).
    """
    from colorshift.errors import InputError

    out = check_output_folder(out, overwrite=True, inputs=inputs)
    state = "new"
    if out.is_dir() and any(out.iterdir()):
        marker = None
        try:
            marker = json.loads((out / RUN_MARKER).read_text())
        except (OSError, ValueError):
            pass
        ours = isinstance(marker, dict) and marker.get("command") == command
        if ours and marker.get("key") == key:
            state = "resume"
        elif marker is None and legacy is not None and legacy(out):
            state = "resume"
        elif overwrite:
            old = make_temp_folder(out.parent, out.name, suffix=".old")
            os.replace(out, old / out.name)
            shutil.rmtree(old, ignore_errors=True)
            state = "replaced"
        elif ours:
            raise InputError(f"output folder {out} holds a `colorshift {command}` run of another spec "
                             f"({marker.get('key')}, this one is {key}); choose another folder or pass "
                             "--overwrite to replace it")
        else:
            raise InputError(f"output folder {out} is not empty and is not an earlier `colorshift {command}` "
                             "run; choose a new or empty folder, or pass --overwrite to replace it")
    out.mkdir(parents=True, exist_ok=True)
    if state != "resume" or not (out / RUN_MARKER).exists():
        atomic_write_json(out / RUN_MARKER, {"command": command, "key": key})
    clean_stale(out)
    return state
