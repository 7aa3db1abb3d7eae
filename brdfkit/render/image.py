"""Writing a render by the output file's extension, and the colour conversion.

- ``.png``: display sRGB, 8 bits: linear sRGB clipped to [0, 1], the sRGB
  transfer function (``encode_srgb``), rounded; written with imageio.
- ``.exr``: linear sRGB, 32-bit float R, G, B, with the OpenEXR package.
- ``.npy``: the linear values on the render's bands, H × W × bands, float64.

Spectral values become linear sRGB as radiances (``to_linear_srgb`` with no
illuminant: a flat spectrum of 1 has Y = 1), with no white balance. Every
file is written to a temporary sibling and renamed (``atomic_write``).
"""

from __future__ import annotations

import io
import json
import tempfile
from pathlib import Path

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write
from brdfkit.spectral.bands import Bands
from brdfkit.spectral.colorimetry import encode_srgb, to_linear_srgb

FORMATS = (".png", ".exr", ".npy")


def linear_srgb(values, bands: Bands) -> np.ndarray:
    """(…, 3) linear sRGB of radiances on ``bands`` (RGB passes through)."""
    return to_linear_srgb(values, bands, illuminant=None)


def display_srgb(values, bands: Bands) -> np.ndarray:
    """(…, 3) uint8 display sRGB."""
    return np.round(encode_srgb(linear_srgb(values, bands)) * 255).astype(np.uint8)


def check_output(path) -> Path:
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise BRDFKitError(f"{path}: the output must end in {', '.join(FORMATS)}")
    if not path.parent.is_dir():
        raise BRDFKitError(f"{path}: the directory {path.parent} does not exist")
    return path


def write_image(path, values, bands: Bands, metadata: dict | None = None) -> Path:
    """Write H × W × bands linear values to ``path`` (format by extension); ``metadata``
    (what made the image: engine, clamp, …) goes into a PNG text chunk ``brdfkit`` or an
    EXR header attribute ``brdfkit`` as JSON (a .npy file has no metadata)."""
    path = check_output(path)
    suffix = path.suffix.lower()
    text = json.dumps(metadata, default=str) if metadata else None
    if suffix == ".npy":
        with atomic_write(path) as f:
            np.save(f, np.asarray(values, dtype=np.float64))
        return path
    if suffix == ".png":
        from PIL import Image, PngImagePlugin

        info = PngImagePlugin.PngInfo()
        if text:
            info.add_text("brdfkit", text)
        buffer = io.BytesIO()
        Image.fromarray(display_srgb(values, bands)).save(buffer, "PNG", pnginfo=info)
        data = buffer.getvalue()
    else:
        data = _exr_bytes(linear_srgb(values, bands).astype(np.float32), text)
    with atomic_write(path) as f:
        f.write(data)
    return path


def _exr_bytes(rgb: np.ndarray, text: str | None = None) -> bytes:
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    if text:
        header["brdfkit"] = text
    with tempfile.TemporaryDirectory() as tmp:
        name = str(Path(tmp) / "image.exr")
        with OpenEXR.File(header, {"RGB": np.ascontiguousarray(rgb)}) as f:
            f.write(name)
        return Path(name).read_bytes()

