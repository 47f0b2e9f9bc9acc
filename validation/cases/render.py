"""Imaging one case: a checked scene in, the linear pair, K camera-pipeline realisations and truth out.

:func:`image_case` resolves the scene once (:func:`colorshift.sim.scene.resolve.resolve`) and images
it with the scene's ``render.integrator``: ``analytic`` (what sweeps with ``fast = true`` use, the
closed-form model at one ray per pixel centre, :mod:`colorshift.sim.render.integrators.analytic`) or a
Monte-Carlo integrator (``fast = false``). Either way the result is the renderer's
:class:`colorshift.sim.render.render.RenderResult`, its meta the renderer's ``meta.json``
(:func:`colorshift.sim.render.output.build_meta`), its truth the renderer's ground truth, so a fast
and a rendered case differ only in how light is computed, never in what the scene is.
It returns the pieces of :class:`colorshift.validation.sweeps.runners.CaseData`.

Seeds (:mod:`colorshift.seeds`): noise realisation i processes the pair with
``derive(seed, "noise", i)``; the scene's ``render.seed`` is set by the caller.
"""

from __future__ import annotations

import numpy as np

from colorshift import seeds


def image_case(scene: dict, *, seed: int, realisations: int) -> dict:
    """Image one checked scene (:func:`colorshift.sim.scene.spec.check_scene_dict`); ``seed`` (an int
    >= 0) roots the noise realisations. Returns linear_unfiltered, linear_filtered, realisations
    (tuples of unfiltered, filtered ProcessedImage and meta) and truth (H x W maps, NaN where invalid)."""
    from colorshift.sim.camera.isp import process_pair
    from colorshift.sim.render.output import render_metadata
    from colorshift.sim.render.render import render
    from colorshift.sim.scene.resolve import resolve

    resolved = resolve(scene)
    result = render(resolved, progress=False)
    filt = resolved.responses.image_names[1]
    reals = []
    for i in range(int(realisations)):
        s = seeds.derive(seed, "noise", i)
        u, fs = process_pair(result.linear["none"], {filt: result.linear[filt]}, resolved.isp, seed=s)
        isp_meta = {"none": u.meta(), filt: fs[filt].meta()}
        meta = render_metadata(result, isp_meta, s, filters=[filt]).to_json()  # the sweep's one filter
        reals.append((u, fs[filt], meta))
    gt = result.ground_truth
    valid = gt["valid"] == 1.0
    truth = {k: np.where(valid, gt[k].astype(np.float64), np.nan) for k in ("range", "z", "depth", "sun_path", "path")}
    truth["normal"] = np.stack([gt["normal.X"], gt["normal.Y"], gt["normal.Z"]], -1).astype(np.float64)
    truth["object_id"] = gt["object_id"].astype(int)
    truth["material"] = gt["material"].astype(int)
    truth["valid"] = valid
    return {"linear_unfiltered": result.linear["none"], "linear_filtered": result.linear[filt],
            "realisations": reals, "truth": truth}
