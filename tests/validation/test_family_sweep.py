"""D_max over scene families (issue 12): one D_max per family and method, and pooled over them."""

from pathlib import Path
from types import SimpleNamespace

import pytest

from colorshift.validation.sweeps.run import POOLED, pooled_dmax_rows

ROOT = Path(__file__).resolve().parents[2]


def _rows(scene, *, fail_beyond_m):
    """Synthetic result rows: rho 0.9 up to ``fail_beyond_m`` of path, 0.1 beyond."""
    return [{"scene": scene, "method": "m", "depth_plus_range_m": p, "spearman": 0.9 if p <= fail_beyond_m else 0.1}
            for p in (2.0, 4.0, 6.0, 8.0, 10.0, 12.0)]


def test_pooled_rows_pool_every_scene_and_only_when_scene_is_a_setting():
    spec = SimpleNamespace(dmax_setting=("scene", "method"), dmax_criteria=[("spearman", 0.5)],
                           dmax_path="depth_plus_range_m", dmax_aggregate="worst", fit="isotonic", dmax_fit="isotonic",
                           dmax_level=0.9, dmax_bootstrap=50, seed=1)
    rows = _rows("a.toml", fail_beyond_m=6.0) + _rows("b.toml", fail_beyond_m=10.0)
    (pooled,) = pooled_dmax_rows(spec, rows)
    assert pooled["scene"] == POOLED and pooled["method"] == "m"
    # Worst case over both families: the earlier failure (between 6 and 8 m of path) decides.
    assert 6.0 <= pooled["d_max_m"] <= 8.0
    # Negative controls: one scene only, or scene not a setting key, gives no pooled rows.
    assert pooled_dmax_rows(spec, _rows("a.toml", fail_beyond_m=6.0)) == []
    assert pooled_dmax_rows(SimpleNamespace(**{**vars(spec), "dmax_setting": ("method",)}), rows) == []


@pytest.mark.slow
def test_the_family_sweep_runs_and_reports_each_family_and_pooled(run_cli, tmp_path):
    import csv

    text = (ROOT / "scenes" / "sweeps" / "families-fast.toml").read_text()
    text = text.replace('"../', f'"{ROOT}/scenes/')
    text = text.replace("range_m = [1.5, 5.0]", "range_m = [4.0]")
    text = text.replace("width = 48", "width = 24").replace("height = 27", "height = 14")
    text = text.replace("noise_realisations = 2", "noise_realisations = 1")
    assert "range_m = [4.0]" in text and "width = 24" in text
    (tmp_path / "f.toml").write_text(text)
    code, out, err = run_cli("validate", tmp_path / "f.toml", "--out", tmp_path / "o", "--quiet", "--no-report")
    assert code == 0, err
    rows = list(csv.DictReader((tmp_path / "o" / "dmax.csv").open()))
    scenes = {r["scene"] for r in rows}
    assert len(scenes) == 6 and POOLED in scenes          # five families and the pooled rows
    methods = {r["method"] for r in rows}
    assert len(rows) == 6 * len(methods) * 2              # x two criteria
