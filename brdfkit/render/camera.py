"""The orthographic camera looking down −z.

Pixel (row i, column j) of a W × H image looks at

    x = cx + hx (2 (j + ½)/W − 1),    y = cy + hy (1 − 2 (i + ½)/H),

from above the scene, along (0, 0, −1). The default (``OrthographicCamera(N)``)
spans x, y ∈ [−1, 1]: the lit-sphere view of a unit sphere at the origin,
where that pixel sees (x, y, √(1 − x² − y²)). With several samples per pixel
the sample positions are jittered uniformly inside the pixel; with one they
are the pixel centres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brdfkit.errors import BRDFKitError

VIEW = np.array([0.0, 0.0, -1.0])
"""The direction every camera ray travels."""


@dataclass(frozen=True)
class OrthographicCamera:
    width: int
    height: int | None = None
    center: tuple[float, float] = (0.0, 0.0)
    half_width: float = 1.0
    half_height: float | None = None
    top: float = 10.0
    """z of the rays' origins (above everything in the scene)."""

    def __post_init__(self):
        if int(self.width) < 1 or (self.height is not None and int(self.height) < 1):
            raise BRDFKitError(f"image size must be a positive number of pixels, got "
                               f"{self.width} x {self.height or self.width}")

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W)."""
        return int(self.height or self.width), int(self.width)

    def pixel_xy(self, jitter=None) -> np.ndarray:
        """(H·W, 2) points x, y of every pixel (row-major); ``jitter`` (H·W, 2) in [0, 1)
        moves each from the pixel centre (½, ½) to that position inside the pixel."""
        h, w = self.shape
        hy = self.half_height if self.half_height is not None else self.half_width * h / w
        i, j = np.divmod(np.arange(h * w), w)
        fx, fy = (0.5, 0.5) if jitter is None else (jitter[:, 0], jitter[:, 1])
        x = self.center[0] + self.half_width * (2 * (j + fx) / w - 1)
        y = self.center[1] + hy * (1 - 2 * (i + fy) / h)
        return np.stack([x, y], -1)

    def rays(self, jitter=None) -> tuple[np.ndarray, np.ndarray]:
        """Origins and directions, (H·W, 3) each."""
        xy = self.pixel_xy(jitter)
        origins = np.concatenate([xy, np.full((len(xy), 1), float(self.top))], -1)
        return origins, np.broadcast_to(VIEW, origins.shape)

    @classmethod
    def framing(cls, lo, hi, height: int, margin: float = 0.05, top: float = 10.0):
        """A camera whose view spans the box ``lo``–``hi`` (x, y) with a relative margin,
        ``height`` pixels tall, with square pixels (the width widened to a whole number of
        them)."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        half = (hi - lo) / 2 * (1 + margin)
        width = max(1, int(round(height * half[0] / half[1])))
        half[0] = half[1] * width / height  # square pixels after rounding the width
        return cls(width, height, tuple((lo + hi) / 2), float(half[0]), float(half[1]), top)
