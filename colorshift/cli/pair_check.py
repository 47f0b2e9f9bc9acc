"""Does a ``meta.json`` belong to the images given with it? (``colorshift estimate --meta``)

meta.json records the image size (camera.width, height), and per image its bit depth, whether it
is a JPEG, the processed file's name beside meta.json, and the fraction of clipped pixels. Given
another render's metadata, an estimator computes a confident, wrong range (a median of 8.6 m for
a truth of about 2 m), so every recorded fact that can be checked on the images is checked:

* size, bit depth and JPEG-ness must agree (refused otherwise);
* when the file meta.json names lies beside it and is not the image given, its bytes must equal
  the image given (a copy) - otherwise meta.json describes another image (refused);
* the clipped fraction recomputed from 8/16-bit pixels must agree within 0.5 % of the pixels
  (refused: the pixels are not the ones the metadata was written for).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from colorshift.errors import InputError

#: Largest difference of the clipped-pixel fraction (recorded vs recomputed) accepted.
CLIPPED_TOLERANCE = 0.005


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _image_entry(meta: dict, filt: str | None):
    images = meta.get("images") or {}
    for name, info in images.items():
        if not isinstance(info, dict):
            continue
        if (filt is None and info.get("filter") == "none") or (filt is not None and name == filt):
            return info
    return None


def check_pair_matches_meta(meta: dict, meta_path, *, unfiltered_path, filtered_path, u, f, u_info,
                            crop: bool = False) -> None:
    """Raise :class:`InputError` naming the first fact of ``meta`` that the images contradict."""
    meta_path = Path(meta_path)
    cam = meta.get("camera") or {}
    h, w = u.shape[:2]
    if cam.get("width") is not None and cam.get("height") is not None and (w, h) != (cam["width"], cam["height"]):
        raise InputError(f"{meta_path} describes a {cam['width']}x{cam['height']} image, but {unfiltered_path} "
                         f"is {w}x{h}: that metadata belongs to another pair")
    if not crop and f.shape[:2] != u.shape[:2]:
        return  # the estimator itself refuses different sizes, with its own message
    images = meta.get("images") or {}
    unf = images.get("unfiltered") if isinstance(images.get("unfiltered"), dict) else _image_entry(meta, None)
    fil = images.get("filtered")
    if not isinstance(fil, dict):
        fil = next((i for i in images.values() if isinstance(i, dict) and i.get("filter") not in (None, "none")),
                   None)
    for label, info, path, arr in (("unfiltered", unf, unfiltered_path, u), ("filtered", fil, filtered_path, f)):
        if not isinstance(info, dict):
            continue
        if u_info["kind"] == "processed":
            if info.get("bit_depth") is not None and info["bit_depth"] != u_info["bit_depth"] \
                    and not (info.get("jpeg") and u_info["bit_depth"] == 8):
                raise InputError(f"{meta_path} records {info['bit_depth']}-bit {label} pixels, but {path} is "
                                 f"{u_info['bit_depth']}-bit: that metadata belongs to another pair")
            if info.get("jpeg") is not None and bool(info["jpeg"]) != (u_info["format"] == "jpeg"):
                kind = "a JPEG" if info["jpeg"] else "a PNG"
                raise InputError(f"{meta_path} records {kind} {label} image, but {path} is {u_info['format']}: "
                                 "that metadata belongs to another pair")
        beside = info.get("file") if u_info["kind"] == "processed" else info.get("linear_file")
        if isinstance(beside, str) and beside and Path(beside).name == beside:
            twin = meta_path.parent / beside
            try:
                same = twin.is_file() and os.path.samefile(twin, path)
            except OSError:
                same = False
            if twin.is_file() and not same and _sha256(twin) != _sha256(Path(path)):
                raise InputError(f"{meta_path} was written for {twin}, and {path} is a different image; "
                                 "give the pair that metadata belongs to (or a prior with --prior)")
        clipped = info.get("clipped_fraction")
        if clipped is not None and u_info["kind"] == "processed" and info.get("jpeg") is False:
            full = (1 << int(u_info["bit_depth"])) - 1
            a = np.asarray(arr)
            if a.dtype.kind in "ui" and a.ndim == 3:
                ours = float(np.mean(np.any(a >= full, axis=-1)))
                if abs(ours - float(clipped)) > CLIPPED_TOLERANCE:
                    raise InputError(f"{meta_path} records {float(clipped):.2%} clipped {label} pixels, but "
                                     f"{path} has {ours:.2%}: that metadata belongs to another pair")
