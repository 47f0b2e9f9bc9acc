"""Category "user data destroyed": no command writes into or replaces a folder holding its inputs,
and validate writes only into its own earlier run of the same spec (a marker file)."""

import json
import os

import pytest

from colorshift.errors import InputError
from colorshift.files import RUN_MARKER, check_output_folder, claim_run_folder
from robust_helpers import ROOT, SMALL, cli, one_line_error


def test_render_refuses_to_overwrite_the_folder_of_its_scene(small_scene):
    # colorshift render inp/scene.toml --out inp --overwrite
    code, _, err = cli("render", small_scene, "--out", small_scene.parent, "--overwrite", cwd=small_scene.parent.parent)
    one_line_error(code, err, match="contains the input")
    assert small_scene.is_file()


def test_estimate_refuses_an_out_that_holds_its_images(tmp_path):
    inp2 = tmp_path / "inp2"
    inp2.mkdir()
    for name in ("unfiltered.png", "filtered.png"):
        (inp2 / name).write_bytes(b"\x89PNG not really")
    code, _, err = cli("estimate", "--unfiltered", inp2 / "unfiltered.png", "--filtered", inp2 / "filtered.png",
                       "--method", "thesis", "--out", inp2, "--force")
    one_line_error(code, err, match="contains the input")
    assert sorted(p.name for p in inp2.iterdir()) == ["filtered.png", "unfiltered.png"]


@pytest.mark.parametrize("out", ["/", ".", ".."])
def test_the_root_and_the_current_folder_are_never_an_output(out, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match="root|current folder"):
        check_output_folder(out, overwrite=True)


def test_an_output_folder_that_cannot_be_created_is_refused_first(tmp_path):
    with pytest.raises(InputError, match="cannot create output folder"):
        check_output_folder("/proc/colorshift-test/out", overwrite=False)
    ro = tmp_path / "file"
    ro.write_text("x")
    with pytest.raises(InputError, match="not a folder|is a file"):
        check_output_folder(ro / "sub", overwrite=False)


def test_validate_claims_only_its_own_folder(tmp_path):
    other = tmp_path / "mine"
    other.mkdir()
    (other / "results.csv").write_text("my,own\n1,2\n")
    (other / "report.html").write_text("<p>mine</p>")
    with pytest.raises(InputError, match="not an earlier `colorshift validate` run"):
        claim_run_folder(other, command="validate", key="abc")
    assert (other / "results.csv").read_text() == "my,own\n1,2\n"

    run = tmp_path / "run"
    assert claim_run_folder(run, command="validate", key="abc") == "new"
    (run / "results.csv").write_text("a\n")
    assert claim_run_folder(run, command="validate", key="abc") == "resume"
    with pytest.raises(InputError, match="of another spec"):
        claim_run_folder(run, command="validate", key="xyz")
    assert claim_run_folder(run, command="validate", key="xyz", overwrite=True) == "replaced"
    assert not (run / "results.csv").exists()
    assert json.loads((run / RUN_MARKER).read_text()) == {"command": "validate", "key": "xyz"}
    # the replaced folder is gone, no hidden leftovers beside it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine", "run"]


def test_validate_cli_refuses_an_unrelated_folder(tmp_path):
    other = tmp_path / "mine"
    other.mkdir()
    (other / "results.csv").write_text("mine\n")
    code, _, err = cli("validate", ROOT / "scenes" / "sweeps" / "smoke-fast.toml", "--out", other, "--quiet")
    one_line_error(code, err, match="--overwrite")
    assert [p.name for p in other.iterdir()] == ["results.csv"]
