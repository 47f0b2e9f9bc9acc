"""Category "tracebacks instead of one line" and "format": every bad input, damaged file and
fault of the issue's list ends in one line `colorshift: error: ...`, exit 2."""

import json
import os

import pytest

from colorshift.cli import main
from robust_helpers import ROOT, SMALL, cli, one_line_error

SMOKE = ROOT / "scenes" / "smoke.toml"


def _run(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("override, match", [
    ("camera.depth_m=nan", "camera.depth_m = nan"),
    ("camera.depth_m.x=5", "is a value, not a table"),
    ("camera.depth_m=inf", "camera.depth_m = inf"),
    ("camera.depth_m=1e6", "up to 200"),
    ("render.spp=" + "9" * 300, "(300 characters)"),
    ("isp.exposure=1e300", "EV is outside"),
    ("objects.0.kind=[1]", "is not a kind"),
    ("isp.bit_depth=0", "isp.bit_depth = 0"),
    ("objects.7.material=1", "no object"),
])
def test_bad_overrides_are_one_line(capsys, tmp_path, override, match):
    code, _, err = _run(capsys, "render", SMOKE, "--out", tmp_path / "o", "--set", override)
    line = one_line_error(code, err, match=match)
    assert len(line) < 400          # no 300-digit number in the message
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("content", [b"\xff\xfe\x00binary\x00", b"", b"[grid\n", b"grid = 5\n",
                                     b"a = " + b"[" * 5000 + b"]" * 5000 + b"\n"])
def test_a_broken_sweep_spec_is_one_line(capsys, tmp_path, content):
    spec = tmp_path / "spec.toml"
    spec.write_bytes(content)
    code, _, err = _run(capsys, "validate", spec, "--out", tmp_path / "o", "--quiet")
    one_line_error(code, err)
    assert not (tmp_path / "o").exists()


def test_a_fifo_or_a_device_as_the_scene_neither_hangs_nor_fills_memory(tmp_path):
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    for scene in (fifo, "/dev/zero"):
        code, _, err = cli("render", scene, "--out", tmp_path / "o", timeout=60)
        one_line_error(code, err, match="not a regular file")


def test_a_deeply_nested_scene_is_one_line(capsys, tmp_path):
    scene = tmp_path / "deep.toml"
    scene.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    code, _, err = _run(capsys, "render", scene, "--out", tmp_path / "o")
    one_line_error(code, err, match="nested too deeply")


def test_a_folder_as_the_scene_is_one_line(capsys, tmp_path):
    code, _, err = _run(capsys, "render", tmp_path, "--out", tmp_path / "o")
    one_line_error(code, err)


@pytest.mark.parametrize("args, match", [
    (["render"], "Missing argument"),
    (["render", "x.toml"], "Missing option '--out'"),
    (["render", "--bogus"], "No such option"),
    (["estimate", "--method", "nope"], "Invalid value"),
    (["no-such-command"], "No such command"),
    (["validate", "x.toml", "--out"], "requires an argument"),
])
def test_click_usage_errors_are_one_line(capsys, args, match):
    code, _, err = _run(capsys, *args)
    one_line_error(code, err, match=match)


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    out = tmp_path_factory.mktemp("pair") / "p"
    code, _, err = cli("render", SMOKE, "--out", out, "--quiet", *sum((["--set", s] for s in SMALL), []))
    assert code == 0, err
    return out


def _edit(meta, path, value):
    node = meta
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[k]
    if value is KeyError:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return meta


@pytest.mark.parametrize("path, value", [
    ("camera.depth_m", "deep"), ("camera.width", -3), ("water", []),
    ("camera.sensitivity", "no such camera"), ("water.type", 5),
    ("images.unfiltered.exposure_scale", 0), ("sun.zenith_deg", 1e400), ("camera.depth_m", 5000.0),
])
def test_hand_edited_meta_json_is_one_line(capsys, tmp_path, pair, path, value):
    meta = _edit(json.loads((pair / "meta.json").read_text()), path, value)
    m = tmp_path / "meta.json"
    m.write_text(json.dumps(meta))
    code, _, err = _run(capsys, "estimate", "--unfiltered", pair / "unfiltered.png", "--filtered",
                        pair / "filtered.png", "--meta", m, "--method", "beer-lambert", "--out", tmp_path / "e",
                        "--quiet")
    one_line_error(code, err)
    assert not (tmp_path / "e").exists()


@pytest.mark.parametrize("path", ["images", "isp"])
def test_optional_sections_removed_from_meta_json_work_or_are_one_line(capsys, tmp_path, pair, path):
    """Sections a version-0 file may lack: the estimate works (exit 0) or says why in one line."""
    meta = _edit(json.loads((pair / "meta.json").read_text()), path, KeyError)
    m = tmp_path / "meta.json"
    m.write_text(json.dumps(meta))
    code, _, err = _run(capsys, "estimate", "--unfiltered", pair / "unfiltered.png", "--filtered",
                        pair / "filtered.png", "--meta", m, "--method", "beer-lambert", "--out", tmp_path / "e",
                        "--quiet", "--no-figures")
    if code != 0:
        one_line_error(code, err)
    assert "Traceback" not in err


def test_meta_json_that_is_not_json_or_binary_is_one_line(capsys, tmp_path, pair):
    for data in (b"{", b"\x00\xff" * 10, b"[1, 2]", b"NaN", b"{" * 100000 + b"}" * 100000):
        m = tmp_path / "meta.json"
        m.write_bytes(data)
        code, _, err = _run(capsys, "estimate", "--unfiltered", pair / "unfiltered.png", "--filtered",
                            pair / "filtered.png", "--meta", m, "--method", "beer-lambert", "--out",
                            tmp_path / "e", "--quiet")
        one_line_error(code, err)


def test_library_warnings_do_not_leak(capsys, tmp_path, pair):
    """numpy's divide-by-zero etc. inside an estimate: no stray lines on stderr."""
    code, _, err = _run(capsys, "estimate", "--unfiltered", pair / "unfiltered.png", "--filtered",
                        pair / "filtered.png", "--method", "thesis", "--out", tmp_path / "e", "--quiet",
                        "--no-figures")
    assert code == 0, err
    assert "Warning" not in err and err.strip() == ""


def test_an_internal_error_is_one_line_without_a_traceback(capsys, monkeypatch, tmp_path):
    import colorshift.sim.scene.spec as spec

    def boom(*a, **k):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(spec, "load_scene", boom)
    monkeypatch.delenv("COLORSHIFT_DEBUG", raising=False)
    code = main(["render", str(SMOKE), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert err.startswith("colorshift: internal error: ZeroDivisionError: a bug")


def test_a_full_file_system_is_one_line(capsys, monkeypatch, tmp_path, pair):
    """ENOSPC while writing the output: one line naming the reason; no half-written folder."""
    import errno

    import colorshift.estimator.io as eio

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", "maps.exr")

    monkeypatch.setattr(eio, "write_exr", full)
    code, _, err = _run(capsys, "estimate", "--unfiltered", pair / "unfiltered.png", "--filtered",
                        pair / "filtered.png", "--method", "thesis", "--out", tmp_path / "e", "--quiet")
    one_line_error(code, err, match="No space left on device")
    assert sorted(p.name for p in tmp_path.iterdir()) == []
