"""Datasets load the way researchers expect: K and pose reproduce the range and depth maps by
back-projection, splits are deterministic and stable, label maps are integers, files are readable
by the group (the umask is respected), a different spec is refused by name, and the docs' PyTorch
Dataset runs (against a stand-in for ``torch.utils.data.Dataset`` where torch is absent).

The dataset: 3 samples of scenes/smoke.toml at 40 x 30 with the analytic integrator (one ray
through each pixel centre, so the maps are exact at the centre ray), camera yaw drawn at random.
"""

from __future__ import annotations

import json
import os
import re
import stat
import sys
import types
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
UMASK = 0o027          # not the usual 022: the modes must follow it, not be hard-coded 0644

SPEC = f"""name = "analytic-small"
scene = "{(ROOT / 'scenes' / 'smoke.toml').as_posix()}"
seed = 3
samples_per_point = 3
[set]
"camera.width" = 40
"camera.height" = 30
"render.integrator" = "analytic"
[random]
"camera.yaw_deg" = {{ uniform = [-30.0, 30.0] }}
"""


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    from colorshift.validation.datasets import generate

    d = tmp_path_factory.mktemp("load")
    (d / "spec.toml").write_text(SPEC)
    old = os.umask(UMASK)
    try:
        generate(d / "spec.toml", d / "ds", workers=1, progress=False)
    finally:
        os.umask(old)
    return d


def test_K_and_pose_reproduce_range_and_depth_by_back_projection(small):
    from colorshift.validation.datasets import open_dataset

    ds = open_dataset(small / "ds", parts=("ground_truth",))
    assert len(ds) == 3
    for s in ds:
        g = s.ground_truth
        H, W = g["z"].shape
        v, u = np.mgrid[0:H, 0:W] + 0.5
        rays = np.linalg.inv(s.K) @ np.stack([u.ravel(), v.ravel(), np.ones(H * W)])
        pts = rays * g["z"].ravel().astype(np.float64)
        ok = g["valid"].ravel() > 0
        assert ok.sum() > 100
        rng = g["range"].ravel()[ok]
        assert np.max(np.abs(np.linalg.norm(pts, axis=0)[ok] - rng) / rng) < 4 * np.finfo(np.float32).eps
        world = (s.camera_to_world @ np.vstack([pts, np.ones(H * W)]))[:3]
        depth = g["depth"].ravel()[ok]
        assert np.max(np.abs(-world[2][ok] - depth)) < 8 * np.finfo(np.float32).eps * depth.max()
        # the manifest carries the same K and pose
        assert np.array_equal(np.array(json.loads(s.row["K"])), s.K)
        assert np.array_equal(np.array(json.loads(s.row["camera_to_world"])), s.camera_to_world)
        # negative control: the same pose read in OpenGL's camera axes (y up, z backwards) does not fit
        gl = s.camera_to_world @ np.diag([1.0, -1.0, -1.0, 1.0])
        w_gl = (gl @ np.vstack([pts, np.ones(H * W)]))[:3]
        assert np.max(np.abs(-w_gl[2][ok] - depth)) > 0.1


def test_label_maps_are_integers_equal_to_the_stored_floats(small):
    from colorshift import imageio
    from colorshift.validation.datasets import open_dataset

    for s in open_dataset(small / "ds", parts=("ground_truth",)):
        assert s.ground_truth["object_id"].dtype == np.uint16
        assert s.ground_truth["material"].dtype == np.int16
        raw = imageio.read_exr(s.path / "ground_truth.exr")
        assert np.array_equal(s.ground_truth["object_id"], raw["object_id"])
        assert np.array_equal(s.ground_truth["material"], raw["material"])
        assert set(np.unique(raw["valid"])) <= {0.0, 1.0}       # docs: only 0 and 1


