import json

import pytest


def test_help_lists_subcommands(run_cli):
    code, out, _ = run_cli("--help")
    assert code == 0 and "optics" in out


def test_optics_json(run_cli):
    code, out, err = run_cli("optics", "--water", "IB", "--temperature", "27.55", "--salinity", "34.6",
                             "--wavelengths", "440,510,620", "--format", "json")
    assert code == 0, err
    data = json.loads(out)
    rows = data["coefficients"]
    assert [r["wavelength_nm"] for r in rows] == [440, 510, 620]
    for r in rows:
        assert r["c_per_m"] == pytest.approx(r["a_per_m"] + r["b_per_m"])
    # IB comes from Solonenko & Mobley: its Kd is closer to Jerlov's (sim/water/jerlov_types.py)
    assert data["water"]["source"] == "solonenko2015"
    assert data["water"]["parameters"]["kd_calibration"] == "jerlov1976"


def test_optics_kd_prints_model_beside_jerlov(run_cli):
    code, out, err = run_cli("optics", "--water", "III", "--kd", "--kd-photons", "2000", "--format", "json")
    assert code == 0, err
    rows = json.loads(out)["kd"]
    assert [r["wavelength_nm"] for r in rows] == list(range(400, 701, 25))
    for r in rows:
        assert r["ratio"] == pytest.approx(r["kd_per_m"] / r["kd_jerlov_per_m"])
        assert 0.8 < r["ratio"] < 1.2
    code, out, err = run_cli("optics", "--water", "III", "--kd", "--kd-photons", "2000")
    assert code == 0 and "kd_jerlov" in out
    code, out, err = run_cli("optics", "--water", "III", "--kd-calibration", "fitted")
    assert code == 2 and "kd-calibration" in err


def test_optics_table_pure(run_cli):
    code, out, _ = run_cli("optics", "--water", "pure", "--salinity", "0", "--temperature", "22")
    assert code == 0
    line = [l for l in out.splitlines() if l.strip().startswith("620")][0]
    assert float(line.split()[1]) == pytest.approx(0.2755, abs=1e-4)


@pytest.mark.parametrize("args, match", [
    (["--wavelengths", "300,500"], "outside the data"),
    (["--wavelengths", "abc"], "comma-separated"),
    (["--temperature", "45"], "temperature"),
    (["--salinity", "-3"], "salinity"),
    (["--water", "IX"], "unknown water type"),
])
def test_optics_bad_input(run_cli, args, match):
    code, out, err = run_cli("optics", *args)
    assert code == 2
    assert out == ""
    assert match in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
