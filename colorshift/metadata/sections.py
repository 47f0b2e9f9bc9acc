"""The sections of ``meta.json``, one frozen dataclass each; units in the names and the docs.

Every field carries a :class:`~colorshift.metadata._fields.Spec` (its JSON kind, range, unit and
one-line meaning): :func:`colorshift.metadata.PairMetadata.from_json` checks against it and
:func:`colorshift.metadata.json_schema` describes it. Optional fields are None when unknown and are
left out of the JSON.

Ranges are what the simulator accepts (its own checks, e.g. water temperature -2 to 40 C), repeated
here because this package must not import the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

from colorshift.limits import CAMERA_DEPTH_M
from colorshift.metadata._fields import spec_field as F

_KW = dict(frozen=True, kw_only=True)


@dataclass(**_KW)
class Camera:
    """The camera: depth, optics, image size and pose. World frame: z up, sea surface at z = 0,
    azimuth clockwise from +y towards +x; camera axes of K and camera_to_world are OpenCV's (x right,
    y down, z forward)."""

    depth_m: float = F("number", "camera depth below the surface", unit="m", lo=0.0, hi=CAMERA_DEPTH_M[1], required=True)
    sensitivity: str = F("string", "camera name or sensitivity CSV", required=True)
    fov_deg: float = F("number", "field of view across fov_axis", unit="deg", lo=0.0, hi=180.0, lo_open=True,
                       required=True)
    width: int = F("integer", "image width", unit="px", lo=1, required=True)
    height: int = F("integer", "image height", unit="px", lo=1, required=True)
    pitch_deg: float = F("number", "optical-axis elevation above the horizontal", unit="deg", lo=-90.0,
                         hi=90.0, required=True)
    fov_axis: str = F("string", "image axis that fov_deg spans (unknown: x)", choices=("x", "y"))
    azimuth_deg: float = F("number", "optical-axis azimuth, clockwise from +y (unknown: 0)", unit="deg",
                           lo=-360.0, hi=360.0)
    yaw_deg: float = F("number", "the scene's camera.yaw_deg (= azimuth_deg)", unit="deg", lo=-360.0, hi=360.0)
    range_m: float = F("number", "the scene's range to the target along the optical axis", unit="m",
                       lo=0.0, lo_open=True)
    origin_m: tuple = F("vector", "camera centre in the world", unit="m", size=3)
    forward: tuple = F("vector", "unit optical axis in the world", size=3)
    up: tuple = F("vector", "unit up vector of the image in the world", size=3)
    K: tuple = F("matrix", "3 x 3 intrinsics, principal point at the image centre", unit="px", size=(3, 3))
    camera_to_world: tuple = F("matrix", "4 x 4 camera-to-world pose, OpenCV camera axes", unit="m",
                               size=(4, 4))


@dataclass(**_KW)
class Water:
    """The water body the light travels through."""

    type: str = F("string", "water type (pure, a Jerlov type, custom)", required=True)
    temperature_c: float = F("number", "water temperature", unit="C", lo=-2.0, hi=40.0, required=True)
    salinity_psu: float = F("number", "salinity", unit="PSU", lo=0.0, hi=42.0, required=True)
    source: str = F("string", "Jerlov data set used (auto picks one)")
    parameters: dict = F("object", "model parameters (sea_salt_g_per_l, scattering, constituents, ...)")
    scattering: bool = F("boolean", "scattering on (older fast cases; now in parameters.scattering)")
    particle_phase: dict = F("object", "particle phase function and its parameters")
    citations: tuple = F("strings", "sources of the optical data")
    notes: tuple = F("strings", "caveats of the optical data")


@dataclass(**_KW)
class Sun:
    """The sun above the surface."""

    enabled: bool = F("boolean", "direct sunlight on", required=True)
    zenith_deg: float = F("number", "sun zenith angle in air", unit="deg", lo=0.0, hi=90.0, required=True)
    azimuth_deg: float = F("number", "sun azimuth, clockwise from +y (unknown: 0)", unit="deg", lo=-360.0,
                           hi=360.0)
    cct_k: float = F("number", "correlated colour temperature of sunlight", unit="K", lo=0.0, lo_open=True)
    irradiance_560_w_m2_nm: float = F("number", "solar irradiance at 560 nm on a plane normal to the sun",
                                      unit="W m^-2 nm^-1", lo=0.0)


@dataclass(**_KW)
class Sky:
    """Diffuse skylight above the surface."""

    enabled: bool = F("boolean", "skylight on", required=True)
    radiance_560_w_m2_sr_nm: float = F("number", "sky radiance at 560 nm", unit="W m^-2 sr^-1 nm^-1", lo=0.0)


@dataclass(**_KW)
class Illumination:
    """The light as the simulator computed it, below the surface."""

    sun_zenith_deg: float = F("number", "sun zenith angle in air", unit="deg", lo=0.0, hi=90.0)
    sun_azimuth_deg: float = F("number", "sun azimuth", unit="deg", lo=-360.0, hi=360.0)
    refractive_index: float = F("number", "refractive index of water", lo=1.0)
    sun_water_angle_deg: float = F("number", "refracted sun beam's angle from the vertical in water",
                                   unit="deg", lo=0.0, hi=90.0)
    sun_fresnel_transmittance: float = F("number", "Fresnel transmittance of the sun beam", lo=0.0, hi=1.0)
    snell_window_half_angle_deg: float = F("number", "half angle of Snell's window", unit="deg", lo=0.0,
                                           hi=90.0)
    sun_enabled: bool = F("boolean", "direct sunlight on")
    sun_cct_k: float = F("number", "correlated colour temperature of sunlight", unit="K", lo=0.0, lo_open=True)
    sun_irradiance_560_w_m2_nm: float = F("number", "solar irradiance at 560 nm", unit="W m^-2 nm^-1", lo=0.0)
    sky_enabled: bool = F("boolean", "skylight on")
    sky_radiance_560_w_m2_sr_nm: float = F("number", "sky radiance at 560 nm", unit="W m^-2 sr^-1 nm^-1",
                                           lo=0.0)


@dataclass(**_KW)
class Isp:
    """The camera pipeline's settings (the same for every image of the pair)."""

    exposure: object = F("choice_or_number", "auto, locked, or exposure compensation", unit="EV",
                         choices=("auto", "locked"), lo=-40.0, hi=40.0)
    auto_key: float = F("number", "auto exposure's target mean green, fraction of full well", lo=0.0, hi=1.0,
                        lo_open=True)
    white_balance: object = F("choice_or_vector", "none, grey-world, or gains [r, g, b]",
                              choices=("none", "grey-world"), size=3, lo=0.0, lo_open=True)
    noise: bool = F("boolean", "shot and read noise on")
    full_well_electrons: float = F("number", "full-well capacity", unit="e-", lo=0.0, lo_open=True)
    read_noise_electrons: float = F("number", "read noise", unit="e-", lo=0.0)
    bit_depth: int = F("integer", "bits per channel of processed images", choices=(8, 10, 12, 14, 16))
    encoding: str = F("string", "transfer function of processed images", choices=("srgb", "linear"))
    jpeg_quality: int = F("integer", "JPEG quality (unknown or 0: PNG)", lo=0, hi=100)
    seed: int = F("integer", "seed of the ISP noise", lo=0)


