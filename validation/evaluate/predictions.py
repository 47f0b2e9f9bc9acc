"""A folder of predicted maps: its layout, formats and declared quantity.

::

    PRED/quantity.json            {"kind": "range" | "z" | "path",
                                   "scale": "absolute" | "relative", "sense": 1 | -1}
                                  (or --quantity on the command line, which wins)
    PRED/<sample_id>.npy          H x W, any float dtype (judged as float32), or
    PRED/<sample_id>.exr          one float channel (any name; with several, "Y" or "Z" or "depth"), or
    PRED/<sample_id>.png          16-bit greyscale: value = DN * png_scale_m (default 0.001 m, 1 mm
                                  per count; DN 0 = no prediction)

``sample_id`` is the dataset's (``s000000`` ...; the manifest's ``sample_id`` column). NaN (or PNG
DN 0) marks a pixel with no prediction: it is left out of the metrics and lowers ``coverage``.
A missing or mis-sized prediction is refused, naming the sample.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from colorshift.errors import InputError

from colorshift.validation.quantities import Quantity, parse

#: Metres per count of a 16-bit PNG prediction, unless told otherwise (1 mm: up to 65.5 m).
PNG_SCALE_M = 0.001
FORMATS = (".npy", ".exr", ".png")
QUANTITY_JSON = "quantity.json"
_EXR_NAMES = ("Y", "Z", "depth", "range", "path")


def read_quantity(folder, override: str | Quantity | None = None) -> Quantity:
    """The quantity of a prediction folder: ``override`` (text like ``"range,absolute"``) if given,
    else ``quantity.json``; an error saying how to declare it if neither."""
    if isinstance(override, Quantity):
        return override
    if override:
        return parse(override)
    path = Path(folder) / QUANTITY_JSON
    if not path.is_file():
        raise InputError(f"{folder} has no {QUANTITY_JSON}: declare what the predictions are, e.g. "
                         '{"kind": "range", "scale": "absolute", "sense": 1}, or pass --quantity range,absolute')
    try:
        raw = json.loads(path.read_text())
        unknown = sorted(set(raw) - {"kind", "scale", "sense"})
        if unknown:
            raise InputError(f"unknown key {unknown[0]!r}; allowed: kind, scale, sense")
        return Quantity(raw.get("kind", "range"), raw.get("scale", "absolute"), int(raw.get("sense", 1)))
    except (ValueError, TypeError, AttributeError) as exc:
        raise InputError(f"{path}: {exc}") from None


def _find(folder: Path, sample_id: str) -> Path:
    found = [folder / f"{sample_id}{ext}" for ext in FORMATS if (folder / f"{sample_id}{ext}").is_file()]
    if not found:
        raise InputError(f"no prediction for sample {sample_id} in {folder}: expected {sample_id}.npy, "
                         f"{sample_id}.exr or {sample_id}.png")
    if len(found) > 1:
        raise InputError(f"sample {sample_id} has {len(found)} predictions in {folder} "
                         f"({', '.join(p.name for p in found)}); keep one")
    return found[0]


def prediction_file(folder, sample_id: str) -> Path:
    """The file of sample ``sample_id``'s prediction in ``folder`` (refused, naming it, if none)."""
    return _find(Path(folder), sample_id)


def read_prediction(folder, sample_id: str, shape, *, png_scale_m: float = PNG_SCALE_M) -> np.ndarray:
    """Sample ``sample_id``'s predicted map from ``folder`` as H x W float32 (NaN = none)."""
    path = _find(Path(folder), sample_id)
    try:
        if path.suffix == ".npy":
            arr = np.load(path, allow_pickle=False)
            if arr.dtype.kind not in "fiu":
                raise InputError(f"dtype {arr.dtype}; allowed: a float or integer array")
        elif path.suffix == ".exr":
            from colorshift import imageio
            chans = imageio.read_exr(path)
            if len(chans) == 1:
                arr = next(iter(chans.values()))
            else:
                name = next((n for n in _EXR_NAMES if n in chans), None)
                if name is None:
                    raise InputError(f"{len(chans)} channels ({', '.join(chans)}); give one, or one named "
                                     + ", ".join(_EXR_NAMES))
                arr = chans[name]
        else:
            from PIL import Image
            with Image.open(path) as im:
                if im.mode not in ("I;16", "I;16B", "I"):
                    raise InputError(f"PNG mode {im.mode}; allowed: 16-bit greyscale (DN x "
                                     f"{png_scale_m:g} m)")
                dn = np.asarray(im).astype(np.float64)
            arr = np.where(dn > 0, dn * png_scale_m, np.nan)
    except InputError as exc:
        raise InputError(f"prediction {path} for sample {sample_id}: {exc}") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read prediction {path} for sample {sample_id}: {exc}") from None
    arr = np.squeeze(np.asarray(arr))
    if arr.shape != tuple(shape):
        raise InputError(f"prediction {path.name} for sample {sample_id} has shape {arr.shape}; the sample's "
                         f"images are {tuple(shape)} (H x W)")
    return arr.astype(np.float32)
