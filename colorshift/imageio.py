"""Reading and writing the project's image files (numpy, Pillow and OpenEXR; no Mitsuba).

Read: PNG (8-bit through Pillow; 16-bit RGB with the small decoder below, because Pillow reads
16-bit RGB PNGs as 8-bit), JPEG (Pillow), OpenEXR (named float32 channels, ``OpenEXR`` package).
Write: EXR with named float32 channels, 8-bit PNG (Pillow), 16-bit RGB PNG (below), JPEG bytes.
Every problem is one :class:`colorshift.errors.InputError` line.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from colorshift.errors import InputError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
EXR_MAGIC = b"\x76\x2f\x31\x01"


def _png_chunks(data: bytes, path):
    pos = len(PNG_SIGNATURE)
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        if len(body) != length:
            raise InputError(f"PNG file {path} is truncated")
        yield kind, body
        pos += 12 + length
        if kind == b"IEND":
            return
    raise InputError(f"PNG file {path} is truncated (no IEND chunk)")


def _unfilter(raw: np.ndarray, height: int, stride: int, bpp: int, path) -> np.ndarray:
    """Undo the PNG row filters (ISO/IEC 15948, section 9) -> (height, stride) uint8."""
    rows = raw.reshape(height, stride + 1)
    ftype = rows[:, 0]
    data = rows[:, 1:].astype(np.int32)
    out = np.zeros((height, stride), dtype=np.int32)
    prev = np.zeros(stride, dtype=np.int32)
    for y in range(height):
        cur = data[y]
        t = int(ftype[y])
        if t == 0:
            rec = cur
        elif t == 1:      # Sub: running sum along each byte lane
            lanes = cur.reshape(-1, bpp)
            rec = (np.cumsum(lanes, axis=0) & 0xFF).ravel()
        elif t == 2:      # Up
            rec = (cur + prev) & 0xFF
        elif t in (3, 4):  # Average, Paeth: sequential along the row
            rec = np.empty(stride, dtype=np.int32)
            c, p = cur.tolist(), prev.tolist()
            r = [0] * stride
            for i in range(stride):
                a = r[i - bpp] if i >= bpp else 0
                if t == 3:
                    r[i] = (c[i] + ((a + p[i]) >> 1)) & 0xFF
                else:
                    b = p[i]
                    cc = p[i - bpp] if i >= bpp else 0
                    pa, pb, pc = abs(b - cc), abs(a - cc), abs(a + b - 2 * cc)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else cc)
                    r[i] = (c[i] + pred) & 0xFF
            rec[:] = r
        else:
            raise InputError(f"PNG file {path} has an unknown row filter {t}")
        out[y] = rec
        prev = rec
    return out.astype(np.uint8)


def read_png16(path) -> np.ndarray:
    """A 16-bit RGB PNG as an H x W x 3 uint16 array (non-interlaced)."""
    p = Path(path)
    data = p.read_bytes()
    if not data.startswith(PNG_SIGNATURE):
        raise InputError(f"{p} is not a PNG file")
    header, idat = None, []
    for kind, body in _png_chunks(data, p):
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
    if header is None:
        raise InputError(f"PNG file {p} has no IHDR chunk")
    width, height, depth, ctype, _, _, interlace = header
    if depth != 16 or ctype != 2:
        raise InputError(f"{p}: the 16-bit reader takes RGB PNGs (colour type 2), not colour "
                         f"type {ctype} at {depth} bits")
    if interlace:
        raise InputError(f"{p}: interlaced 16-bit PNGs are not supported; save it without "
                         "interlacing")
    try:
        raw = np.frombuffer(zlib.decompress(b"".join(idat)), dtype=np.uint8)
    except zlib.error as exc:
        raise InputError(f"PNG file {p} is corrupt: {exc}") from None
    stride = width * 6
    if raw.size != height * (stride + 1):
        raise InputError(f"PNG file {p} is corrupt: wrong amount of image data")
    rec = _unfilter(raw, height, stride, 6, p)
    return rec.view(">u2").reshape(height, width, 3).astype(np.uint16)


def write_png16(path, image) -> Path:
    """Write an H x W x 3 uint16 array as a 16-bit RGB PNG (filter 'Up', zlib level 6)."""
    img = np.asarray(image)
    if img.dtype != np.uint16 or img.ndim != 3 or img.shape[2] != 3:
        raise InputError(f"write_png16 takes an H x W x 3 uint16 array, not {img.dtype} {img.shape}")
    h, w, _ = img.shape
    be = np.ascontiguousarray(img.astype(">u2").reshape(h, w * 3)).view(np.uint8).astype(np.int32)
    up = (be - np.vstack([np.zeros((1, w * 6), np.int32), be[:-1]])) & 0xFF
    raw = np.hstack([np.full((h, 1), 2, np.uint8), up.astype(np.uint8)]).tobytes()

    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))

    data = (PNG_SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    out = Path(path)
    out.write_bytes(data)
    return out


def _png_bit_depth(path: Path) -> int | None:
    with open(path, "rb") as fh:
        head = fh.read(33)
    if head.startswith(PNG_SIGNATURE) and head[12:16] == b"IHDR":
        return head[24]
    return None


def read_exr_rgb(path) -> np.ndarray:
    """Linear RGB from an EXR file's R, G, B channels, H x W x 3 float32."""
    import OpenEXR

    p = Path(path)
    try:
        with OpenEXR.File(str(p), separate_channels=True) as f:
            channels = {k: np.asarray(v.pixels) for k, v in f.channels().items()}
    except Exception as exc:   # OpenEXR raises plain RuntimeError/OSError
        raise InputError(f"cannot read EXR file {p}: {exc}") from None
    missing = [c for c in "RGB" if c not in channels]
    if missing:
        raise InputError(f"EXR file {p} has no channel(s) {', '.join(missing)}; it has "
                         f"{', '.join(sorted(channels)) or 'none'} (the estimators need R, G, B)")
    return np.stack([channels[c].astype(np.float32) for c in "RGB"], axis=2)


