"""Light from infinitely far away: a uniform radiance, a lat-long image, a procedural sky.

Every environment gives ``radiance(d, bands)`` for world directions d (n, 3),
``sample(u) -> (d, pdf)`` and ``pdf(d)`` (per solid angle), so the integrator
can combine light sampling with BRDF sampling by multiple importance sampling.

Lat-long convention: an H × W image of linear sRGB radiance; row v covers the
polar angle θ ∈ [π v/H, π (v+1)/H] from +z (up, toward the camera; the ground
is z = −1), column u the azimuth φ ∈ [2π u/W, 2π (u+1)/W] from +x toward +y.
The radiance is constant over a texel, and the sampler draws texels with
probability ∝ luminance · sin θ_v (piecewise-constant 2-D distribution,
marginal over rows then conditional over columns; Pharr, Jakob & Humphreys,
"Physically Based Rendering", 3rd ed., §14.2.4), so

    pdf(d) = p(u, v) · H W / (2π² sin θ).

On wavelength bands a texel's RGB becomes a spectrum through the linear
Mallett & Yuksel 2019 basis (the RGB upsampling of :mod:`brdfkit.spectral`).

Files: ``.exr`` is read with the OpenEXR package (PyPI wheels bundle the
library); ``.hdr`` and other formats with imageio, which needs a backend able
to read them (e.g. ``pip install imageio[opencv]``; imageio's FreeImage plugin
would download a binary, which brdfkit does not do); ``.npy`` is an H × W × 3
float array. ``sky`` is the built-in procedural sky (:func:`sky`).
"""

from __future__ import annotations

import io
import math
import os
import sys
import tempfile
import tokenize
import warnings
from contextlib import contextmanager, redirect_stdout
from pathlib import Path

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.geometry.vectors import cartesian_to_spherical, spherical_to_cartesian
from brdfkit.numbers import numbers_or_none
from brdfkit.spectral.bands import Bands
from brdfkit.spectral.quantity import as_spectrum

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
"""Y of linear sRGB (Rec. 709)."""


def rgb_basis(bands: Bands) -> np.ndarray:
    """(nb, 3): the spectrum of linear sRGB (r, g, b) on ``bands`` is basis @ rgb."""
    if bands.is_rgb:
        return np.eye(3)
    return np.stack([as_spectrum(list(e)).on(bands) for e in np.eye(3)], -1)


class UniformEnvironment:
    """The same radiance (a number, r,g,b or a spectrum) from every direction."""

    def __init__(self, radiance=1.0):
        self.value = radiance

    def radiance(self, d, bands: Bands) -> np.ndarray:
        from brdfkit.render.scene import emission

        return np.broadcast_to(emission(self.value, bands), (len(d), len(bands)))

    def sample(self, u):
        z = 1 - 2 * u[:, 0]
        phi = 2 * np.pi * u[:, 1]
        r = np.sqrt(np.maximum(0.0, 1 - z * z))
        d = np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)
        return d, np.full(len(u), 1 / (4 * np.pi))

    def pdf(self, d) -> np.ndarray:
        return np.full(len(d), 1 / (4 * np.pi))


class LatLongEnvironment:
    """A lat-long image of linear sRGB radiance (module doc), importance sampled."""

    def __init__(self, rgb):
        rgb = np.asarray(rgb, dtype=np.float64)
        if rgb.ndim != 3 or rgb.shape[2] < 3 or rgb.shape[0] < 1 or rgb.shape[1] < 1:
            raise BRDFKitError(f"an environment image must be H x W x 3, got {rgb.shape}")
        rgb = rgb[..., :3]
        if not np.all(np.isfinite(rgb)) or np.any(rgb < 0):
            raise BRDFKitError("an environment image must be finite and non-negative")
        self.rgb = rgb
        h, w = rgb.shape[:2]
        self.sin_theta = np.sin(np.pi * (np.arange(h) + 0.5) / h)
        weight = (rgb @ LUMINANCE) * self.sin_theta[:, None]
        if weight.sum() <= 0:
            weight = np.broadcast_to(self.sin_theta[:, None], (h, w))
        self.p = weight / weight.sum()  # texel probabilities
        self.row_cdf = np.cumsum(self.p.sum(1))
        rows = self.p.sum(1, keepdims=True)
        self.col_cdf = np.cumsum(np.divide(self.p, rows, out=np.full_like(self.p, 1 / w),
                                           where=rows > 0), 1)
        self._basis: dict[Bands, np.ndarray] = {}

    def _texel(self, d):
        h, w = self.rgb.shape[:2]
        theta, phi = cartesian_to_spherical(d)
        v = np.clip((theta / np.pi * h).astype(int), 0, h - 1)
        u = np.clip((phi / (2 * np.pi) * w).astype(int), 0, w - 1)
        return v, u

    def radiance(self, d, bands: Bands) -> np.ndarray:
        v, u = self._texel(d)
        if bands not in self._basis:
            self._basis[bands] = rgb_basis(bands)
        return self.rgb[v, u] @ self._basis[bands].T

    def sample(self, u):
        h, w = self.rgb.shape[:2]
        v, fv = _invert(self.row_cdf, u[:, 0])
        c, fu = _invert(self.col_cdf[v], u[:, 1])
        theta = np.pi * (v + fv) / h  # uniform inside the chosen texel
        phi = 2 * np.pi * (c + fu) / w
        d = spherical_to_cartesian(theta, phi)
        return d, self.pdf(d)

    def pdf(self, d) -> np.ndarray:
        h, w = self.rgb.shape[:2]
        v, u = self._texel(d)
        sin = np.sin(np.arccos(np.clip(d[:, 2], -1, 1)))
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(sin > 0, self.p[v, u] * h * w / (2 * np.pi**2 * sin), 0.0)


