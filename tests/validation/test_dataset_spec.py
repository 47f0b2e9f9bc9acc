"""Dataset specs without rendering: seeding, grid order, draws, bad input, ground-truth checks."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.validation.datasets.spec import (draw, load_dataset_spec, parse_dataset_spec, plan_sample,
                                     sample_seed_sequence, sample_seeds)
from colorshift.validation.datasets.verify import _check_ground_truth

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "smoke.toml"
SPECS = sorted((ROOT / "scenes" / "datasets").glob("*.toml"))


def _spec(tmp_path, body: str, name="spec.toml"):
    path = tmp_path / name
    path.write_text(f'scene = "{SCENE}"\n' + body)
    return path


def test_shipped_specs_plan_every_sample():
    assert {p.name for p in SPECS} >= {"smoke.toml", "bench-640x360.toml"}
    for path in SPECS:
        spec = load_dataset_spec(path)
        plans = [plan_sample(spec, i) for i in range(spec.n_samples)]
        assert [p.sample_id for p in plans] == [spec.sample_id(i) for i in range(spec.n_samples)]
        assert len({json.dumps(p.params, sort_keys=True) for p in plans}) == len(plans), path.name
    smoke = load_dataset_spec(ROOT / "scenes" / "datasets" / "smoke.toml")
    assert smoke.n_samples == 8
    cams = [plan_sample(smoke, i).scene["camera"] for i in range(8)]
    assert {(c["width"], c["height"]) for c in cams} == {(64, 36)}
    assert all(plan_sample(smoke, i).scene["render"]["spp"] <= 8 for i in range(8))


def test_sample_seed_is_the_spawned_child_and_independent_of_the_dataset_size(tmp_path):
    for i in range(6):
        a = np.random.SeedSequence(99).spawn(6)[i].generate_state(4)
        assert np.array_equal(a, sample_seed_sequence(99, i).generate_state(4))
    body = 'seed = 99\n[random]\n"camera.depth_m" = { uniform = [3.0, 12.0] }\n'
    small = load_dataset_spec(_spec(tmp_path, body + ""))
    big = parse_dataset_spec({**small.raw, "samples_per_point": 50}, path=small.path)
    for i in range(small.n_samples):
        assert plan_sample(small, i).params == plan_sample(big, i).params
        assert plan_sample(small, i).scene == plan_sample(big, i).scene
    # negative control: another root seed draws other values and other render seeds
    other = load_dataset_spec(small.path, seed=100)
    assert plan_sample(other, 0).params != plan_sample(small, 0).params
    assert sample_seeds(99, 0) != sample_seeds(100, 0) and sample_seeds(99, 0) != sample_seeds(99, 1)


def test_grid_order_last_axis_fastest_then_repeats(tmp_path):
    spec = load_dataset_spec(_spec(tmp_path, 'seed = 1\nsamples_per_point = 2\n[grid]\n'
                                             '"camera.depth_m" = [4.0, 6.0]\n"water.type" = ["I", "II", "III"]\n'))
    assert spec.n_samples == 12 and spec.grid_points == 6
    got = [(p.grid_point, p.repeat, p.params["camera.depth_m"], p.params["water.type"])
           for p in (plan_sample(spec, i) for i in range(12))]
    assert got[:4] == [(0, 0, 4.0, "I"), (0, 1, 4.0, "I"), (1, 0, 4.0, "II"), (1, 1, 4.0, "II")]
    assert got[-1] == (5, 1, 6.0, "III")
    # repeats of a grid point get different seeds (different noise), same scene otherwise
    a, b = plan_sample(spec, 0), plan_sample(spec, 1)
    assert a.render_seed != b.render_seed and a.isp_seed != b.isp_seed
    assert a.scene["camera"] == b.scene["camera"] and a.scene["water"] == b.scene["water"]


def test_draws_respect_their_distributions(tmp_path):
    spec = load_dataset_spec(_spec(tmp_path, (
        'seed = 5\nsamples_per_point = 400\n[random]\n'
        '"camera.depth_m" = { uniform = [3.0, 12.0] }\n'
        '"water.chlorophyll_mg_m3" = { log_uniform = [0.01, 10.0] }\n'
        '"objects.0.ridges" = { integers = [0, 3] }\n'
        '"objects.0.material" = { choice = ["rock", "grey50"], weights = [3, 1] }\n'
        '"water.type" = { choice = ["custom"] }\n')))
    plans = [plan_sample(spec, i) for i in range(spec.n_samples)]
    depth = np.array([p.params["camera.depth_m"] for p in plans])
    chl = np.array([p.params["water.chlorophyll_mg_m3"] for p in plans])
    ridges = [p.params["objects.0.ridges"] for p in plans]
    mats = [p.params["objects.0.material"] for p in plans]
    assert depth.min() >= 3 and depth.max() <= 12 and abs(depth.mean() - 7.5) < 0.5   # SE 0.13
    assert chl.min() >= 0.01 and chl.max() <= 10 and abs(np.log10(chl).mean() + 0.5) < 0.15  # SE 0.04
    assert set(ridges) == {0, 1, 2, 3} and all(isinstance(r, int) for r in ridges)
    assert abs(mats.count("rock") / len(mats) - 0.75) < 0.08                            # SE 0.022
    assert all(p.scene["objects"][0]["ridges"] == p.params["objects.0.ridges"] for p in plans)
    assert plans[7].params == plan_sample(spec, 7).params      # a pure function of (seed, index)


def test_adding_a_random_key_leaves_the_other_draws_alone(tmp_path):
    one = load_dataset_spec(_spec(tmp_path, 'seed = 3\nsamples_per_point = 5\n[random]\n'
                                            '"camera.depth_m" = { uniform = [3.0, 12.0] }\n', "a.toml"))
    two = load_dataset_spec(_spec(tmp_path, 'seed = 3\nsamples_per_point = 5\n[random]\n'
                                            '"sun.zenith_deg" = { uniform = [0.0, 60.0] }\n'
                                            '"camera.depth_m" = { uniform = [3.0, 12.0] }\n', "b.toml"))
    for i in range(5):
        assert draw(one, i, one.random[0]) == plan_sample(two, i).params["camera.depth_m"]


def test_set_applies_everywhere_and_seed_keys_are_derived_unless_named(tmp_path):
    spec = load_dataset_spec(_spec(tmp_path, 'seed = 8\nsamples_per_point = 3\n[set]\ncamera.width = 20\n'
                                             '"isp.seed" = 42\n[set.render]\nspp = 2\n'))
    for i in range(3):
        p = plan_sample(spec, i)
        assert p.scene["camera"]["width"] == 20 and p.scene["render"]["spp"] == 2
        assert p.scene["isp"]["seed"] == 42 == p.isp_seed
        assert p.scene["render"]["seed"] == sample_seeds(8, i)[0] == p.render_seed
        assert 0 <= p.render_seed < 2**31
        assert p.scene["scene"]["file"] == str(SCENE)    # as written in the spec: no host path added


BAD = [
    ('seed = 1\nsample = 3\n', "unknown key 'sample'"),
    ('seed = 1\n[set]\n"camera.dpeth_m" = 3\n', "did you mean 'camera.depth_m'"),
    ('seed = 1\n[grid]\n"camra.depth_m" = [3.0]\n', "did you mean 'camera.depth_m'"),
    ('seed = 1\n[set]\n"objects.5.material" = "rock"\n', "no object 5; the base scene has 2"),
    ('seed = 1\n[set]\n"objects.0.radius_m" = 1.0\n', "unknown key objects.0.radius_m"),
    ('seed = 1\n[random]\n"camera.depth_m" = { uniforme = [1.0, 2.0] }\n', "did you mean 'uniform'"),
    ('seed = 1\n[random]\n"water.type" = { uniform = [1.0, 2.0] }\n', "use choice"),
    ('seed = 1\n[random]\n"camera.width" = { uniform = [10.0, 20.0] }\n', "use integers"),
    ('seed = 1\n[random]\n"sun.zenith_deg" = { uniform = [10.0, 95.0] }\n', "allowed range 0 to 89.9"),
    ('seed = 1\n[random]\n"camera.depth_m" = { log_uniform = [0.0, 2.0] }\n', "log_uniform needs low > 0"),
    ('seed = 1\n[random]\n"camera.depth_m" = { uniform = [5.0, 5.0] }\n', "needs low < high"),
    ('seed = 1\n[random]\n"camera.depth_m" = 3.0\n', "must be a distribution"),
    ('seed = 1\n[random]\n"water.type" = { choice = ["I"], weights = [1, 2] }\n', "weights must be 1 numbers"),
    ('seed = 1\n[grid]\n"camera.depth_m" = []\n', "non-empty list"),
    ('seed = 1\n[grid]\n"camera.depth_m" = [3.0]\n[random]\n"camera.depth_m" = { uniform = [1.0, 2.0] }\n',
     "in both [grid] and [random]"),
    ('seed = 1\n[set]\n"scene.base_dir" = "/"\n', "set by the scene loader"),
    ('samples_per_point = 2\n', "needs seed"),
    ('seed = -1\n', "seed must be a whole number"),
    ('seed = 1\nsamples_per_point = 0\n', "samples_per_point must be"),
]


@pytest.mark.parametrize("body, match", BAD)
def test_bad_specs_are_refused_in_one_line(tmp_path, body, match):
    with pytest.raises(InputError, match=None) as info:
        spec = load_dataset_spec(_spec(tmp_path, body))
        plan_sample(spec, 0)
    msg = str(info.value)
    assert match in msg and "\n" not in msg


def test_a_bad_value_is_caught_per_sample_with_its_parameters(tmp_path):
    spec = load_dataset_spec(_spec(tmp_path, 'seed = 1\n[grid]\n"water.type" = ["I", "IIII"]\n'))
    plan_sample(spec, 0)
    with pytest.raises(InputError, match=r'dataset sample 1 \(water.type="IIII"\): water.type .*did you mean'):
        plan_sample(spec, 1)


def test_missing_files(tmp_path):
    with pytest.raises(InputError, match="dataset spec .* does not exist"):
        load_dataset_spec(tmp_path / "nope.toml")
    (tmp_path / "s.toml").write_text('scene = "missing.toml"\nseed = 1\n')
    with pytest.raises(InputError, match="base scene .*missing.toml does not exist"):
        load_dataset_spec(tmp_path / "s.toml")
    (tmp_path / "t.toml").write_text('scene = \nseed = 1\n')
    with pytest.raises(InputError, match="not valid TOML"):
        load_dataset_spec(tmp_path / "t.toml")


def _truth(h=4, w=5):
    rng = np.random.default_rng(0)
    rng_m = rng.uniform(1, 5, (h, w))
    sun = rng.uniform(1, 9, (h, w))
    n = rng.normal(size=(3, h, w))
    n /= np.linalg.norm(n, axis=0)
    gt = {"range": rng_m, "z": rng_m * 0.9, "depth": sun * 0.8, "sun_path": sun, "path": sun + rng_m,
          "normal.X": n[0], "normal.Y": n[1], "normal.Z": n[2], "object_id": np.ones((h, w)),
          "material": np.zeros((h, w)), "valid": np.ones((h, w))}
    for k in gt:
        gt[k][0, 0] = 0.0               # a pixel that saw nothing
    gt["material"][0, 0] = -1.0
    return {k: v.astype(np.float32) for k, v in gt.items()}


@pytest.mark.parametrize("change, match", [
    (lambda g: g["range"].__setitem__((1, 1), -1.0), "range < 0"),
    (lambda g: g["z"].__setitem__((1, 1), g["range"][1, 1] * 1.1), "z > range"),
    (lambda g: g["path"].__setitem__((1, 1), g["path"][1, 1] + 0.01), "path != sun_path + range"),
    (lambda g: g["normal.X"].__setitem__((1, 1), 1.5), "normal longer than 1"),
    (lambda g: g["object_id"].__setitem__((1, 1), 3.0), "object_id not in the legend"),
    (lambda g: g["material"].__setitem__((1, 1), 2.0), "material outside"),
    (lambda g: g["material"].__setitem__((0, 0), 0.0), "material is not -1"),
    (lambda g: g["valid"].__setitem__((1, 1), 0.5), "valid is not 0 or 1"),
    (lambda g: g["depth"].__setitem__((0, 0), 2.0), "not 0 where valid = 0"),
    (lambda g: g["z"].__setitem__((1, 1), np.nan), "non-finite"),
    (lambda g: g.pop("sun_path"), "maps missing ['sun_path']"),
])
def test_ground_truth_range_checks_and_their_negative_control(change, match):
    problems = []
    legend = ({1, 2}, 2)                      # object ids 1 and 2, two materials
    _check_ground_truth(_truth(), "gt.exr", 4, 5, legend, problems)
    assert problems == []                     # consistent maps pass
    gt = _truth()
    change(gt)
    _check_ground_truth(gt, "gt.exr", 4, 5, legend, problems)
    assert problems and any(match in str(p) for p in problems), problems


def test_cli_bad_spec_leaves_nothing(run_cli, tmp_path):
    spec = _spec(tmp_path, 'seed = 1\n[set]\n"camera.dpeth_m" = 3\n')
    out = tmp_path / "never"
    code, _, err = run_cli("dataset", "generate", spec, "--out", out, "--quiet")
    assert code == 2 and "did you mean 'camera.depth_m'" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml"]


def test_cli_a_scene_the_builder_refuses_fails_before_anything_is_written(run_cli, tmp_path):
    # check_scene_dict accepts each key alone; resolve refuses chlorophyll for a Jerlov type
    spec = _spec(tmp_path, 'seed = 1\n[set]\n"water.chlorophyll_mg_m3" = 1.0\n'
                           '[grid]\n"water.type" = ["custom", "custom", "I"]\n')
    out = tmp_path / "never"
    code, _, err = run_cli("dataset", "generate", spec, "--out", out, "--quiet")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert 'dataset sample 2 (water.type="I"): water.chlorophyll_mg_m3 applies only to' in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml"]


@pytest.mark.parametrize("args, match", [
    (["--workers", "0"], "--workers must be from 1"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers sets the local process pool"),
    (["--threads-per-worker", "0"], "--threads-per-worker must be"),
    (["--seed", "-3"], "seed must be a whole number"),
])
def test_cli_bad_options(run_cli, tmp_path, args, match):
    out = tmp_path / "never"
    code, _, err = run_cli("dataset", "generate", ROOT / "scenes" / "datasets" / "smoke.toml", "--out", out,
                           "--quiet", *args)
    assert code == 2 and match in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_cli_refuses_a_folder_that_is_not_a_dataset(run_cli, tmp_path):
    (tmp_path / "keep.txt").write_text("x")
    code, _, err = run_cli("dataset", "generate", ROOT / "scenes" / "datasets" / "smoke.toml", "--out", tmp_path,
                           "--quiet")
    assert code == 2 and "holds no dataset" in err
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


def test_verify_and_open_refuse_what_is_not_a_dataset(run_cli, tmp_path):
    from colorshift.validation import datasets

    code, _, err = run_cli("dataset", "verify", tmp_path / "nope")
    assert code == 2 and "does not exist" in err
    code, _, err = run_cli("dataset", "verify", tmp_path)
    assert code == 2 and "is not a dataset" in err
    with pytest.raises(InputError, match="is not a dataset"):
        datasets.open(tmp_path)


def _jobs(n):
    from types import SimpleNamespace

    return [SimpleNamespace(plan=SimpleNamespace(index=i, sample_id=f"s{i:06d}")) for i in range(n)]


def test_the_run_loop_stops_at_the_first_failure_and_names_the_sample():
    import concurrent.futures as cf
    import threading

    from colorshift.validation.datasets.run import _run

    ran = []
    lock = threading.Lock()

    def task(job):
        with lock:
            ran.append(job.plan.index)
        if job.plan.index == 3:
            raise InputError("objects.0 reaches 0.20 m above the surface")
        return {}

    with cf.ThreadPoolExecutor(2) as ex:
        with pytest.raises(InputError, match=r"dataset sample 3 \(s000003\): objects.0 reaches .* are kept"):
            _run(ex, _jobs(50), total=50, done=0, window=4, progress=False, name="t", task=task)
    assert 3 in ran and len(ran) < 12          # nothing submitted after the failure but the window

    def ok(job):
        with lock:
            ran.append(job.plan.index)
        return {}

    ran.clear()
    with cf.ThreadPoolExecutor(2) as ex:
        _run(ex, _jobs(20), total=20, done=0, window=4, progress=False, name="t", task=ok)
    assert sorted(ran) == list(range(20))     # negative control: without a failure every job runs


def test_a_dead_worker_becomes_a_one_line_resumable_error():
    import concurrent.futures as cf
    from concurrent.futures.process import BrokenProcessPool

    from colorshift.validation.datasets.run import DatasetError, _run

    def task(job):
        raise BrokenProcessPool("A process in the process pool was terminated abruptly")

    with cf.ThreadPoolExecutor(1) as ex:
        with pytest.raises(DatasetError, match="a worker process died .* run the same command again to resume"):
            _run(ex, _jobs(3), total=3, done=0, window=2, progress=False, name="t", task=task)


def test_the_readme_example_spec_plans_and_builds():
    import copy
    import re
    import tomllib

    from colorshift.sim.scene.resolve import resolve
    from colorshift.validation.datasets.spec import parse_dataset_spec

    text = (ROOT / "scenes" / "datasets" / "README.md").read_text()
    block = re.search(r"```toml\n(.*?)```", text, re.S).group(1)
    spec = parse_dataset_spec(tomllib.loads(block), path=ROOT / "scenes" / "datasets" / "example.toml")
    assert spec.n_samples == 90
    for i in (0, 45, 89):
        plan = plan_sample(spec, i)
        scene = copy.deepcopy(plan.scene)
        scene["scene"]["base_dir"] = plan.base_dir
        resolve(scene)


def test_quiet_progress_writes_plain_log_lines(capsys):
    from colorshift.validation.datasets.run import _Progress

    p = _Progress(total=10, done=4, name="smoke", bar=False, log_every_s=0.0)
    p.update()
    p.update()
    p.close()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and re.search(r"smoke: 6/10 samples, [\d.]+ samples/min, ETA \d+ min", err[1]), err
    quiet = _Progress(total=10, done=0, name="smoke", bar=False, log_every_s=3600.0)
    quiet.update()
    assert capsys.readouterr().err == ""


def test_object_keys_follow_the_object_list_set_replaces(tmp_path):
    body = ('seed = 1\n[set]\nobjects = [{ kind = "plane", material = "grey50" }]\n'
            '[random]\n"objects.0.yaw_deg" = { uniform = [-30.0, 30.0] }\n')
    spec = load_dataset_spec(_spec(tmp_path, body))
    scene = plan_sample(spec, 0).scene
    assert len(scene["objects"]) == 1 and scene["objects"][0]["kind"] == "plane"
    assert -30 <= scene["objects"][0]["yaw_deg"] <= 30
    with pytest.raises(InputError, match="no object 1; the base scene has 1"):
        load_dataset_spec(_spec(tmp_path, body.replace("objects.0.yaw", "objects.1.yaw"), "b.toml"))


def test_cli_an_unreachable_scheduler_leaves_nothing(run_cli, tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr("colorshift.validation.datasets.run.SCHEDULER_TIMEOUT_S", 2)
    out = tmp_path / "never"
    code, _, err = run_cli("dataset", "generate", ROOT / "scenes" / "datasets" / "smoke.toml", "--out", out,
                           "--scheduler", "tcp://127.0.0.1:9", "--quiet")
    assert code == 2 and "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_manifest_documents_every_ground_truth_map_the_renderer_writes():
    from colorshift.sim.render.integrators.common import GROUND_TRUTH
    from colorshift.validation.datasets.manifest import GROUND_TRUTH_MAPS

    assert tuple(GROUND_TRUTH_MAPS) == GROUND_TRUTH
