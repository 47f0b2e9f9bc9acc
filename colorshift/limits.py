"""Physical-plausibility limits shared by ``render`` (the scene checks) and ``estimate`` (the
camera, prior and metadata checks): the one place these numbers live.

Colour-shift ranging works with sunlight. Below about 200 m (the bottom of the photic zone) the
red channel of daylight is attenuated by more than exp(-50) in the clearest water (pure-water
absorption at 620 nm is 0.2755 1/m, Pope & Fry 1997, DOI 10.1364/AO.36.008710), so a render
there is numerical noise scaled by an absurd exposure (1e18 at 1e6 m) and an estimate would
divide zeros. Ranges are limited for the same reason along the line of sight. Sizes must be
positive and smaller than 10 km (meshes of that size would exhaust memory anyway).
"""

from __future__ import annotations

#: Camera depth below the surface, m: (exclusive low, inclusive high) for a render; the estimator
#: accepts 0 as well (a camera at the surface).
CAMERA_DEPTH_M = (0.0, 200.0)
#: Distance from the camera to a target, m.
RANGE_M = (0.0, 100.0)
#: Any object extent (width, height, size, radius), m.
SIZE_M = (0.0, 1e4)
#: Depth of any scene point, m.
POINT_DEPTH_M = (0.0, 1e4)
