"""Reading and writing the project's image files (no Mitsuba needed).

* EXR (float32, named channels) through the ``OpenEXR`` package.
* PNG: 8-bit through Pillow, 16-bit through ``pypng`` (Pillow cannot write 16-bit RGB).
* JPEG through Pillow (8-bit only).

Readers return H x W x C numpy arrays; every failure is one :class:`sim.errors.InputError`.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .errors import InputError


def write_exr(path, channels: dict[str, np.ndarray]) -> None:
    """Write float32 channels (each H x W) to ``path`` with ZIP compression."""
    import OpenEXR

    data = {name: np.ascontiguousarray(arr, dtype=np.float32) for name, arr in channels.items()}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, data) as f:
        f.write(str(path))


def write_exr_rgb(path, rgb: np.ndarray) -> None:
    write_exr(path, {"R": rgb[..., 0], "G": rgb[..., 1], "B": rgb[..., 2]})


def read_exr(path) -> dict[str, np.ndarray]:
    """All channels of an EXR file as float32 H x W arrays (grouped RGB split into R, G, B)."""
    import OpenEXR

    try:
        with OpenEXR.File(str(path)) as f:
            out = {}
            for name, ch in f.channels().items():
                px = np.asarray(ch.pixels, dtype=np.float32)
                if px.ndim == 3:
                    parts = name.split(",") if "," in name else list(name)
                    for i, part in enumerate(parts[:px.shape[2]]):
                        out[part] = px[..., i]
                else:
                    out[name] = px
            return out
    except FileNotFoundError:
        raise InputError(f"image file {path} does not exist") from None
    except Exception as exc:
        raise InputError(f"cannot read EXR file {path}: {exc}") from None


def read_exr_rgb(path) -> np.ndarray:
    ch = read_exr(path)
    missing = [c for c in "RGB" if c not in ch]
    if missing:
        raise InputError(f"EXR file {path} has no {', '.join(missing)} channel(s); it has {', '.join(ch)}")
    return np.stack([ch["R"], ch["G"], ch["B"]], axis=-1)


def write_png(path, pixels: np.ndarray) -> None:
    """Write an H x W x 3 uint8 or uint16 array as PNG."""
    px = np.ascontiguousarray(pixels)
    if px.dtype == np.uint8:
        from PIL import Image

        Image.fromarray(px, "RGB").save(str(path), "PNG")
    elif px.dtype == np.uint16:
        import png

        h, w, _ = px.shape
        with open(path, "wb") as f:
            png.Writer(width=w, height=h, bitdepth=16, greyscale=False).write(f, px.reshape(h, w * 3))
    else:
        raise InputError(f"PNG needs uint8 or uint16 pixels, not {px.dtype}")


def write_bytes(path, data: bytes) -> None:
    Path(path).write_bytes(data)


def read_image(path) -> np.ndarray:
    """A PNG (8/16-bit), JPEG or EXR image as an H x W x 3 array (uint8, uint16 or float32)."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"image file {p} does not exist")
    suffix = p.suffix.lower()
    if suffix == ".exr":
        return read_exr_rgb(p)
    if suffix == ".png":
        with open(p, "rb") as f:
            head = f.read(26)
        if len(head) < 26 or head[:8] != b"\x89PNG\r\n\x1a\n":
            raise InputError(f"cannot read PNG file {p}: not a PNG file")
        if head[24] <= 8:  # IHDR bit depth: 8-bit files go through Pillow, which is fast
            try:
                from PIL import Image

                with Image.open(p) as im:
                    return np.asarray(im.convert("RGB"), dtype=np.uint8)
            except Exception as exc:
                raise InputError(f"cannot read PNG file {p}: {exc}") from None
        try:
            import png

            w, h, rows, info = png.Reader(filename=str(p)).asDirect()
            planes = info["planes"]
            arr = np.vstack([np.asarray(r, dtype=np.uint16) for r in rows]).reshape(h, w, planes)
        except Exception as exc:
            raise InputError(f"cannot read PNG file {p}: {exc}") from None
        if planes in (2, 4):
            arr = arr[..., :planes - 1]
        if arr.shape[2] == 1:
            arr = np.repeat(arr, 3, axis=2)
        return arr
    if suffix in (".jpg", ".jpeg"):
        try:
            from PIL import Image

            with Image.open(p) as im:
                return np.asarray(im.convert("RGB"), dtype=np.uint8)
        except Exception as exc:
            raise InputError(f"cannot read JPEG file {p}: {exc}") from None
    raise InputError(f"unsupported image file {p}: use .png, .jpg/.jpeg or .exr")
