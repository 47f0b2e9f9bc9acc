"""Category "leftovers": a run killed with SIGKILL in the middle of its final write leaves its
temporary folder; the next run cleans it - only the project's own, only once its owner is dead."""

import os
import signal
import subprocess
import sys
import textwrap

from colorshift.files import clean_stale, make_temp_folder

KILLED_WRITE = textwrap.dedent("""
    import os, signal, sys
    from colorshift.files import atomic_folder, atomic_write_bytes
    out = sys.argv[1]
    with atomic_folder(out) as tmp:
        (tmp / "unfiltered.exr").write_bytes(b"x" * 100000)
        atomic_write_bytes(os.path.join(os.path.dirname(out), "results.csv"), b"ok")   # a finished file
        os.kill(os.getpid(), signal.SIGKILL)                                         # killed mid-write
""")


def _killed_run(tmp_path):
    out = tmp_path / "pair"
    proc = subprocess.run([sys.executable, "-c", KILLED_WRITE, str(out)], capture_output=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL
    return out


def test_kill_9_during_the_final_write_leaves_only_a_hidden_folder_that_is_cleaned(tmp_path):
    out = _killed_run(tmp_path)
    assert not out.exists()                                   # nothing half-written under the real name
    left = [p for p in tmp_path.iterdir() if p.name.startswith(".pair.")]
    assert len(left) == 1 and f".cs" in left[0].name and (left[0] / "unfiltered.exr").is_file()
    removed = clean_stale(tmp_path)
    assert removed == left and not left[0].exists()
    assert (tmp_path / "results.csv").read_bytes() == b"ok"   # finished files are never touched


def test_the_next_render_cleans_the_leftover(tmp_path):
    from robust_helpers import ROOT, SMALL, cli

    _killed_run(tmp_path)
    code, _, err = cli("render", ROOT / "scenes" / "smoke.toml", "--out", tmp_path / "pair", "--quiet",
                       *sum((["--set", s] for s in SMALL), []))
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pair", "results.csv"]
    assert not [p for p in (tmp_path / "pair").iterdir() if p.name.startswith(".")]


def test_a_live_run_and_a_users_files_are_never_cleaned(tmp_path):
    live = make_temp_folder(tmp_path, "mine")                   # this process: alive
    user = tmp_path / ".pair.cs999999.abcd.tmp"                 # like ours, but no process start time
    user.mkdir()
    (tmp_path / ".hidden").write_text("a user's dot-file")
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        other = tmp_path / f".x.cs{sleeper.pid}.abcd.tmp"       # a live process's temporary file
        other.write_text("writing")
        assert clean_stale(tmp_path) == []
        assert live.is_dir() and user.is_dir() and other.is_file() and (tmp_path / ".hidden").is_file()
    finally:
        sleeper.kill()
        sleeper.wait()
    assert clean_stale(tmp_path) == [other]                      # its owner is gone now


def test_a_reused_pid_does_not_keep_a_leftover_for_ever(tmp_path):
    """A folder named for a pid that is alive now but started at another time: the owner is gone."""
    stale = make_temp_folder(tmp_path, "pair")
    renamed = tmp_path / f".pair.cs{os.getppid()}-1.abcd.tmp"   # the parent process, "started" at tick 1
    stale.rename(renamed)
    assert clean_stale(tmp_path) == [renamed]
