"""``generate``: plan every sample, render the missing ones on a backend, write the manifest.

Backends are ``concurrent.futures`` executors, so there is one code path for both: a local
process pool (``spawn``, one Dr.Jit thread per worker, workers die with the parent) or a Dask
distributed cluster (``Client(address).get_executor()``). Either runs
:func:`colorshift.validation.datasets.worker.render_sample` on a :class:`~colorshift.validation.datasets.worker.SampleJob`;
the files of a sample depend only on the job, and the manifest is rebuilt from the sample folders
on disk, never from the order in which results come back.

Resume: a run writes ``dataset.json`` first, then each sample folder atomically; a sample counts as
done when its folder holds ``sample.json``. The same command on the same folder skips those
(after checking that the spec, seed and package versions are the ones the folder was made with),
removes the temporary folders a killed run left behind and renders only what is missing. The
manifest exists only when every sample does.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import copy
import fcntl
import multiprocessing
import os
import shutil
import sys
import time
from dataclasses import dataclass
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from colorshift.errors import InputError

from colorshift.validation.datasets.manifest import (DATASET_JSON, DATASET_SCHEMA, GROUND_TRUTH_MAPS, LOCK_FILE, MANIFEST_CSV,
                               MANIFEST_PARQUET, SAMPLE_JSON, SAMPLES_DIR, UNCHECKSUMMED, code_fingerprint, manifest_row,
                               read_dataset_json, sample_dir, sha256_file, write_manifest)
from colorshift.validation.datasets.spec import DatasetSpec, describe_sample, load_dataset_spec, parse_dataset_spec, plan_sample
from colorshift.validation.datasets.worker import NUMPY_THREAD_VARS, SampleJob, init_process, render_sample
from colorshift.files import atomic_write_json, read_json

MAX_WORKERS = 256
#: Without a progress bar (--quiet), one progress line per this many seconds, for log files.
LOG_EVERY_S = 60.0
#: How long to try reaching a Dask scheduler before giving up.
SCHEDULER_TIMEOUT_S = 20


class DatasetError(RuntimeError):
    """A run that could not finish for a reason other than bad input (a worker died)."""


@dataclass(frozen=True)
class GenerateSummary:
    out_dir: Path
    n_samples: int
    rendered: int          # rendered by this run
    existing: int          # found complete, skipped
    seconds: float
    backend: str
    workers: int | None    # local pool size (None on Dask)

    @property
    def samples_per_minute(self) -> float:
        return 60.0 * self.rendered / self.seconds if self.seconds > 0 else float("nan")


# --- dataset.json, lock, resume -----------------------------------------------------------------

def dataset_info(spec: DatasetSpec) -> dict:
    """The content of dataset.json: a pure function of the spec, the base scene and the seed."""
    from colorshift.sim.render.output import versions

    return {
        "schema": DATASET_SCHEMA,
        "name": spec.name,
        "description": spec.description,
        "n_samples": spec.n_samples,
        "root_seed": spec.root_seed,
        "samples_per_point": spec.samples_per_point,
        "grid_points": spec.grid_points,
        "varied_keys": list(spec.varied_keys),
        "sample_id_digits": spec.id_width,
        "spec_file": spec.path.name,
        "spec": spec.raw,
        "spec_sha256": spec.spec_sha256,
        "base_scene": {"file": spec.scene_ref, "toml": spec.scene_text,
                       "sha256": sha256_file(spec.scene_path)},
        "seeding": "sample i: numpy SeedSequence(root_seed, spawn_key=(i,)) = SeedSequence(root_seed).spawn(n)[i]; "
                   "render.seed and isp.seed from its child (i, 0) unless the spec sets them; each [random] key "
                   "from its child (i, 1, crc32(key)); [grid] point i // samples_per_point, last axis fastest",
        "checksums": {"algorithm": "sha256", "covers": "every file of samples/<id>/ except the excluded ones",
                      "excluded": list(UNCHECKSUMMED)},
        "ground_truth_maps": GROUND_TRUTH_MAPS,
        "versions": versions(),
        "code_sha256": code_fingerprint(),
    }


def _check_resumable(out: Path, info: dict) -> None:
    old = read_dataset_json(out)
    if old.get("spec_sha256") != info["spec_sha256"]:
        from colorshift.validation.datasets.spec import spec_difference
        what = (f"spec ({spec_difference(old.get('spec') or {}, info['spec'])})" if old.get("spec") != info["spec"] else
                "base scene" if old.get("base_scene", {}).get("sha256") != info["base_scene"]["sha256"]
                else f"root seed ({old.get('root_seed')} -> {info['root_seed']})")
        raise InputError(f"{out} holds a dataset made with a different {what}; use another --out "
                         "(or delete it) to make this one")
    if old.get("code_sha256") != info["code_sha256"]:
        raise InputError(f"{out} was started with other colorshift code (sim/ or the dataset modules changed); "
                         "resuming would mix samples of two versions: use another --out")
    if old.get("versions") != info["versions"]:
        diff = [f"{k} {old.get('versions', {}).get(k)} -> {v}" for k, v in info["versions"].items()
                if old.get("versions", {}).get(k) != v]
        raise InputError(f"{out} was made with other package versions ({'; '.join(diff)}); resuming would mix "
                         "them and break bit-for-bit reproducibility: use that environment or another --out")


@contextlib.contextmanager
def _locked(out: Path):
    """One generate per folder at a time (the kernel drops the lock when a process dies, even kill -9)."""
    fd = os.open(out / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise InputError(f"another `colorshift dataset generate` is writing {out}; wait for it to finish") from None
        yield
    finally:
        os.close(fd)


def _remove_leftovers(out: Path) -> int:
    """Temporary folders of writes a killed run never finished (hidden: .<id>.*.tmp)."""
    n = 0
    samples = out / SAMPLES_DIR
    if samples.is_dir():
        for p in samples.iterdir():
            if p.name.startswith(".") and (p.name.endswith(".tmp") or p.name.endswith(".old")):
                shutil.rmtree(p, ignore_errors=True)
                n += 1
    return n


def _sample_record_problem(folder: Path, sample_id: str) -> str | None:
    """Why a finished sample's sample.json cannot be reused (None: it can): unreadable, not this
    sample, or listing files that are missing or of another size (a damaged or edited sample)."""
    try:
        record = read_json(folder / SAMPLE_JSON)
    except (OSError, ValueError, RecursionError) as exc:
        return f"unreadable ({type(exc).__name__})"
    if not isinstance(record, dict) or record.get("sample_id") != sample_id:
        return "is not this sample's record"
    files = record.get("files")
    if not isinstance(files, dict) or not all(isinstance(v, dict) for v in files.values()):
        return "has no file list"
    for name, want in files.items():
        f = folder / str(name)
        if "/" in str(name) or not f.is_file() or f.stat().st_size != want.get("bytes"):
            return f"lists {name}, which is missing or of another size"
    return None


def _is_done(out: Path, sample_id: str) -> bool:
    folder = sample_dir(out, sample_id)
    if (folder / SAMPLE_JSON).is_file():
        bad = _sample_record_problem(folder, sample_id)
        if bad is None:
            return True
        # Generate's own sample folder, damaged: set it aside and render the sample again.
        from colorshift.files import make_temp_folder

        print(f"colorshift dataset: {folder / SAMPLE_JSON} {bad}; rendering the sample again", file=sys.stderr)
        aside = make_temp_folder(folder.parent, sample_id, suffix=".old")
        os.replace(folder, aside / sample_id)
        shutil.rmtree(aside, ignore_errors=True)
        return False
    if folder.exists():
        raise InputError(f"{folder} exists without {SAMPLE_JSON}: it was not written by generate; "
                         "delete it and run again to render it")
    return False


# --- backends -----------------------------------------------------------------------------------

@contextlib.contextmanager
def _numpy_single_threaded():
    """Children spawned inside inherit one BLAS/OpenMP thread (the parent is not affected)."""
    saved = {k: os.environ.get(k) for k in NUMPY_THREAD_VARS}
    os.environ.update({k: "1" for k in NUMPY_THREAD_VARS})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextlib.contextmanager
def process_pool(workers: int, threads: int):
    """A local pool of ``workers`` spawned processes, each one Dr.Jit thread (``threads``)."""
    with _numpy_single_threaded():
        ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                    initializer=init_process, initargs=(threads, os.getpid()))
        try:
            yield ex
        finally:
            ex.shutdown(wait=True, cancel_futures=True)


@contextlib.contextmanager
def dask_executor(address: str):
    """A ``concurrent.futures`` view of a Dask distributed cluster."""
    try:
        from distributed import Client
    except ImportError:
        raise InputError("--scheduler needs Dask distributed: pip install 'colorshift[dask]'") from None
    try:
        client = Client(address, timeout=f"{SCHEDULER_TIMEOUT_S}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        executor = client.get_executor(pure=False)
        # Keep every worker thread busy with some queued behind (more if the cluster is large).
        executor.window = max(64, 2 * sum(client.nthreads().values()))
        yield executor
    finally:
        client.close()


# --- the run ------------------------------------------------------------------------------------

def _check_options(workers, scheduler, threads_per_worker):
    if scheduler is not None and workers is not None:
        raise InputError("--workers sets the local process pool; with --scheduler the Dask cluster's workers "
                         "render (start them with `dask worker ADDRESS --nthreads 1 --nworkers N`)")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or not 1 <= workers <= MAX_WORKERS):
        raise InputError(f"--workers must be from 1 to {MAX_WORKERS}, not {workers!r}")
    if isinstance(threads_per_worker, bool) or not isinstance(threads_per_worker, int) \
            or not 1 <= threads_per_worker <= 1024:
        raise InputError(f"--threads-per-worker must be from 1 to 1024, not {threads_per_worker!r}")
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise InputError("--scheduler takes a Dask scheduler address such as tcp://10.0.0.1:8786")


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def generate(spec_path, out_dir, *, workers: int | None = None, scheduler: str | None = None,
             threads_per_worker: int = 1, seed: int | None = None, progress: bool | str = True) -> GenerateSummary:
    """Generate (or finish) the dataset of ``spec_path`` (a file, or a parsed :class:`DatasetSpec`)
    in ``out_dir``.

    ``workers``: local processes (default: the CPUs this process may use); ``scheduler``: a Dask
    scheduler address instead; ``seed`` replaces the spec's root seed; ``progress``: True a bar,
    ``"log"`` a plain line per minute on stderr (``--quiet``), False nothing. A script that calls this
    with the local pool needs the usual ``if __name__ == "__main__":`` guard (``spawn``).
    """
    t0 = time.perf_counter()
    _check_options(workers, scheduler, threads_per_worker)
    if progress not in (True, False, "log"):
        raise InputError(f"progress must be True, False or 'log', not {progress!r}")
    if isinstance(spec_path, DatasetSpec):
        spec = spec_path if seed is None else parse_dataset_spec(spec_path.raw, path=spec_path.path, seed=seed)
    else:
        spec = load_dataset_spec(spec_path, seed=seed)
    plans = [plan_sample(spec, i) for i in range(spec.n_samples)]   # every scene checked up front
    out = Path(out_dir).resolve()
    info = dataset_info(spec)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} is a file; it must be a folder")
    if out.is_dir() and any(out.iterdir()):
        if not (out / DATASET_JSON).is_file():
            raise InputError(f"--out {out} exists, is not empty and holds no dataset; choose an empty or new folder")
        _check_resumable(out, info)
    # Every scene still to render is built once here (no Mitsuba; ~20 ms each, 1-2 % of a render), so
    # a combination the scene builder refuses fails before anything is written, not hours into a run.
    missing = [p for p in plans if not (sample_dir(out, p.sample_id) / SAMPLE_JSON).is_file()
               or _sample_record_problem(sample_dir(out, p.sample_id), p.sample_id) is not None]
    _resolve_all(missing, progress is True)
    backend = "dask" if scheduler else "process-pool"
    n_workers = None if scheduler else min(workers or default_workers(), max(1, len(missing)))
    if not missing:
        ctx = contextlib.nullcontext(None)
    else:    # the backend first, so an unreachable scheduler also leaves nothing behind
        ctx = dask_executor(scheduler) if scheduler else process_pool(n_workers, threads_per_worker)
    with ctx as executor:
        out.mkdir(parents=True, exist_ok=True)
        with _locked(out):
            if not (out / DATASET_JSON).is_file():
                atomic_write_json(out / DATASET_JSON, info)
            (out / SAMPLES_DIR).mkdir(exist_ok=True)
            _remove_leftovers(out)
            todo = [p for p in plans if not _is_done(out, p.sample_id)]
            if todo:
                if executor is None:
                    raise DatasetError(f"samples of {out} disappeared while the run started; run it again")
                for name in (MANIFEST_PARQUET, MANIFEST_CSV):   # a manifest means: every sample is there
                    (out / name).unlink(missing_ok=True)
                jobs = [SampleJob(str(out), p, threads_per_worker, backend, info["code_sha256"],
                                  info["versions"]) for p in todo]
                _run(executor, jobs, total=len(plans), done=len(plans) - len(todo),
                     window=executor.window if scheduler else 2 * n_workers, progress=progress, name=spec.name)
            write_manifest(out, [_row(out, p) for p in plans], spec.varied_keys)
    return GenerateSummary(out, len(plans), len(todo), len(plans) - len(todo), time.perf_counter() - t0,
                           backend, n_workers)


def _resolve_all(plans, progress: bool) -> None:
    from tqdm import tqdm

    from colorshift.sim.scene.resolve import resolve

    for plan in tqdm(plans, unit="scene", desc="checking scenes", delay=2.0, disable=not progress,
                     file=sys.stderr, leave=False):
        spec = copy.deepcopy(plan.scene)
        spec["scene"]["base_dir"] = plan.base_dir
        try:
            resolve(spec)
        except InputError as exc:
            raise InputError(f"{describe_sample(plan.index, plan.params)}: {exc}") from None


def _row(out: Path, plan) -> dict:
    path = sample_dir(out, plan.sample_id) / SAMPLE_JSON
    if not path.is_file():
        raise DatasetError(f"{path} is missing after the run; run the same command again")
    try:
        return manifest_row(out, read_json(path), sha256_file(path), path.stat().st_size)
    except (ValueError, KeyError, TypeError, IndexError, AttributeError) as exc:
        raise DatasetError(f"{path} is damaged ({type(exc).__name__}: {exc}); run the same command again "
                           "to render that sample again") from None


class _Progress:
    """A tqdm bar (rate, ETA) or, for log files, a plain line every ``log_every_s`` seconds."""

    def __init__(self, *, total: int, done: int, name: str, bar: bool, log_every_s: float = LOG_EVERY_S):
        from tqdm import tqdm

        self.total, self.count, self.first, self.name = total, done, done, name
        self.log_every_s = log_every_s
        self.t0 = self.last = time.monotonic()
        self.bar = tqdm(total=total, initial=done, unit="sample", desc=name, file=sys.stderr,
                        dynamic_ncols=True, smoothing=0.1) if bar else None

    def update(self) -> None:
        self.count += 1
        if self.bar is not None:
            self.bar.update(1)
        elif time.monotonic() - self.last >= self.log_every_s:
            self.last = time.monotonic()
            per_min = 60.0 * (self.count - self.first) / max(self.last - self.t0, 1e-9)
            eta = (self.total - self.count) / per_min if per_min > 0 else float("inf")
            print(f"{time.strftime('%H:%M:%S')} {self.name}: {self.count}/{self.total} samples, "
                  f"{per_min:.1f} samples/min, ETA {eta:.0f} min", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _run(executor, jobs, *, total: int, done: int, window: int, progress: bool | str, name: str,
         task=render_sample) -> None:
    """Submit at most ``window`` jobs at a time; on the first failure cancel the rest and raise.

    ``task`` is :func:`~colorshift.validation.datasets.worker.render_sample` except in tests of this loop."""
    bar = _Progress(total=total, done=done, name=name, bar=progress is True,
                    log_every_s=LOG_EVERY_S if progress == "log" else float("inf"))
    pending = iter(jobs)
    running: dict = {}
    failure: tuple | None = None
    try:
        while True:
            while failure is None and len(running) < window:
                job = next(pending, None)
                if job is None:
                    break
                running[executor.submit(task, job)] = job
            if not running:
                break
            finished, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                job = running.pop(fut)
                if fut.cancelled():
                    continue
                exc = fut.exception()
                if exc is None:
                    bar.update()
                elif failure is None:
                    failure = (job, exc)
                    for other in running:
                        other.cancel()
    except BaseException:
        for fut in running:
            fut.cancel()
        raise
    finally:
        bar.close()
    if failure is not None:
        job, exc = failure
        where = f"dataset sample {job.plan.index} ({job.plan.sample_id})"
        kept = "the samples already written are kept"
        if isinstance(exc, InputError):
            raise InputError(f"{where}: {exc}; {kept}") from None
        if isinstance(exc, BrokenProcessPool):
            raise DatasetError(f"a worker process died while rendering ({where} or another; out of memory or "
                               f"killed?); {kept}: run the same command again to resume") from None
        raise DatasetError(f"{where} failed: {type(exc).__name__}: {exc}; {kept}") from exc
