"""Benchmark datasets of paired images with ground truth: generate, verify, read.

Three entry points, so that nobody needs to know the folder layout:

* :func:`generate` (``colorshift dataset generate SPEC.toml --out DIR``): a dataset spec
  (``scenes/datasets/``, :mod:`colorshift.validation.datasets.spec`) to a folder of samples, on a local
  process pool or a Dask cluster, resumable after any interruption
  (:mod:`colorshift.validation.datasets.run`);
* :func:`verify` (``colorshift dataset verify DIR``): every file against the manifest, then its
  content (:mod:`colorshift.validation.datasets.verify`);
* :func:`open_dataset` (also importable as ``colorshift.validation.datasets.open``): iterate samples as numpy
  arrays plus metadata::

      from colorshift.validation import datasets
      for s in datasets.open("out/smoke"):
          pair = s.linear["unfiltered"], s.linear["filtered"]     # H x W x 3 float32
          truth = s.ground_truth["range"]                          # H x W float32, m
          K, pose = s.K, s.camera_to_world                         # 3 x 3 (px), 4 x 4 (m), OpenCV
          s.split, s.params, s.seeds, s.meta                       # train/val/test, what made it

The layout and what the checksums cover are in :mod:`colorshift.validation.datasets.manifest`.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from colorshift.errors import InputError

from colorshift.validation.datasets.manifest import GROUND_TRUTH_MAPS, read_dataset_json, read_manifest
from colorshift.validation.datasets.run import DatasetError, GenerateSummary, generate
from colorshift.validation.datasets.spec import DatasetSpec, load_dataset_spec, plan_sample
from colorshift.validation.datasets.verify import Problem, verify

__all__ = ["generate", "verify", "open_dataset", "open", "Dataset", "Sample", "Problem", "DatasetError",
           "GenerateSummary", "DatasetSpec", "load_dataset_spec", "plan_sample", "GROUND_TRUTH_MAPS", "PARTS"]

#: What a Sample can carry: linear images (EXR), processed images (PNG/JPEG), ground-truth maps.
PARTS = ("linear", "images", "ground_truth")


@dataclass(frozen=True, eq=False)
class Sample:
    """One sample: its arrays (those asked for; the others are empty dicts) and its metadata."""

    index: int
    sample_id: str
    path: Path                              # the sample's folder
    params: dict                            # values of the spec's [grid] and [random] keys
    seeds: dict                             # root, spawn_key, render, isp
    meta: dict                              # meta.json (checked, colorshift.metadata): scene, camera, ISP per image, ...
    row: dict                               # the manifest row
    linear: dict[str, np.ndarray]           # "unfiltered", "filtered", "filtered-<f>" -> H x W x 3 float32
    images: dict[str, np.ndarray]           # same keys -> H x W x 3 uint8 or uint16 (after the ISP)
    ground_truth: dict[str, np.ndarray]     # GROUND_TRUTH_MAPS names -> H x W float32; object_id uint16,
                                            # material int16 (LABEL_TYPES)

    @property
    def scene(self) -> dict:
        return self.meta["scene"]

    @property
    def K(self) -> np.ndarray:   # noqa: N802  the name every vision library uses
        """3 x 3 intrinsics (px), OpenCV convention: pixel (row i, column j) has its centre at
        (u, v) = (j + 0.5, i + 0.5), and K⁻¹ (u, v, 1) is its ray with z = 1 in camera axes."""
        return np.asarray(self.meta["camera"]["K"], dtype=np.float64)

    @property
    def camera_to_world(self) -> np.ndarray:
        """4 x 4 camera-to-world pose (m): OpenCV camera axes (x right, y down, z forward) to world
        axes (z up, the surface at z = 0; docs/design.md section 6)."""
        return np.asarray(self.meta["camera"]["camera_to_world"], dtype=np.float64)

    @property
    def split(self) -> str:
        """train, val or test (the manifest's split column)."""
        return str(self.row.get("split", ""))

    @property
    def metadata(self):
        """``meta`` typed: a :class:`colorshift.metadata.PairMetadata`."""
        from colorshift.metadata import PairMetadata

        return PairMetadata.from_json(self.meta, source=f"{self.path}/meta.json")


class Dataset:
    """A finished dataset folder: ``len()``, indexing and iteration give :class:`Sample` objects."""

    def __init__(self, root, *, parts=PARTS):
        self.root = Path(root)
        unknown = [p for p in parts if p not in PARTS]
        if unknown:
            raise InputError(f"unknown part {unknown[0]!r}; parts are: {', '.join(PARTS)}")
        self.parts = tuple(parts)
        self.info = read_dataset_json(self.root)
        self.rows = read_manifest(self.root)

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self) -> Iterator[Sample]:
        for i in range(len(self.rows)):
            yield self[i]

    def __getitem__(self, index: int) -> Sample:
        from colorshift import imageio
        from colorshift.metadata import read_metadata

        if not -len(self.rows) <= index < len(self.rows):
            raise IndexError(f"sample {index} of a dataset of {len(self.rows)}")
        row = self.rows[index]
        folder = self.root / row["dir"]
        try:
            meta = read_metadata(folder / "meta.json").to_json()
            record = json.loads((folder / "sample.json").read_text())
        except (OSError, ValueError) as exc:   # InputError is a ValueError: a bad meta.json names its field
            raise InputError(f"cannot read sample {row['sample_id']} in {folder}: {exc} "
                             "(`colorshift dataset verify` lists every problem)") from None
        linear, images, truth = {}, {}, {}
        for role, info in meta["images"].items():
            if "linear" in self.parts:
                linear[role] = imageio.read_exr_rgb(folder / info["linear_file"])
            if "images" in self.parts:
                images[role] = imageio.read_image(folder / info["file"])
        if "ground_truth" in self.parts:
            truth = _labels_as_integers(imageio.read_exr(folder / meta["ground_truth"]["file"]))
        return Sample(index=row["index"], sample_id=row["sample_id"], path=folder, params=record["params"],
                      seeds=record["seeds"], meta=meta, row=row, linear=linear, images=images,
                      ground_truth=truth)

    @property
    def params(self) -> list[dict]:
        """Every sample's parameters, without reading any image."""
        return [{k[len("param."):]: v for k, v in r.items() if k.startswith("param.")} for r in self.rows]


#: Label maps and their integer type; ground_truth.exr stores them as float32, exact for these
#: small integers. object_id: 0 = nothing; material: -1 = nothing (hence signed).
LABEL_TYPES = {"object_id": np.uint16, "material": np.int16}


def _labels_as_integers(truth: dict) -> dict:
    for k, typ in LABEL_TYPES.items():
        if k in truth:
            truth[k] = np.rint(truth[k]).astype(typ)
    return truth


def open_dataset(root, *, parts=PARTS) -> Dataset:
    """Open a finished dataset; ``parts`` picks which arrays each sample loads (all by default)."""
    return Dataset(root, parts=parts)


open = open_dataset  # noqa: A001  colorshift.validation.datasets.open(DIR), as the issue asks
