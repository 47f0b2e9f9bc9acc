"""Category "damaged files on resume": a resumed validate re-checks every case file (SHA-256 of its
rows) and recomputes edited or torn ones instead of reusing their metric values."""

import json

import pytest

SPEC = """
name = "tiny"
fast = true
seed = 1
methods = ["thesis"]
[grid]
depth_m = [3.0, 6.0]
range_m = [2.0]
[case]
width = 16
height = 9
water = "IB"
[report]
enabled = false
"""


@pytest.fixture
def spec(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(SPEC)
    return p


def test_an_edited_case_file_is_recomputed_not_reused(spec, tmp_path, capsys):
    from colorshift.validation.sweeps import run_sweep

    out = tmp_path / "out"
    first = run_sweep(spec, out, quiet=True)
    assert first.n_computed == 2
    case = sorted((out / "cases").glob("*.json"))[0]
    doc = json.loads(case.read_text())
    key = next(k for k, v in doc["rows"][0].items() if isinstance(v, float) and k not in ("depth_m", "range_m"))
    doc["rows"][0][key] = 12345.0                       # a hand-edited metric value
    case.write_text(json.dumps(doc))
    again = run_sweep(spec, out, quiet=False)
    assert again.n_resumed == 1 and again.n_computed == 1
    assert "recomputing 1 damaged or edited case file" in capsys.readouterr().err
    assert all(r.get(key) != 12345.0 for r in again.rows)
    assert again.results_csv.read_text() == first.results_csv.read_text()


@pytest.mark.parametrize("damage", [b"", b"{", b"[]", b'{"case_id": 1}', b"\x00\xff", b'{"rows": "x"}'])
def test_a_torn_or_foreign_case_file_is_recomputed(spec, tmp_path, damage):
    from colorshift.validation.sweeps import run_sweep

    out = tmp_path / "out"
    first = run_sweep(spec, out, quiet=True)
    sorted((out / "cases").glob("*.json"))[1].write_bytes(damage)
    again = run_sweep(spec, out, quiet=True)
    assert again.n_resumed == 1 and again.n_computed == 1
    assert again.results_csv.read_text() == first.results_csv.read_text()


def test_a_resumed_validate_of_another_spec_is_refused(spec, tmp_path):
    from colorshift.errors import InputError
    from colorshift.validation.sweeps import run_sweep

    out = tmp_path / "out"
    run_sweep(spec, out, quiet=True)
    other = tmp_path / "other.toml"
    other.write_text(SPEC.replace("seed = 1", "seed = 2"))
    with pytest.raises(InputError, match="another spec"):
        run_sweep(other, out, quiet=True)
    replaced = run_sweep(other, out, quiet=True, overwrite=True)
    assert replaced.n_computed == 2
