"""``colorshift estimate``: files in, maps out, atomically; clear errors otherwise."""

import json

import numpy as np
import pytest
from conftest import pair
from PIL import Image

from colorshift.estimator import io as eio


def _write_pair(tmp_path, p, fmt="png"):
    u, f = tmp_path / f"u.{fmt}", tmp_path / f"f.{fmt}"
    if fmt == "exr":
        eio.write_exr(u, {c: p.unfiltered[..., k] for k, c in enumerate("RGB")})
        eio.write_exr(f, {c: p.filtered[..., k] for k, c in enumerate("RGB")})
    elif p.unfiltered.dtype == np.uint16:
        eio.write_png16(u, p.unfiltered)
        eio.write_png16(f, p.filtered)
    else:
        Image.fromarray(p.unfiltered).save(u)
        Image.fromarray(p.filtered).save(f)
    m = tmp_path / "meta.json"
    m.write_text(json.dumps(p.meta))
    return u, f, m


NOISY8 = (("exposure", "locked"), ("noise", True), ("bit_depth", 8))
LIN16 = (("exposure", "locked"), ("noise", False), ("bit_depth", 16), ("encoding", "linear"))


@pytest.mark.parametrize("method, expect", [
    ("thesis", {"red", "green", "blue", "rgb", "valid"}),
    ("beer-lambert", {"path_m", "path_sigma_m", "path_red_m", "path_green_m", "path_blue_m", "valid"}),
    ("absolute", {"range_m", "range_sigma_m", "path_m", "valid"}),
])
def test_each_method_writes_maps_json_and_figures(run_cli, tmp_path, method, expect):
    p = pair(isp=NOISY8, width=24, height=16, yaw_deg=30.0)
    u, f, m = _write_pair(tmp_path, p)
    out = tmp_path / "maps"
    code, stdout, err = run_cli("estimate", "--unfiltered", u, "--filtered", f, "--meta", m,
                                "--method", method, "--out", out, "--max-grid", "16")
    assert code == 0, err
    assert f"wrote {out}" in stdout and "estimating" in err
    maps = eio.read_exr_maps(out / "maps.exr")
    assert set(maps) == expect
    assert all(a.dtype == np.float32 and a.shape == (16, 24) for a in maps.values())
    summary = json.loads((out / "result.json").read_text())
    assert summary["method"] == method and summary["shape"] == [16, 24]
    figs = sorted(x.name for x in (out / "figures").iterdir())
    if method == "thesis":
        assert {"Red1.png", "Red2.png", "Green.png", "Blue.png", "RGB.png"} <= set(figs)
    else:
        prim = summary["primary"]
        assert f"{prim}_straight.png" in figs and f"{prim}_rotated.png" in figs
    assert [x.name for x in tmp_path.iterdir() if x.name.startswith(".")] == []


def test_exr_radiance_and_16bit_png_inputs(run_cli, tmp_path):
    p = pair(width=20, height=14)
    u, f, m = _write_pair(tmp_path, p, fmt="exr")
    code, _, err = run_cli("estimate", "--unfiltered", u, "--filtered", f, "--meta", m,
                           "--method", "absolute", "--out", tmp_path / "a", "--no-figures")
    assert code == 0, err
    r = eio.read_exr_maps(tmp_path / "a" / "maps.exr")["range_m"]
    assert np.nanmax(np.abs(r / p.truth["range_m"] - 1)) < 1e-3
    assert not (tmp_path / "a" / "figures").exists()
    q = pair(isp=LIN16, width=20, height=14)
    d = tmp_path / "png16"
    d.mkdir()
    u, f, m = _write_pair(d, q)
    code, _, err = run_cli("estimate", "--unfiltered", u, "--filtered", f, "--meta", m,
                           "--method", "beer-lambert", "--out", d / "b", "--no-figures")
    assert code == 0, err
    path = eio.read_exr_maps(d / "b" / "maps.exr")["path_m"]
    assert np.nanmax(np.abs(path - q.truth["path_m"])) < 0.1


def test_anchor_and_thesis_options(run_cli, tmp_path):
    p = pair(isp=LIN16, width=20, height=14)
    u, f, m = _write_pair(tmp_path, p)
    rng = float(p.truth["range_m"][7, 10])
    code, _, err = run_cli("estimate", "--unfiltered", u, "--filtered", f, "--meta", m,
                           "--method", "absolute", "--anchor", f"7,10,{rng}",
                           "--out", tmp_path / "a", "--no-figures")
    assert code == 0, err
    s = json.loads((tmp_path / "a" / "result.json").read_text())
    assert s["info"]["anchor"]["range_m"] == pytest.approx(rng)
    code, _, err = run_cli("estimate", "--unfiltered", u, "--filtered", f, "--method", "thesis",
                           "--coefficients", "table3", "--sign", "equation",
                           "--out", tmp_path / "t", "--no-figures")
    assert code == 0, err
    s = json.loads((tmp_path / "t" / "result.json").read_text())
    assert s["sense"] == 1 and s["info"]["phi_per_m"]["green"] == 0.0331


