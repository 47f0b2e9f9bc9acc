"""The filter that would work best: a search over logistic red filters for the largest D_max proxy.

The Flip4 'Dive' and 'Deep' filters of the thesis are modelled as logistic edges
(:mod:`colorshift.sim.camera.filters`): T(l) = T_short + (T_long - T_short) / (1 + exp(-(l - l_50)/w)).
For a given camera, water and pipeline, :func:`search` tries a grid of cut-on wavelengths l_50,
edge widths w (the steepness; smaller is steeper) and floor transmittances T_short (T_long = 0.92,
the modelled Flip4 plateau) and ranks them by a cheap, noise-based proxy of D_max:

**The proxy.** For a grey surface (reflectance 1 cancels; the exposure below fixes the signal)
at total light path P (surface -> object -> camera, the camera and object at ``camera_depth_m``),
the estimator's own spectral model (:func:`colorshift.estimator.attenuation.path_model`, built
from the :class:`~colorshift.estimator.prior.OpticsPrior` of the camera, filter, water and sun)
gives each channel's unfiltered and filtered value V_ik(P) and the slope g_k'(P) of its log ratio.
Exposure follows the simulator's ISP (:mod:`colorshift.sim.camera.isp`): ``exposure="auto"``
(the GoPro pipeline) scales each image so that its green channel sits at ``fill`` = 0.18 of the
full well, ``"locked"`` uses the unfiltered image's scale for both; channel k then collects
N_ik = fill * FW * V_ik / V_green electrons (a channel at or above the full well is clipped and
carries nothing), with variance N_ik + read^2 + (FW / (2^bits - 1))^2 / 12 (shot, read and
linear quantisation noise; the sRGB curve's finer steps in the shadows are not modelled). Like
the simulator's, this exposure has no limit: light lost in the filter costs only through the
channel balance and the clipping, not through a longer shutter. The log ratio's variance is
sigma_mk^2 = var_uk / N_uk^2 + var_fk / N_fk^2, and inverse-variance weighting
of the three channels (what ``beer-lambert`` does) gives the path's standard error
sigma_P(P) = (sum_k g_k'^2 / sigma_mk^2)^-1/2, for an object of b x b pixels sigma_P / b. The
proxy D_max is the longest path up to which sigma_P / b stays at or below ``threshold_m`` (the
``resolution_block`` criterion of the D_max sweeps, in path rather than range: for a level camera
looking at an object at its own depth a metre of range is a metre of path). The proxy knows nothing of
surface colour, JPEG or the model's own errors: it is validated against the swept D_max at the
optimum (README, ``scenes/sweeps/dmax-filter.toml``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError, check_range

#: The search grid (defaults of :func:`search`).
MIDPOINTS_NM = tuple(float(x) for x in range(540, 645, 10))
WIDTHS_NM = (5.0, 9.0, 15.0, 25.0, 40.0)
FLOORS = (0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5)
LONG_TRANSMITTANCE = 0.92
PATH_MAX_M = 60.0
PATH_STEP_M = 0.05


@dataclass(frozen=True)
class FilterScore:
    name: str
    midpoint_nm: float
    width_nm: float
    floor: float
    long_transmittance: float
    dmax_proxy_m: float             # longest path with sigma_P / b <= threshold (m)
    sigma_at_10m: float             # sigma_P / b at a 10 m path (m), the tie-breaker

    def row(self) -> dict:
        return {"name": self.name, "midpoint_nm": self.midpoint_nm, "width_nm": self.width_nm,
                "floor": self.floor, "long_transmittance": self.long_transmittance,
                "dmax_proxy_m": self.dmax_proxy_m, "sigma_at_10m_m": self.sigma_at_10m}


@dataclass(frozen=True)
class Setting:
    """What the proxy is computed for: camera, water, sun and pipeline."""

    camera: str = "Nikon 5100 (NPL)"
    water_type: str = "IB"
    temperature_c: float = 27.55
    salinity_psu: float = 34.6
    sun_zenith_deg: float = 30.0
    camera_depth_m: float = 5.0
    bit_depth: int = 8
    full_well_electrons: float = 10000.0
    read_noise_electrons: float = 3.0
    exposure: str = "auto"
    fill: float = 0.18
    block_px: int = 8
    threshold_m: float = 0.5

    def __post_init__(self):
        check_range(self.camera_depth_m, 0.0, 100.0, name="camera depth", unit="m")
        check_range(self.fill, 0.01, 1.0, name="fill (fraction of the full well)")
        check_range(self.threshold_m, 0.001, 100.0, name="threshold", unit="m")
        if self.exposure not in ("auto", "locked"):
            raise InputError(f"exposure {self.exposure!r} is unknown; choose auto or locked")
        if self.bit_depth not in (8, 10, 12, 14, 16):
            raise InputError(f"bit depth {self.bit_depth!r} is unknown; choose 8, 10, 12, 14 or 16")
        if not 1 <= int(self.block_px) <= 256:
            raise InputError(f"block must be 1-256 pixels, not {self.block_px!r}")


class _Context:
    """The parts of the prior that do not depend on the filter, built once."""

    def __init__(self, setting: Setting):
        from colorshift.sim.camera.filters import lens_filter
        from colorshift.sim.camera.sensitivities import camera
        from colorshift.sim.light.illumination import illumination
        from colorshift.sim.water import water_body

        from colorshift.validation.priors import prior_from_optics

        self.setting = setting
        self.base = prior_from_optics(
            camera=camera(setting.camera), lens_filter=lens_filter("flip4-dive"),
            water=water_body(setting.water_type, temperature_c=setting.temperature_c,
                             salinity_psu=setting.salinity_psu),
            illumination=illumination(sun_zenith_deg=setting.sun_zenith_deg, sun_azimuth_deg=180.0),
            camera_geometry={"camera_depth_m": setting.camera_depth_m})

    def score(self, name: str, transmittance, params) -> FilterScore:
        from colorshift.estimator import attenuation as att

        s = self.setting
        t = np.asarray(transmittance, float)
        prior = self.base.replace(transmittance=np.stack([np.ones_like(t), t]),
                                  description=dict(self.base.description, filter=name))
        tables = att.spectral_tables(prior, path_max_m=PATH_MAX_M, step_m=PATH_STEP_M)
        # the camera faces the object: a vertical surface, sun behind the camera
        model = att.path_model(tables, normal=(0.0, -1.0, 0.0), depth_hint_m=s.camera_depth_m)
        p = model.path_m
        keep = p >= s.camera_depth_m / np.cos(prior.sun_water_angle_rad)      # range >= 0
        fw, read2 = s.full_well_electrons, s.read_noise_electrons ** 2
        q2 = (fw / (2 ** s.bit_depth - 1)) ** 2 / 12.0
        green = 1
        with np.errstate(divide="ignore", invalid="ignore"):
            n_u = s.fill * fw * model.unfiltered / model.unfiltered[green]
            ref_f = model.filtered[green] if s.exposure == "auto" else model.unfiltered[green]
            n_f = s.fill * fw * model.filtered / ref_f
            var_m = (n_u + read2 + q2) / n_u ** 2 + (n_f + read2 + q2) / n_f ** 2
            var_m = np.where((n_u >= fw) | (n_f >= fw), np.inf, var_m)     # clipped: masked
            inv = np.nansum(np.where(np.isfinite(var_m), model.slope_per_m ** 2 / var_m, 0.0), axis=0)
            sigma = np.where(inv > 0, 1.0 / np.sqrt(inv), np.inf) / s.block_px
        pk, sk = p[keep], sigma[keep]
        ok = sk <= s.threshold_m
        if not ok[0]:
            dmax = float("nan")                      # fails at the shortest path already
        elif ok.all():
            dmax = float(pk[-1])                     # holds over the whole grid (a lower bound)
        else:
            dmax = float(pk[int(np.argmax(~ok)) - 1])
        s10 = float(np.interp(10.0, pk, sk))
        return FilterScore(name, *params, dmax, s10)


def logistic(midpoint_nm, width_nm, floor, long_transmittance=LONG_TRANSMITTANCE):
    """The logistic edge's transmittance on the simulator's 1 nm grid."""
    from colorshift.sim.camera.filters import LogisticFilterModel
    from colorshift.sim.spectral import GRID_NM

    return LogisticFilterModel(float(floor), float(long_transmittance), float(midpoint_nm),
                               float(width_nm)).transmittance(GRID_NM)


def flip4_scores(ctx: _Context) -> list[FilterScore]:
    """The proxy of the modelled Flip4 Dive and Deep filters (:data:`colorshift.sim.camera.filters.MODELS`)."""
    from colorshift.sim.camera.filters import MODELS
    from colorshift.sim.spectral import GRID_NM

    out = []
    for name in ("flip4-dive", "flip4-deep"):
        m = MODELS[name]
        out.append(ctx.score(name, m.transmittance(GRID_NM), (m.midpoint_nm, m.width_nm,
                                                              m.short_transmittance, m.long_transmittance)))
    return out


def search(setting: Setting, *, midpoints_nm=MIDPOINTS_NM, widths_nm=WIDTHS_NM, floors=FLOORS,
           long_transmittance: float = LONG_TRANSMITTANCE, progress=None) -> dict:
    """Score every filter of the grid and the two Flip4 models; returns ``{"best": FilterScore,
    "flip4": [dive, deep], "scores": [...]}``. The best is the largest proxy D_max, ties broken
    by the smaller sigma at 10 m, then by the grid order."""
    ctx = _Context(setting)
    scores = []
    combos = [(m, w, f) for m in midpoints_nm for w in widths_nm for f in floors]
    if not combos:
        raise InputError("the filter search grid is empty")
    for i, (m, w, f) in enumerate(combos):
        scores.append(ctx.score(f"logistic-{m:g}nm-w{w:g}-floor{f:g}",
                                logistic(m, w, f, long_transmittance), (m, w, f, long_transmittance)))
        if progress is not None:
            progress(i + 1, len(combos))

    def key(sc):
        d = sc.dmax_proxy_m if np.isfinite(sc.dmax_proxy_m) else -1.0
        return (-d, sc.sigma_at_10m)

    best = min(scores, key=key)
    return {"best": best, "flip4": flip4_scores(ctx), "scores": scores, "setting": setting}


def write_filter_csv(path, score: FilterScore, setting: Setting):
    """The filter's curve on the simulator's 1 nm grid as ``wavelength_nm,transmittance``, with
    ``#`` provenance lines (read by ``camera.filters`` / :func:`colorshift.sim.camera.filters.lens_filter`)."""
    from colorshift.files import atomic_write_bytes
    from colorshift.sim.spectral import GRID_NM

    t = logistic(score.midpoint_nm, score.width_nm, score.floor, score.long_transmittance)
    lines = [f"# citation: colorshift filter-search (validation/filter_search.py); logistic edge "
             f"midpoint {score.midpoint_nm:g} nm, width {score.width_nm:g} nm, floor {score.floor:g}, "
             f"plateau {score.long_transmittance:g}",
             "# doi: none (a modelled curve, the optimum of a D_max proxy, not a measured filter)",
             "# units: wavelength_nm nm; transmittance 0-1",
             f"# provenance: camera {setting.camera}, water {setting.water_type} at "
             f"{setting.temperature_c:g} C / {setting.salinity_psu:g} PSU, camera depth "
             f"{setting.camera_depth_m:g} m, sun zenith {setting.sun_zenith_deg:g} deg, "
             f"{setting.bit_depth}-bit, proxy D_max {score.dmax_proxy_m:.2f} m (sigma_P of a "
             f"{setting.block_px}x{setting.block_px} px object <= {setting.threshold_m:g} m)",
             "wavelength_nm,transmittance"]
    lines += [f"{w:g},{v:.6f}" for w, v in zip(GRID_NM, t)]
    return atomic_write_bytes(path, ("\n".join(lines) + "\n").encode())