def read_image_with_info(path) -> tuple[np.ndarray, dict]:
    """Read one image of a pair. Returns (H x W x 3 array, info) with info ``format``,
    ``bit_depth`` and ``kind`` ("processed" for PNG/JPEG, "radiance" for EXR)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"image file {p} does not exist")
    with open(p, "rb") as fh:
        magic = fh.read(8)
    if magic.startswith(EXR_MAGIC):
        return read_exr_rgb(p), {"format": "exr", "bit_depth": None, "kind": "radiance"}
    if magic.startswith(PNG_SIGNATURE) and _png_bit_depth(p) == 16:
        return read_png16(p), {"format": "png", "bit_depth": 16, "kind": "processed"}
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(p) as im:
            fmt = (im.format or "").lower()
            mode = im.mode
            if mode == "P":
                im = im.convert("RGBA" if "transparency" in im.info else "RGB")
                mode = im.mode
            if mode != "RGB":
                hint = {"RGBA": "it has an alpha channel", "L": "it is greyscale",
                        "LA": "it is greyscale with alpha", "CMYK": "it is CMYK",
                        "I;16": "it is 16-bit greyscale"}.get(mode, f"its mode is {mode}")
                raise InputError(f"{p}: the estimators need 3-channel RGB images and {hint}")
            arr = np.asarray(im, dtype=np.uint8).copy()
    except UnidentifiedImageError:
        raise InputError(f"{p} is not an image Pillow can read (PNG, JPEG) nor an EXR file") from None
    except OSError as exc:
        raise InputError(f"cannot read image {p}: {exc}") from None
    return arr, {"format": "jpeg" if fmt in ("jpeg", "mpo") else fmt, "bit_depth": 8,
                 "kind": "processed"}


def write_exr(path, maps: dict) -> Path:
    """Write H x W maps as one scanline EXR with named float32 channels (ZIP compressed)."""
    import OpenEXR

    channels = {}
    shape = None
    for name, arr in maps.items():
        a = np.ascontiguousarray(np.asarray(arr), dtype=np.float32)
        if a.ndim != 2:
            raise InputError(f"map {name!r} must be H x W, not shape {a.shape}")
        if shape is not None and a.shape != shape:
            raise InputError(f"map {name!r} has shape {a.shape}, the others {shape}")
        shape = a.shape
        channels[str(name)] = a
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    out = Path(path)
    with OpenEXR.File(header, channels) as f:
        f.write(str(out))
    return out


def read_exr(path) -> dict[str, np.ndarray]:
    """Every channel of an EXR file as H x W float32 arrays."""
    import OpenEXR

    p = Path(path)
    if not p.is_file():
        raise InputError(f"image file {p} does not exist")
    try:
        with OpenEXR.File(str(p), separate_channels=True) as f:
            return {k: np.asarray(v.pixels, dtype=np.float32) for k, v in f.channels().items()}
    except Exception as exc:   # OpenEXR raises plain RuntimeError/OSError
        raise InputError(f"cannot read EXR file {p}: {exc}") from None


def read_image(path) -> np.ndarray:
    """A PNG (8/16-bit), JPEG or EXR image as an H x W x 3 array (uint8, uint16 or float32)."""
    return read_image_with_info(path)[0]


def write_exr_rgb(path, rgb: np.ndarray) -> Path:
    """Write an H x W x 3 linear image as an EXR with channels R, G, B."""
    return write_exr(path, {"R": rgb[..., 0], "G": rgb[..., 1], "B": rgb[..., 2]})


def write_png(path, pixels: np.ndarray) -> Path:
    """Write an H x W x 3 uint8 (Pillow) or uint16 (:func:`write_png16`) array as PNG."""
    px = np.ascontiguousarray(pixels)
    if px.dtype == np.uint16:
        return write_png16(path, px)
    if px.dtype != np.uint8 or px.ndim != 3 or px.shape[2] != 3:
        raise InputError(f"PNG needs H x W x 3 uint8 or uint16 pixels, not {px.dtype} {px.shape}")
    from PIL import Image

    Image.fromarray(px, "RGB").save(str(path), "PNG")
    return Path(path)


def write_bytes(path, data: bytes) -> Path:
    Path(path).write_bytes(data)
    return Path(path)