@dataclass(**_KW)
class Image:
    """One image of the pair after the ISP, and its files (renders and datasets)."""

    exposure_scale: float = F("number", "linear input x this = fraction of full well", lo=0.0, lo_open=True)
    white_balance_gains: tuple = F("vector", "white-balance gains applied [r, g, b]", size=3, lo=0.0,
                                   lo_open=True)
    bit_depth: int = F("integer", "bits per channel", choices=(8, 10, 12, 14, 16))
    encoding: str = F("string", "transfer function", choices=("srgb", "linear"))
    clipped_fraction: float = F("number", "fraction of pixels with a channel at full scale", lo=0.0, hi=1.0)
    jpeg: bool = F("boolean", "stored as JPEG")
    filter: str = F("string", "lens filter of the image (none: unfiltered)")
    file: str = F("string", "processed image file (PNG or JPEG) beside meta.json")
    linear_file: str = F("string", "linear camera RGB file (EXR, W m^-2 sr^-1, sensitivity-weighted)")


@dataclass(**_KW)
class GroundTruth:
    """Where the ground-truth maps are and what their channels mean."""

    file: str = F("string", "multi-channel EXR beside meta.json", required=True)
    channels: tuple = F("strings", "channel names", required=True)
    units: str = F("string", "units and conventions of the channels")


@dataclass(**_KW)
class ObjectLegend:
    """What one object_id of the ground truth is."""

    kind: str = F("string", "object kind of the scene file", required=True)
    name: str = F("string", "free-text name of the object", required=True)


@dataclass(**_KW)
class Render:
    """How the Mitsuba render ran."""

    integrator: str = F("string", "integrator name")
    variant: str = F("string", "Mitsuba variant")
    spp: int = F("integer", "samples per pixel", lo=1)
    seed: int = F("integer", "render seed", lo=0)
    passes: int = F("integer", "render passes: kernel launches the samples were split into (full-transport, beer-lambert: bands of image rows; colorshift.sim.render.passes)", lo=0)


SECTIONS = (Camera, Water, Sun, Sky, Illumination, Isp, Image, GroundTruth, ObjectLegend, Render)
