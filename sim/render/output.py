"""The files of ``colorshift render``, written atomically.

Everything goes into a temporary folder beside ``out`` and is renamed into place only when
complete, so an error or an interruption leaves nothing half-written in ``out``.

Files (``<f>`` for each filter; the first filter's images are also ``filtered.*``):

==========================  =========================================================
``unfiltered.exr``          linear camera RGB, float32 (W m^-2 sr^-1, sensitivity-weighted)
``filtered.exr``            the first filter's linear image; ``filtered-<f>.exr`` each filter
``unfiltered.png``          after the ISP (``.jpg`` when isp.jpeg_quality > 0; 16-bit PNG
``filtered.png``            above 8 bits); ``filtered-<f>.png`` each filter
``ground_truth.exr``        range, z, depth, sun_path, path (m), normal.X/Y/Z, object_id, valid
``meta.json``               resolved scene, seeds, versions, variant, timings, ISP per image
                            (:mod:`colorshift.metadata`, written by :func:`render_metadata`)
==========================  =========================================================

``write_render(..., timings_file="timing.json")`` moves the wall-clock timings (and facts about
the host) out of ``meta.json`` into that file, so that every other file depends only on the
inputs and can be checksummed (datasets do); ``before_commit`` lets a caller add files of its own
to the temporary folder before the rename, so they appear atomically with the rest.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import socket
import sys
import tempfile
from pathlib import Path
from typing import Callable

import numpy as np

from colorshift import imageio
from colorshift.sim.camera.isp import process_pair
from colorshift.errors import InputError
from colorshift.metadata import PairMetadata, write_metadata
from colorshift.sim.pair_metadata import pair_metadata
from colorshift.sim.render.render import RenderResult

SCHEMA = "colorshift.render/1"


def versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {}
    for pkg in ("colorshift", "mitsuba", "drjit", "numpy", "colour-science", "jerlov", "trimesh"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "unknown"
    return out


#: The first filter's image under a filter-free name (what ``colorshift estimate`` reads by default).
ALIAS = "filtered"


def image_files(filters: list[str], jpeg: bool) -> dict[str, dict[str, str]]:
    """File names of each image: {"unfiltered": {...}, "filtered": {...}, "filtered-<f>": {...}}."""
    ext = "jpg" if jpeg else "png"
    out = {"unfiltered": {"linear_file": "unfiltered.exr", "file": f"unfiltered.{ext}", "filter": "none"}}
    for i, f in enumerate(filters):
        key = f"filtered-{Path(f).stem if f.lower().endswith('.csv') else f}"
        out[key] = {"linear_file": f"{key}.exr", "file": f"{key}.{ext}", "filter": f}
        if i == 0:
            out[ALIAS] = {"linear_file": "filtered.exr", "file": f"filtered.{ext}", "filter": f}
    return out


def _write_alias(folder: Path, images) -> None:
    """``filtered.*`` as a hard link to the first filter's files: one file on disk with two names
    (a copy only where the file system has no hard links)."""
    if ALIAS not in images:
        return
    alias = images[ALIAS]
    first = next(v for k, v in images.items() if k != ALIAS and k != "unfiltered" and v.filter == alias.filter)
    for src, dst in ((first.linear_file, alias.linear_file), (first.file, alias.file)):
        try:
            os.link(folder / src, folder / dst)
        except OSError:       # e.g. a FAT or some network file systems
            shutil.copyfile(folder / src, folder / dst)


def host_facts() -> dict:
    """Where and how a render ran: goes with timings, never into checksummed files."""
    return {"hostname": socket.gethostname(), "platform": platform.platform(),
            "python": platform.python_version(), "cpu_count": os.cpu_count(), "pid": os.getpid(),
            "drjit_threads": _drjit_threads()}


def _drjit_threads() -> int | None:
    dr = sys.modules.get("drjit")     # only if the render imported it; never imports it here
    try:
        return int(dr.thread_count()) if dr is not None else None
    except Exception:  # an uninitialised backend: not worth failing a write over
        return None


#: What the channels of ground_truth.exr are, for meta.json.
GROUND_TRUTH = {"file": "ground_truth.exr",
                "channels": ["range", "z", "depth", "sun_path", "path", "normal.X", "normal.Y", "normal.Z",
                             "object_id", "material", "valid"],
                "units": "m for range, z, depth, sun_path, path (means over the pixel's samples); "
                         "unit vector for normal; object_id 1-based (legend: objects); material "
                         "0-based (legend: materials), -1 = none; valid 1 where every sample "
                         "hit the same object, else 0 and every map 0"}


def render_metadata(result: RenderResult, isp_meta: dict[str, dict], isp_seed: int, *,
                    filters: list[str] | None = None, timings: bool = True) -> PairMetadata:
    """The metadata of a render (:func:`colorshift.sim.pair_metadata.pair_metadata`).

    ``isp_meta``: image name ("none" and each filter) -> ``ProcessedImage.meta()``; ``filters``:
    the filters to describe (default: every filter of the scene; the first is ``filtered``);
    ``timings=False`` leaves the wall-clock timings out (they then go to a file of their own).
    """
    r = result.resolved
    spec = r.spec
    cam = spec["camera"]
    filters = list(cam["filters"] if filters is None else filters)
    legend = {}
    for i, o in enumerate(spec["objects"]):
        oid = str(o["object_id"] if o.get("object_id") is not None else i + 1)
        legend.setdefault(oid, {"kind": o["kind"], "name": o["name"]})
    images = image_files(filters, bool(spec["isp"]["jpeg_quality"]))
    for info in images.values():
        info.update(isp_meta[info["filter"]])
    return pair_metadata(
        schema=SCHEMA, scene=spec, sensitivity=cam["sensitivity"], filters=filters, water=r.water,
        illumination=r.illumination, depth_m=cam["depth_m"], range_m=cam["range_m"], pitch_deg=cam["pitch_deg"],
        yaw_deg=cam["yaw_deg"], azimuth_deg=cam["yaw_deg"], fov_deg=cam["fov_deg"], fov_axis="x",
        width=cam["width"], height=cam["height"], origin_m=r.pose.origin, forward=r.pose.forward, up=r.pose.up,
        isp=r.isp, isp_seed=isp_seed, images=images, ground_truth=GROUND_TRUTH, objects=legend,
        materials=r.material_names,
        render={"integrator": result.integrator, "variant": result.variant, "spp": result.spp,
                "seed": result.seed, "passes": result.passes},
        timings_s=result.timings_s if timings else None, versions=versions())


def process(result: RenderResult):
    """Run the ISP on every image of a render; returns (processed by filter name, isp meta, seed)."""
    r = result.resolved
    isp_seed = r.spec["isp"]["seed"] if r.spec["isp"]["seed"] is not None else result.seed
    filtered = {f: result.linear[f] for f in r.responses.image_names[1:]}
    u, fs = process_pair(result.linear["none"], filtered, r.isp, seed=isp_seed)
    processed = {"none": u, **fs}
    return processed, {k: v.meta() for k, v in processed.items()}, isp_seed


def input_files(spec: dict) -> list[Path]:
    """The files a checked scene reads (the scene file, meshes, CSV curves and materials): an
    output folder must not contain them."""
    base = Path(spec.get("scene", {}).get("base_dir") or ".")
    names = [spec["camera"].get("sensitivity"), *spec["camera"].get("filters", [])]
    for obj in spec.get("objects", []):
        names += [obj.get("file"), obj.get("material") if isinstance(obj.get("material"), str) else None]
    scene_file = spec.get("scene", {}).get("file")
    found = [Path(scene_file)] if scene_file else []
    for n in names:
        if not n:
            continue
        # found as the scene resolves it: where we run, else next to the scene file
        p = Path(n) if Path(n).is_absolute() or Path(n).exists() else base / n
        try:
            if p.is_file():
                found.append(p)
        except OSError:
            continue
    return found


def write_render(result: RenderResult, out_dir, *, overwrite: bool = False, timings_file: str | None = None,
                 before_commit: Callable[[Path], None] | None = None) -> Path:
    """Write every file of a render to ``out_dir`` atomically; returns the folder.

    ``timings_file``: None keeps ``timings_s`` in meta.json (what ``colorshift render`` writes); a
    file name puts ``{"timings_s": ..., "host": host_facts()}`` in that file instead and leaves
    them out of meta.json, which then depends only on the scene and its seeds.
    ``before_commit(tmp_dir)``: called once every file is in the temporary folder, just before it
    is renamed to ``out_dir``; what it writes there appears together with the rest.
    """
    from colorshift.files import check_output_folder, clean_stale, make_temp_folder, replace_folder

    out = Path(out_dir)
    if timings_file is not None and (Path(timings_file).name != timings_file or timings_file == "meta.json"
                                     or not timings_file.endswith(".json")):
        raise InputError(f"timings_file must be a plain .json file name other than meta.json, not {timings_file!r}")
    check_output_folder(out, overwrite=overwrite, inputs=input_files(result.resolved.spec))
    out.parent.mkdir(parents=True, exist_ok=True)
    clean_stale(out.parent)
    processed, isp_meta, isp_seed = process(result)
    meta = render_metadata(result, isp_meta, isp_seed, timings=timings_file is None)
    tmp = make_temp_folder(out.parent, out.name)
    try:
        for key, info in meta.images.items():
            if key == ALIAS:
                continue
            name = info.filter
            imageio.write_exr_rgb(tmp / info.linear_file, result.linear[name])
            img = processed[name]
            if img.jpeg_bytes is not None:
                imageio.write_bytes(tmp / info.file, img.jpeg_bytes)
            else:
                imageio.write_png(tmp / info.file, np.asarray(img.pixels))
        _write_alias(tmp, meta.images)
        imageio.write_exr(tmp / "ground_truth.exr", result.ground_truth)
        if timings_file is not None:
            timings = {"timings_s": result.timings_s, "host": host_facts()}
            (tmp / timings_file).write_text(json.dumps(timings, indent=2, default=_json_default))
        write_metadata(tmp / "meta.json", meta)
        if before_commit is not None:
            before_commit(tmp)
        replace_folder(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def _json_default(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON serialisable: {type(x)}")