def _invert(cdf, u):
    """Index k with cdf[k-1] <= u < cdf[k] (cdf (n,) or one row per u, (m, n)), and the
    position (u - cdf[k-1]) / (cdf[k] - cdf[k-1]) in [0, 1) of u inside that cell."""
    cdf = np.broadcast_to(cdf, (len(u), cdf.shape[-1]))
    n = cdf.shape[1]
    k = np.minimum((cdf <= u[:, None]).sum(1), n - 1)
    rows = np.arange(len(u))
    lo = np.where(k > 0, cdf[rows, np.maximum(k - 1, 0)], 0.0)
    width = cdf[rows, k] - lo
    f = np.divide(u - lo, width, out=np.full(len(u), 0.5), where=width > 0)
    return k, np.clip(f, 0.0, 1 - 1e-12)


def sky(height: int = 64, zenith=(0.25, 0.45, 1.0), horizon=(1.0, 1.0, 1.0),
        ground=(0.12, 0.1, 0.08), sun=(0.6, 0.3, 0.75), sun_radiance=40.0,
        sun_radius: float = 0.06) -> LatLongEnvironment:
    """A procedural sky: a blue-to-white gradient over z > 0 (up), a dim ground below,
    and a small bright sun in the direction ``sun`` (its angular radius in radians)."""
    h, w = height, 2 * height
    theta = np.pi * (np.arange(h) + 0.5) / h
    phi = 2 * np.pi * (np.arange(w) + 0.5) / w
    d = spherical_to_cartesian(theta[:, None], phi[None, :])
    up = np.clip(d[..., 2], 0.0, 1.0)[..., None] ** 0.5
    img = np.where(d[..., 2:3] > 0,
                   np.asarray(horizon) * (1 - up) + np.asarray(zenith) * up, ground)
    s = np.asarray(sun, float) / np.linalg.norm(sun)
    img = img + sun_radiance * (d @ s > np.cos(sun_radius))[..., None]
    return LatLongEnvironment(img)


def load_environment(spec) -> UniformEnvironment | LatLongEnvironment | None:
    """``None``, an environment, ``sky``, a number/``r,g,b`` (uniform) or an image file."""
    if spec is None or isinstance(spec, UniformEnvironment | LatLongEnvironment):
        return spec
    if isinstance(spec, np.ndarray):
        return LatLongEnvironment(spec)
    text = str(spec).strip()
    if text.lower() == "sky":
        return sky()
    values = numbers_or_none(text)
    if values is not None:
        return UniformEnvironment(values[0] if len(values) == 1 else values)
    path = Path(text)
    img = read_image(path)
    try:
        return LatLongEnvironment(img)
    except BRDFKitError as e:
        raise BRDFKitError(f"{path}: {e}") from None


EXR_MAX_EXPANSION = 1032
"""The most pixel bytes an .exr may decode to per byte of file: deflate's largest ratio
(zlib's technical notes: 1032:1), the highest of OpenEXR's lossless codecs. A header that
declares more is refused before OpenEXR allocates its pixel buffer."""


def read_image(path: Path) -> np.ndarray:
    """A float image H × W × 3 from .exr (OpenEXR), .npy, or what imageio can read.

    The sizes an .exr or .npy header declares are checked against the file's size before
    anything is allocated (``EXR_MAX_EXPANSION``; a .npy array must fit in its file)."""
    if not path.exists():
        raise BRDFKitError(f"{path}: no such environment file (or give 'sky' or a radiance)")
    if not path.is_file():
        raise BRDFKitError(f"{path}: not a file (an environment is an image file, 'sky' or a "
                           f"radiance)")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        img = _read_npy(path)
    elif suffix == ".exr":
        img = _read_exr(path)
    else:
        import imageio.v3 as iio

        try:
            with warnings.catch_warnings():  # imageio tries its legacy plugins in turn
                warnings.simplefilter("ignore", DeprecationWarning)
                img = iio.imread(path)
        except Exception as e:  # imageio raises several kinds; report in one line
            raise BRDFKitError(f"{path}: cannot read this image ({_first_line(e)}); "
                               f"use .exr or .npy") from None
    with np.errstate(invalid="ignore"):  # a signalling NaN; LatLongEnvironment refuses NaN
        img = np.asarray(img, dtype=np.float64)
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, -1)
    return img


