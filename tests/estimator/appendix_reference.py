"""An independent, literal transliteration of the thesis's MATLAB appendix (no shared code with
``colorshift.estimator.thesis``): MATLAB's column-major reshapes, the per-row loops that replace +-Inf, and
min/max over ``Shift(isfinite(Shift))`` of the whole N x 3 matrix. Slow; small arrays only."""

import numpy as np


class MatlabError(Exception):
    """Where MATLAB itself would stop (assigning the empty result of min over no values)."""


def appendix(unfiltered_frame, filtered_frame, phi=(0.00689, 0.00689, 0.00331)):
    unfiltered_frame = np.array(unfiltered_frame, dtype=np.float64)      # double(imread(..))
    unfiltered_size = unfiltered_frame.shape
    unfiltered_pixels = unfiltered_frame.reshape(
        unfiltered_size[0] * unfiltered_size[1], unfiltered_size[2], order="F")
    filtered_frame = np.array(filtered_frame, dtype=np.float64)
    filtered_size = filtered_frame.shape
    if filtered_size[1] != unfiltered_size[1]:
        # imcrop(filtered_frame, [0, 0, W_u, H_u]): the top-left H_u x W_u pixels
        filtered_frame = filtered_frame[: unfiltered_size[0], : unfiltered_size[1], :]
        filtered_size = unfiltered_size
    filtered_pixels = filtered_frame.reshape(filtered_size[0] * filtered_size[1],
                                             filtered_size[2], order="F")
    fil_unfil_pixels = filtered_pixels - unfiltered_pixels
    fil_unfil = fil_unfil_pixels.reshape(unfiltered_size, order="F")
    maps, limits = [], []
    for column, phi_c in enumerate(phi):
        with np.errstate(divide="ignore", invalid="ignore"):
            shift = np.log(filtered_pixels / unfiltered_pixels) / (-phi_c)
        finite = shift[np.isfinite(shift)]
        min_c = finite.min() if finite.size else None
        max_c = finite.max() if finite.size else None
        for i in range(shift.shape[0]):
            if shift[i, column] == np.inf:
                if max_c is None:
                    raise MatlabError("Unable to perform assignment: empty right-hand side")
                shift[i, column] = max_c
            elif shift[i, column] == -np.inf:
                if min_c is None:
                    raise MatlabError("Unable to perform assignment: empty right-hand side")
                shift[i, column] = min_c
        matrix = shift.reshape(filtered_size, order="F")
        maps.append(matrix[:, :, column])
        limits.append((min_c, max_c))
    rgb = maps[0] + maps[1] + maps[2]
    return {"red": maps[0], "green": maps[1], "blue": maps[2], "rgb": rgb,
            "difference": fil_unfil, "limits": limits}
