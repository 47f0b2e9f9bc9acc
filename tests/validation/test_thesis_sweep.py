"""The five thesis cases, rendered and run through every estimator (a small version)."""

from pathlib import Path

import pytest

from colorshift.validation.cases.thesis import VERDICTS

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_thesis_sweep_prints_the_five_case_table(run_cli, tmp_path):
    text = (ROOT / "scenes" / "sweeps" / "thesis.toml").read_text()
    text = text.replace('"../thesis/', f'"{ROOT}/scenes/thesis/')
    text = text.replace("width = 480", "width = 48").replace("height = 270", "height = 27")
    text = text.replace("spp = 32", "spp = 4")
    (tmp_path / "thesis.toml").write_text(text)
    code, out, err = run_cli("validate", tmp_path / "thesis.toml", "--out", tmp_path / "o", "--quiet")
    assert code == 0, err
    for (depth, rng), (figs, _) in VERDICTS.items():
        assert figs in out
        assert f"{depth:>5.1f} {rng:>5.1f} {depth + rng:>5.1f}" in out
    for method in ("thesis", "beer-lambert", "absolute"):
        assert method in out
    assert (tmp_path / "o" / "report.html").exists()
    rows = (tmp_path / "o" / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 5 * 3


def test_scene_cases_refuse_dive_wall_keys_and_image_fast(tmp_path):
    from colorshift.errors import InputError
    from colorshift.validation.sweeps import expand, load_spec

    (tmp_path / "s.toml").write_text(f'fast = false\n[grid]\nscene = ["{ROOT}/scenes/smoke.toml"]\n'
                                     '[case]\nwall_yaw_deg = 10.0\n')
    with pytest.raises(InputError, match="cannot be combined with scene"):
        load_spec(tmp_path / "s.toml")
    # fast = true images the scene file with the analytic model; any scene key can be set
    (tmp_path / "f.toml").write_text(f'fast = true\n[grid]\nscene = ["{ROOT}/scenes/smoke.toml"]\n'
                                     '[case]\nwidth = 24\n"camera.yaw_deg" = 5.0\n')
    case = expand(load_spec(tmp_path / "f.toml"))[0]
    assert case.scene["render"]["integrator"] == "analytic"
    assert case.scene["camera"]["width"] == 24 and case.scene["camera"]["yaw_deg"] == 5.0
    assert case.values["width"] == 24 and case.values["camera.yaw_deg"] == 5.0
    assert case.values["wall_yaw_deg"] is None


def test_scene_case_seeds_do_not_depend_on_where_the_files_lie(tmp_path):
    # The demo rewrites the thesis sweep's relative scene paths to absolute ones, and a fresh
    # clone lies elsewhere: neither may change a case's identity or its noise seed.
    import shutil

    from colorshift.validation.sweeps import expand, load_spec

    def cases(spec_dir: Path, scene_ref: str):
        spec_dir.mkdir(parents=True, exist_ok=True)
        (spec_dir / "s.toml").write_text(f'fast = false\n[grid]\nscene = ["{scene_ref}"]\n')
        return [(c.case_id, c.seed) for c in expand(load_spec(spec_dir / "s.toml"))]

    copy = tmp_path / "elsewhere" / "scenes"
    copy.mkdir(parents=True)
    shutil.copy(ROOT / "scenes" / "smoke.toml", copy / "smoke.toml")
    here = cases(tmp_path / "a" / "sweeps", str(ROOT / "scenes" / "smoke.toml"))
    there = cases(copy.parent / "sweeps", "../scenes/smoke.toml")
    assert here == there
    # The scene the file defines is the identity: a comment is not, a value is.
    (copy / "smoke.toml").write_text((copy / "smoke.toml").read_text() + "\n# edited\n")
    assert cases(copy.parent / "sweeps", "../scenes/smoke.toml") == here
    (copy / "smoke.toml").write_text((copy / "smoke.toml").read_text().replace("[camera]", "[camera]\nyaw_deg = 1.0", 1))
    assert cases(copy.parent / "sweeps", "../scenes/smoke.toml") != here


def test_a_scene_file_case_is_the_file_with_the_given_keys():
    # The thesis sweep's cases are the thesis scene files as `colorshift render --set` would
    # read them: the sweep changes nothing but what it says (size, [render], the render seed).
    from colorshift.sim.scene.spec import load_scene
    from colorshift.validation.sweeps import expand, load_spec

    for c in expand(load_spec(ROOT / "scenes" / "sweeps" / "thesis.toml")):
        ref = load_scene(c.scene["scene"]["file"], ["camera.width=480", "camera.height=270", "render.spp=32",
                                                      'render.integrator="full-transport"',
                                                      f"render.seed={c.scene['render']['seed']}"])
        assert ref == c.scene
