"""The one writer of pair metadata: :class:`colorshift.metadata.PairMetadata` from the simulator's objects.

Every producer of image pairs calls :func:`pair_metadata`: the Mitsuba renderer's output
(:func:`colorshift.sim.render.output.render_metadata`, which also serves the dataset generator and
the sweep's rendered cases), the analytic pairs (:func:`colorshift.validation.cases.synthetic.scene_pair`)
and the sweep cases (:func:`colorshift.validation.cases.render.image_case`, fast or rendered). So the sun,
sky, water and pose sections are computed the same way for all of them, and what it returns has
passed :meth:`PairMetadata.from_json`'s checks: no producer can write metadata a reader refuses.
"""

from __future__ import annotations

from colorshift import pinhole
from colorshift.metadata import PairMetadata


def pair_metadata(*, sensitivity: str, filters, water, illumination, depth_m: float, fov_deg: float,
                  width: int, height: int, pitch_deg: float = 0.0, azimuth_deg: float = 0.0,
                  fov_axis: str = "x", range_m: float | None = None, yaw_deg: float | None = None,
                  origin_m=None, forward=None, up=None, isp=None, isp_seed: int | None = None,
                  images: dict | None = None, scene: dict | None = None, render: dict | None = None,
                  objects: dict | None = None, materials=None, ground_truth: dict | None = None,
                  seed: int | None = None, generator: str | None = None, schema: str | None = None,
                  timings_s: dict | None = None, versions: dict | None = None) -> PairMetadata:
    """The metadata of one pair.

    ``water``: a :class:`~colorshift.sim.water.body.WaterBody`; ``illumination``: an
    :class:`~colorshift.sim.light.illumination.Illumination` (the sun, sky and illumination sections
    come from it); ``isp``: the :class:`~colorshift.sim.camera.isp.ISPSettings` (None: linear
    pair) and ``isp_seed`` its noise seed; ``images``: image name -> a
    :class:`~colorshift.sim.camera.isp.ProcessedImage` or a dict of its ``meta()`` plus file names.
    Angles in degrees, lengths in metres. The pose (``origin_m``, ``forward``, ``up``) defaults to
    the camera at (0, 0, -depth_m) looking along ``azimuth_deg`` and ``pitch_deg`` without roll;
    K and camera_to_world follow from :mod:`colorshift.pinhole`. The rest goes in as given.
    """
    if origin_m is None:
        origin_m = (0.0, 0.0, -float(depth_m))
    if forward is None:
        forward = pinhole.forward_from_angles(azimuth_deg, pitch_deg)
    if up is None:
        up = pinhole.up_from_angles(azimuth_deg, pitch_deg)
    camera = {"depth_m": depth_m, "range_m": range_m, "pitch_deg": pitch_deg, "yaw_deg": yaw_deg,
              "azimuth_deg": azimuth_deg, "fov_deg": fov_deg, "fov_axis": fov_axis, "width": width,
              "height": height, "sensitivity": sensitivity, "origin_m": _floats(origin_m),
              "forward": _floats(forward), "up": _floats(up),
              "K": pinhole.intrinsics(width=int(width), height=int(height), fov_deg=float(fov_deg),
                                      fov_axis=fov_axis).tolist(),
              "camera_to_world": pinhole.camera_to_world(origin=origin_m, forward=forward, up=up).tolist()}
    p = illumination.parameters or {}
    data = {
        "schema": schema,
        "generator": generator,
        "scene": scene,
        "camera": camera,
        "filters": list(filters),
        "water": water.describe(),
        "sun": {"enabled": bool(p.get("sun_enabled", illumination.has_sun)),
                "zenith_deg": illumination.sun_zenith_deg, "azimuth_deg": illumination.sun_azimuth_deg,
                "cct_k": p.get("sun_cct_k"), "irradiance_560_w_m2_nm": p.get("sun_irradiance_560_w_m2_nm")},
        "sky": {"enabled": bool(p.get("sky_enabled", illumination.has_sky)),
                "radiance_560_w_m2_sr_nm": p.get("sky_radiance_560_w_m2_sr_nm")},
        "illumination": illumination.describe(),
        "isp": None if isp is None else {**isp.describe(), "seed": isp_seed},
        "images": None if images is None else {k: _image(v) for k, v in images.items()},
        "ground_truth": ground_truth,
        "objects": objects,
        "materials": None if materials is None else list(materials),
        "render": render,
        "seed": seed,
        "timings_s": timings_s,
        "versions": versions,
    }
    return PairMetadata.from_json(data, source="colorshift.sim.pair_metadata")


def _floats(v) -> list[float]:
    return [float(x) for x in v]


def _image(img) -> dict:
    return dict(img) if isinstance(img, dict) else img.meta()


__all__ = ["pair_metadata"]
