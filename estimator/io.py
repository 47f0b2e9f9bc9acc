"""Reading image pairs and writing distance maps: the CLI's file formats.

The codecs live in :mod:`colorshift.imageio` (shared with the renderer; numpy, Pillow and OpenEXR
only); this module keeps the names the estimators and their tests use.
"""

from colorshift.imageio import (read_exr as read_exr_maps, read_exr_rgb,  # noqa: F401
                                read_image_with_info as read_image, read_png16, write_exr,
                                write_png16)