def _read_npy(path: Path) -> np.ndarray:
    """A numeric 2-D or 3-D .npy array (numpy's format 1.0 or 2.0), its header checked
    against the file's size before the data is read (numpy.lib.format)."""
    fmt = np.lib.format
    size = path.stat().st_size
    with open(path, "rb") as f:
        try:
            version = fmt.read_magic(f)
            read_header = {(1, 0): fmt.read_array_header_1_0,
                           (2, 0): fmt.read_array_header_2_0}.get(version)
            if read_header is not None:
                shape, fortran, dtype = read_header(f)  # ast/tokenize parse the header text
        except (ValueError, TypeError, EOFError, SyntaxError, tokenize.TokenError) as e:
            raise BRDFKitError(f"{path}: not a .npy array ({_first_line(e)})") from None
        if read_header is None:
            raise BRDFKitError(f"{path}: .npy format version {version[0]}.{version[1]} is not "
                               f"supported (brdfkit reads 1.0 and 2.0)")
        if dtype.kind not in "biuf" or dtype.fields is not None or dtype.subdtype is not None:
            raise BRDFKitError(f"{path}: a .npy environment holds numbers, not {dtype}")
        if len(shape) not in (2, 3) or min(shape) < 0:
            raise BRDFKitError(f"{path}: a .npy environment is H x W x 3, got shape {shape}")
        count = math.prod(shape)
        if count * dtype.itemsize > size - f.tell():
            raise BRDFKitError(f"{path}: truncated .npy file: its header declares {shape} "
                               f"{dtype}, {count * dtype.itemsize} bytes, the file holds "
                               f"{size - f.tell()} after the header")
        data = np.fromfile(f, dtype=dtype, count=count)
    return data.reshape(shape[::-1]).T if fortran else data.reshape(shape)


def _read_exr(path: Path) -> np.ndarray:
    """The R, G, B channels of an .exr (OpenEXR), its data window checked first.

    OpenEXR's C library reports a corrupt file on file descriptor 2 and its Python binding
    prints a warning to stdout before raising; both are captured (``_captured``), and the
    library's own reason becomes the one line of the error."""
    import OpenEXR

    messages: list[str] = []
    try:
        with _captured(messages):
            with OpenEXR.File(str(path), header_only=True) as f:  # the header lives with f
                lo, hi = (np.asarray(c, dtype=np.int64) for c in f.header()["dataWindow"])
                planes = len(f.header()["channels"])
            width, height = (hi - lo + 1).tolist()
            if width < 1 or height < 1:
                raise BRDFKitError(f"{path}: empty .exr data window {width} x {height}")
            if width * height * planes * 4 > EXR_MAX_EXPANSION * path.stat().st_size:
                raise BRDFKitError(f"{path}: the .exr header declares {width} x {height} "
                                   f"pixels of {planes} channels, more than its "
                                   f"{path.stat().st_size} bytes can hold")
            with OpenEXR.File(str(path)) as f:
                channels = f.channels()
                names = list(channels)
                if "RGB" in channels or "RGBA" in channels:
                    img = channels["RGB" if "RGB" in channels else "RGBA"].pixels[..., :3]
                elif all(c in channels for c in "RGB"):
                    img = np.stack([channels[c].pixels for c in "RGB"], -1)
                else:
                    img = None
    except BRDFKitError:
        raise
    except Exception as e:  # OpenEXR raises RuntimeError, ValueError, ...; one line
        reasons = [m.split(": ", 1)[-1] for m in messages if "EXR_ERR" in m]
        raise BRDFKitError(f"{path}: cannot read this .exr "
                           f"({reasons[0] if reasons else _first_line(e)})") from None
    if img is None:
        raise BRDFKitError(f"{path}: no R, G, B channels (has {', '.join(names) or 'none'})")
    return img


@contextmanager
def _captured(messages: list[str]):
    """Run the block with file descriptor 2 and sys.stdout going to buffers, whose lines are
    appended to ``messages`` afterwards."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as err, redirect_stdout(io.StringIO()) as out:
        os.dup2(err.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            err.seek(0)
            messages += err.read().decode(errors="replace").splitlines()
            messages += out.getvalue().splitlines()


def _first_line(e: Exception) -> str:
    return (str(e).splitlines() or [type(e).__name__])[0]
