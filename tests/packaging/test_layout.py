"""The layout the architecture promises: one top-level name, the import rules between the steps of
the pipeline, every package listed, and nothing that points outside the repository."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: repository folder -> the package it is installed as
FOLDERS = {"colorshift": "colorshift", "sim": "colorshift.sim", "estimator": "colorshift.estimator",
           "validation": "colorshift.validation", "scenes": "colorshift.scenes"}


def _modules(folder: str):
    for path in sorted((ROOT / folder).rglob("*.py")):
        yield path, ast.parse(path.read_text(), filename=str(path))


def _imported(tree: ast.AST, package: str, path: Path) -> set[str]:
    """Absolute names of everything a module imports (relative imports resolved)."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                if path.name != "__init__.py" or node.level > 1:
                    base = base[: len(base) - (node.level - (path.name == "__init__.py"))]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            names.add(mod)
            names.update(f"{mod}.{a.name}" for a in node.names)
    return names


def _package_of(folder: str, path: Path) -> str:
    rel = path.relative_to(ROOT / folder).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join([FOLDERS[folder], *parts]) if path.name == "__init__.py" else ".".join(
        [FOLDERS[folder], *parts[:-1]])


@pytest.mark.parametrize("folder, forbidden", [
    ("sim", ("colorshift.estimator", "colorshift.validation", "colorshift.cli")),
    ("estimator", ("colorshift.sim", "colorshift.validation", "colorshift.cli", "mitsuba", "drjit")),
    ("validation", ("colorshift.cli",)),
])
def test_the_import_rules_between_the_steps_hold(folder, forbidden):
    bad = []
    for path, tree in _modules(folder):
        for name in _imported(tree, _package_of(folder, path), path):
            if any(name == f or name.startswith(f + ".") for f in forbidden):
                bad.append(f"{path.relative_to(ROOT)} imports {name}")
    assert not bad, "\n".join(bad)


def test_no_module_imports_the_old_top_level_names():
    bad = []
    for folder in ("colorshift", "sim", "estimator", "validation", "benchmarks", "tests"):
        for path, tree in _modules(folder):
            for node in ast.walk(tree):
                mods = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                        [node.module] if isinstance(node, ast.ImportFrom) and not node.level and node.module
                        else [])
                bad += [f"{path.relative_to(ROOT)}: {m}" for m in mods
                        if m.split(".")[0] in ("sim", "estimator", "validation")]
    assert not bad, "\n".join(bad)


def test_pyproject_lists_every_package_folder():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(cfg["packages"])
    assert cfg["package-dir"] == {v: k for k, v in FOLDERS.items()}
    found = {FOLDERS["scenes"]}
    for folder in ("colorshift", "sim", "estimator", "validation"):
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder)
            found.add(".".join([FOLDERS[folder], *rel.parts]))
    assert listed == found


def test_nothing_in_the_repository_points_outside_it():
    out = subprocess.run(["git", "grep", "-nE", r"\.\./shared|DESIGN\.md", "--", "."], cwd=ROOT,
                         capture_output=True, text=True)
    hits = [line for line in out.stdout.splitlines() if not line.startswith("tests/packaging/")]
    assert not hits, "\n".join(hits)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    # Built from a copy of the working tree's files (tracked or not ignored), so that neither a stale
    # build/ folder nor anything ignored can slip into the wheel.
    src, out = tmp_path_factory.mktemp("src"), tmp_path_factory.mktemp("wheel")
    listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT,
                            capture_output=True, check=True).stdout.decode().split("\0")
    for rel in filter(None, listed):
        if (ROOT / rel).is_file():
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, src / rel)
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(src)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.fail(f"pip wheel failed:\n{proc.stderr[-2000:]}")
    (whl,) = out.glob("colorshift-*.whl")
    return whl


@pytest.mark.slow
def test_the_wheel_installs_one_top_level_name_and_ships_the_scenes(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names if not n.split("/")[0].endswith((".dist-info", ".data"))}
    assert top == {"colorshift"}
    for needed in ("colorshift/scenes/thesis/depth-8.3m_range-2.0m.toml", "colorshift/scenes/sweeps/thesis.toml",
                   "colorshift/scenes/README.md", "colorshift/sim/data/pope_fry_1997_aw.csv"):
        assert needed in names
    assert not any(n.startswith(("colorshift/benchmarks", "benchmarks/", "tests/")) for n in names)


@pytest.mark.slow
def test_the_demo_runs_from_the_installed_wheel_outside_the_repository(wheel, tmp_path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    # The unpacked wheel comes first on the path, so `colorshift` is imported from it, not the checkout.
    env = {"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    probe = subprocess.run([sys.executable, "-c", "import colorshift, colorshift.sim; "
                            "print(colorshift.__file__); print(colorshift.scenes_dir())"],
                           cwd=tmp_path, env=env, capture_output=True, text=True, check=True)
    assert all(line.startswith(str(site)) for line in probe.stdout.split()), probe.stdout
    run = subprocess.run([sys.executable, "-m", "colorshift", "demo", "--quick", "--out", str(tmp_path / "demo")],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    assert (tmp_path / "demo" / "validation" / "report.html").is_file()
    assert f"report: {tmp_path / 'demo'}" in run.stdout
