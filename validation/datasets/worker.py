"""Rendering one dataset sample: the task every backend (process pool, Dask) runs.

:func:`render_sample` is a plain module-level function of a picklable :class:`SampleJob`, so a
``concurrent.futures`` process pool and a Dask cluster run exactly the same code. It renders the
sample's scene, writes the files of ``colorshift render`` into a temporary folder beside the
sample's folder, adds ``sample.json`` (seeds, parameters, sha256 of every other checksummed file)
and renames the folder into place: a sample folder exists complete or not at all, even after
``kill -9``.

Why a worker runs Dr.Jit on one thread: the LLVM backend otherwise starts a thread per core in
every process, and N such processes on N cores fight over them; one thread each makes N workers
scale. Dr.Jit/LLVM must not be forked once initialised, so pools use the ``spawn`` start method
and each process initialises itself once (:func:`init_process`) and then renders many samples,
reusing its compiled kernels.
"""

from __future__ import annotations

import copy
import ctypes
import dataclasses
import errno
import json
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from colorshift.errors import InputError

from colorshift.validation.datasets.manifest import (SAMPLE_JSON, TIMING_JSON, checksum_folder, code_fingerprint, fsync_folder_files,
                               sample_dir, sample_record, write_json_file)

#: Environment variables that cap numpy's BLAS/OpenMP threads; set before a worker imports numpy.
NUMPY_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
                     "VECLIB_MAXIMUM_THREADS")
_PR_SET_PDEATHSIG = 1
_THREADS: int | None = None
_RENDER_LOCK = threading.Lock()


@dataclass(frozen=True)
class SampleJob:
    """What a worker needs to render one sample (small and picklable)."""

    out_dir: str            # the dataset folder, absolute (shared by every worker)
    plan: object            # colorshift.validation.datasets.spec.SamplePlan
    threads: int            # Dr.Jit threads of the worker process
    backend: str            # "process-pool" or "dask": recorded in timing.json
    code_sha256: str        # the client's code_fingerprint(): a worker running other code refuses
    versions: dict          # the client's package versions: likewise


def init_process(threads: int, parent_pid: int | None = None) -> None:
    """Once per worker process: Dr.Jit thread count (before the backend starts) and, for a local
    pool (``parent_pid`` given), death with the parent, so a ``kill -9`` of ``generate`` leaves no
    orphan rendering on."""
    global _THREADS
    if parent_pid is not None and sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):   # no prctl: orphans finish their sample, which is harmless
            pass
        if os.getppid() != parent_pid:      # the parent died before prctl took effect
            os._exit(1)
    if _THREADS == threads:
        return
    from colorshift.sim import llvm

    llvm.configure()                        # before Dr.Jit is imported (docs/design.md section 4)
    import drjit as dr

    dr.set_thread_count(int(threads))
    _THREADS = threads


def render_sample(job: SampleJob) -> dict:
    """Render and write one sample; returns a small summary (status, seconds, host).

    One render at a time per process: a Dask worker with several threads would otherwise run
    Mitsuba concurrently in one process, which the project has never tested."""
    with _RENDER_LOCK:
        return _render_sample(job)


def _check_same_software(job: SampleJob) -> None:
    from colorshift.sim.render.output import versions

    if code_fingerprint() != job.code_sha256 or versions() != job.versions:
        import socket

        raise InputError(f"the worker on {socket.gethostname()} runs other colorshift code or package versions "
                         "than the generate command; install the same environment on every worker")


def _render_sample(job: SampleJob) -> dict:
    init_process(job.threads)
    t0 = time.perf_counter()
    plan = job.plan
    target = sample_dir(job.out_dir, plan.sample_id)
    if (target / SAMPLE_JSON).is_file():
        return _summary(plan, "exists", t0)
    _check_same_software(job)

    from colorshift.sim.render.output import write_render
    from colorshift.sim.render.render import Renderer
    from colorshift.sim.scene.resolve import resolve

    spec = copy.deepcopy(plan.scene)
    spec["scene"]["base_dir"] = plan.base_dir        # resolve finds mesh files from the real folder
    resolved = dataclasses.replace(resolve(spec), spec=plan.scene)   # meta.json gets the portable one
    result = Renderer(resolved).render(progress=False)

    def commit(tmp: Path) -> None:
        meta = json.loads((tmp / "meta.json").read_text())
        write_json_file(tmp / SAMPLE_JSON, sample_record(plan, meta, checksum_folder(tmp)))
        timing_path = tmp / TIMING_JSON
        timing = json.loads(timing_path.read_text())
        timing.update({"backend": job.backend, "sample_s": time.perf_counter() - t0,
                       "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
        timing_path.write_text(json.dumps(timing, indent=1))
        share_with_group(tmp)
        fsync_folder_files(tmp)

    try:
        write_render(result, target, timings_file=TIMING_JSON, before_commit=commit)
    except (InputError, OSError) as exc:
        # Another worker (a Dask retry, an orphan of a killed run) finished this sample first:
        # its files are the same bytes, so keep them.
        duplicate = isinstance(exc, InputError) or getattr(exc, "errno", None) in (errno.ENOTEMPTY, errno.EEXIST)
        if duplicate and (target / SAMPLE_JSON).is_file():
            return _summary(plan, "exists", t0)
        raise
    return _summary(plan, "rendered", t0)


def share_with_group(folder: Path) -> None:
    """Folder and files as the umask allows (mkdtemp and mkstemp make them 0700 / 0600, which
    colleagues on a shared disk cannot read)."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(folder, 0o777 & ~mask)
    for p in folder.iterdir():
        if p.is_file():
            os.chmod(p, 0o666 & ~mask)


def _summary(plan, status: str, t0: float) -> dict:
    import socket

    return {"index": plan.index, "sample_id": plan.sample_id, "status": status,
            "seconds": time.perf_counter() - t0, "host": socket.gethostname(), "pid": os.getpid()}