def test_files_and_folders_follow_the_umask(small):
    root = small / "ds"
    paths = [root, *root.rglob("*")]
    assert len(paths) > 20
    for p in paths:
        mode = stat.S_IMODE(p.stat().st_mode)
        want = (0o777 if p.is_dir() else 0o666) & ~UMASK
        assert mode == want, (p, oct(mode), oct(want))


def test_split_is_a_hash_of_the_id_stable_under_adding_samples(small):
    from colorshift.errors import InputError
    from colorshift.validation.datasets import open_dataset
    from colorshift.validation.datasets.spec import DEFAULT_SPLIT, parse_dataset_spec, plan_sample, split_of

    rows = open_dataset(small / "ds", parts=()).rows
    assert [r["split"] for r in rows] == [split_of(r["sample_id"], DEFAULT_SPLIT) for r in rows]
    spec_path = small / "spec.toml"
    import tomllib
    raw = tomllib.loads(SPEC)
    three = parse_dataset_spec(raw, path=spec_path)
    more = parse_dataset_spec({**raw, "samples_per_point": 50, "seed": 99}, path=spec_path)
    assert [plan_sample(three, i).split for i in range(3)] == [plan_sample(more, i).split for i in range(3)]
    # the fractions: 20000 ids, train 0.8 +- 4 sigma (sigma = sqrt(0.8 * 0.2 / 20000) = 0.0028)
    ids = [f"s{i:06d}" for i in range(20000)]
    got = [split_of(i, DEFAULT_SPLIT) for i in ids]
    assert abs(got.count("train") / 20000 - 0.8) < 4 * 0.0028
    assert abs(got.count("test") / 20000 - 0.1) < 4 * 0.0021
    # negative control: another split table moves samples
    assert [split_of(i, (("train", 0.5), ("test", 0.5))) for i in ids[:200]] != got[:200]
    with pytest.raises(InputError, match="sum to 1"):
        parse_dataset_spec({**raw, "split": {"train": 0.8, "test": 0.1}}, path=spec_path)


def test_generate_into_another_datasets_folder_names_what_differs(small, tmp_path):
    from colorshift.errors import InputError
    from colorshift.validation.datasets import generate

    other = tmp_path / "other.toml"
    other.write_text(SPEC.replace('"camera.width" = 40', '"camera.width" = 48'))
    with pytest.raises(InputError, match=r"different spec \(set: .*40.*48"):
        generate(other, small / "ds", workers=1, progress=False)
    with pytest.raises(InputError, match=r"different root seed \(3 -> 4\)"):
        generate(small / "spec.toml", small / "ds", workers=1, progress=False, seed=4)


def test_the_docs_pytorch_dataset_runs(small, monkeypatch):
    text = (ROOT / "docs" / "datasets.md").read_text()
    code = re.search(r"<!-- torch-example -->\n```python\n(.*?)```", text, re.S).group(1)
    assert len([ln for ln in code.splitlines() if ln.strip() and not ln.startswith(("import", "from"))]) <= 12
    try:
        import torch.utils.data  # noqa: F401
    except ImportError:
        torch = types.ModuleType("torch")
        utils = types.ModuleType("torch.utils")
        data = types.ModuleType("torch.utils.data")

        class Dataset:          # the stand-in: torch's Dataset is a plain base class with no init
            pass

        data.Dataset = Dataset
        torch.utils, utils.data = utils, data
        for name, mod in (("torch", torch), ("torch.utils", utils), ("torch.utils.data", data)):
            monkeypatch.setitem(sys.modules, name, mod)
    ns: dict = {}
    exec(compile(code, "docs/datasets.md", "exec"), ns)
    train = ns["ColorShiftPairs"](small / "ds", split="train")
    assert len(train) == sum(1 for r in train.ds.rows if r["split"] == "train") >= 1
    item = train[0]
    assert item["image"].shape == (6, 30, 40) and item["range"].shape == (30, 40)
    assert item["K"].shape == (3, 3) and item["valid"].dtype == bool