def test_the_prior_used_is_written_and_an_edited_one_is_used(run_cli, tmp_path):
    """--meta writes out/prior.json; given back with --prior it gives the same maps; edited
    (clearer water than the pair's), it gives other ones; a broken one is refused naming the field."""
    p = pair(isp=LIN16, width=20, height=14)
    u, f, m = _write_pair(tmp_path, p)
    base = ["estimate", "--unfiltered", u, "--filtered", f, "--method", "beer-lambert",
            "--no-figures", "--quiet"]
    code, _, err = run_cli(*base, "--meta", m, "--out", tmp_path / "a")
    assert code == 0, err
    saved = tmp_path / "a" / "prior.json"
    s = json.loads((tmp_path / "a" / "result.json").read_text())
    assert "prior.json" in s["files"]
    code, _, err = run_cli(*base, "--prior", saved, "--out", tmp_path / "b")
    assert code == 0, err
    a = eio.read_exr_maps(tmp_path / "a" / "maps.exr")["path_m"]
    b = eio.read_exr_maps(tmp_path / "b" / "maps.exr")["path_m"]
    np.testing.assert_array_equal(a, b)
    edited = json.loads(saved.read_text())
    edited["attenuation_per_m"] = [0.9 * c for c in edited["attenuation_per_m"]]
    edited["absorption_per_m"] = [0.9 * c for c in edited["absorption_per_m"]]
    (tmp_path / "edited.json").write_text(json.dumps(edited))
    code, _, err = run_cli(*base, "--prior", tmp_path / "edited.json", "--out", tmp_path / "c")
    assert code == 0, err
    c = eio.read_exr_maps(tmp_path / "c" / "maps.exr")["path_m"]
    assert np.nanmedian(c - a) > 0.3            # weaker attenuation: more water for the same shift
    edited["sensitivity"] = edited["sensitivity"][:2]
    (tmp_path / "broken.json").write_text(json.dumps(edited))
    _errors_cleanly(run_cli, tmp_path, base[1:] + ["--prior", tmp_path / "broken.json", "--out",
                                                   tmp_path / "d"], "prior field sensitivity")
    _errors_cleanly(run_cli, tmp_path, base[1:] + ["--prior", saved, "--meta", m, "--out",
                                                   tmp_path / "d"], "not both")


def _errors_cleanly(run_cli, tmp_path, args, match):
    before = set(tmp_path.iterdir())
    code, out, err = run_cli("estimate", *args)
    assert code != 0
    assert out == ""
    assert match in err and "Traceback" not in err
    lines = err.strip().splitlines()
    errors = [x for x in lines if x.startswith("colorshift: error: ")]
    assert len(errors) == 1 and lines[-1] == errors[0] and match in errors[0], err
    assert all(x.startswith("colorshift estimate: ") for x in lines[:-1]), err   # progress only
    assert set(tmp_path.iterdir()) == before                 # nothing half-written


def test_errors_are_one_line_and_leave_nothing(run_cli, tmp_path):
    p = pair(isp=NOISY8, width=12, height=8)
    u, f, m = _write_pair(tmp_path, p)
    out = tmp_path / "out"
    base = ["--unfiltered", u, "--filtered", f, "--meta", m, "--out", out, "--quiet"]
    _errors_cleanly(run_cli, tmp_path, base + ["--method", "beer-lambert", "--anchor", "1,2"],
                    "--anchor")
    _errors_cleanly(run_cli, tmp_path, ["--unfiltered", tmp_path / "nope.png", "--filtered", f,
                                        "--method", "thesis", "--out", out], "does not exist")
    small = tmp_path / "small.png"
    Image.fromarray(p.filtered[:4]).save(small)
    _errors_cleanly(run_cli, tmp_path, ["--unfiltered", u, "--filtered", small, "--method",
                                        "thesis", "--out", out, "--quiet"], "image sizes differ")
    rgba = tmp_path / "rgba.png"
    Image.fromarray(np.dstack([p.filtered, p.filtered[..., :1]])).save(rgba)
    _errors_cleanly(run_cli, tmp_path, ["--unfiltered", u, "--filtered", rgba, "--method",
                                        "thesis", "--out", out, "--quiet"], "alpha channel")
    bad_meta = tmp_path / "bad.json"
    bad_meta.write_text("{not json")
    _errors_cleanly(run_cli, tmp_path, ["--unfiltered", u, "--filtered", f, "--meta", bad_meta,
                                        "--method", "beer-lambert", "--out", out, "--quiet"],
                    "not valid JSON")
    _errors_cleanly(run_cli, tmp_path, ["--unfiltered", u, "--filtered", f, "--method",
                                        "absolute", "--out", out, "--quiet"], "needs the render metadata")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("keep")
    _errors_cleanly(run_cli, tmp_path, base[:-3] + ["--out", tmp_path / "full", "--method", "thesis"],
                    "exists and is not empty")
    assert (tmp_path / "full" / "x").read_text() == "keep"


def test_a_failure_while_writing_leaves_nothing(run_cli, tmp_path, monkeypatch):
    from colorshift.estimator import figures
    from colorshift.errors import InputError

    def boom(*a, **k):
        raise InputError("simulated failure while drawing")

    monkeypatch.setattr(figures, "thesis_figures", boom)
    p = pair(isp=NOISY8, width=12, height=8)
    u, f, _ = _write_pair(tmp_path, p)
    _errors_cleanly(run_cli, tmp_path, ["--unfiltered", u, "--filtered", f, "--method", "thesis",
                                        "--out", tmp_path / "o", "--quiet"], "simulated failure")


def test_force_replaces_only_when_complete(run_cli, tmp_path):
    p = pair(isp=NOISY8, width=12, height=8)
    u, f, _ = _write_pair(tmp_path, p)
    out = tmp_path / "o"
    out.mkdir()
    (out / "old").write_text("old")
    code, _, err = run_cli("estimate", "--unfiltered", u, "--filtered", f, "--method", "thesis",
                           "--out", out, "--force", "--no-figures", "--quiet")
    assert code == 0, err
    assert not (out / "old").exists() and (out / "maps.exr").exists()


def test_help_documents_every_option(run_cli):
    from colorshift.cli.estimate import estimate

    code, out, _ = run_cli("estimate", "--help")
    assert code == 0
    for param in estimate.params:
        assert param.help and len(param.help) > 20, param.name
        for opt in param.opts:
            assert opt in out, opt
    code, out, _ = run_cli("--help")
    assert "estimate" in out
