"""Reading image pairs and writing distance maps: the CLI's file formats.

The codecs live in :mod:`colorshift.sim.imageio` (shared with the renderer, numpy/Pillow/OpenEXR only);
this module keeps the names the estimators and their tests use.
"""

from colorshift.sim.imageio import (read_exr as read_exr_maps, read_exr_rgb, read_image_with_info as read_image,  # noqa: F401
                         read_png16, write_exr, write_png16)
