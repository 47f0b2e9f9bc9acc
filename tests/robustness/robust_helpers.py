"""Helpers of the robustness tests: the CLI in a subprocess, and the one-line-error promise."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: A scene small enough to render in a second with the analytic integrator.
SMALL = ["camera.width=16", "camera.height=9", 'render.integrator="analytic"']


def cli(*args, env=None, cwd=None, timeout=120):
    """Run ``python -m colorshift ARGS`` in a subprocess: (exit code, stdout, stderr)."""
    import os
    import subprocess

    res = subprocess.run([sys.executable, "-m", "colorshift", *map(str, args)], capture_output=True, text=True,
                         env={**os.environ, **(env or {})}, cwd=cwd, timeout=timeout)
    return res.returncode, res.stdout, res.stderr


def one_line_error(code, err, *, match=""):
    """The project's promise: exit 2, one line `colorshift: error: ...`, no traceback."""
    lines = [l for l in err.splitlines() if l.strip()]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("colorshift: error: "), err
    assert "Traceback" not in err
    assert match in lines[0], lines[0]
    return lines[0]


