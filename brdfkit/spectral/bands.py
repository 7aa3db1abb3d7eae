"""Bands: what the spectral (last) axis of every result means.

Either the three channels of linear sRGB (Rec. 709 primaries, D65 white), or
a grid of wavelengths in nm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.numbers import numbers_or_none

RGB_LABELS = ("R", "G", "B")
MAX_BANDS = 10_000
"""The most wavelengths a grid may have (refused before anything is allocated): 1 nm
steps over 380-780 nm are 401; 10^4 keeps one band of a 10^6-pair evaluation at 80 GB."""


@dataclass(frozen=True)
class Bands:
    """The spectral axis: ``Bands.rgb()`` or ``Bands.wavelengths(nm)``."""

    kind: str  # "rgb" or "spectral"
    nm: tuple[float, ...] = ()

    @classmethod
    def rgb(cls) -> Bands:
        return cls("rgb")

    @classmethod
    def wavelengths(cls, nm) -> Bands:
        """A wavelength grid in nm: strictly increasing, positive, finite."""
        nm = np.atleast_1d(np.asarray(nm, dtype=np.float64))
        if nm.ndim != 1 or nm.size == 0:
            raise BRDFKitError("wavelengths must be a non-empty 1-D list of nm")
        if nm.size > MAX_BANDS:
            raise BRDFKitError(f"{nm.size} wavelengths; at most {MAX_BANDS} are allowed")
        if not np.all(np.isfinite(nm)) or np.any(nm <= 0):
            raise BRDFKitError("wavelengths must be finite and positive (nm)")
        if np.any(np.diff(nm) <= 0):
            raise BRDFKitError("wavelengths must be strictly increasing")
        return cls("spectral", tuple(float(x) for x in nm))

    @classmethod
    def parse(cls, text) -> Bands:
        """``rgb``, ``START:STOP:STEP`` (nm, STOP included), or ``550`` / ``450,550,650``;
        also a sequence or array of wavelengths in nm, or a ``colour.SpectralShape``."""
        if isinstance(text, Bands):
            return text
        if all(hasattr(text, a) for a in ("start", "end", "interval")):  # SpectralShape
            text = f"{text.start}:{text.end}:{text.interval}"
        elif isinstance(text, list | tuple | np.ndarray):
            values = np.asarray(text)
            if values.ndim != 1 or values.dtype.kind not in "iuf":
                raise BRDFKitError(f"bands as a sequence must be wavelengths in nm, got "
                                   f"{text!r}")
            if len(values) > MAX_BANDS:
                raise BRDFKitError(f"at most {MAX_BANDS} wavelengths are allowed, got "
                                   f"{len(values)}")
            return cls.wavelengths(values.astype(np.float64))
        text = str(text).strip().lower()
        if text == "rgb":
            return cls.rgb()
        usage = ("bands must be 'rgb', START:STOP:STEP in nm (e.g. 380:780:5) or a list of "
                 f"nm, got {text!r}")
        if ":" in text:
            numbers = numbers_or_none(text, sep=":")
            if numbers is None or len(numbers) != 3:
                raise BRDFKitError(usage)
            start, stop, step = numbers
            if not all(map(math.isfinite, numbers)):
                raise BRDFKitError(f"{usage}: START, STOP and STEP must be finite")
            if step <= 0 or stop < start:
                raise BRDFKitError(f"{usage}: STEP must be positive and STOP >= START")
            span = (stop - start) / step + 1e-9  # inf where the division overflows
            if not span < MAX_BANDS:
                raise BRDFKitError(f"{usage}: that is {span + 1:.6g} wavelengths; at most "
                                   f"{MAX_BANDS} are allowed")
            numbers = start + step * np.arange(math.floor(span) + 1)
        else:
            numbers = numbers_or_none(text)
            if numbers is None:
                raise BRDFKitError(usage)
        try:
            return cls.wavelengths(numbers)
        except BRDFKitError as e:
            raise BRDFKitError(f"{usage}: {e}") from None

    @property
    def is_rgb(self) -> bool:
        return self.kind == "rgb"

    @property
    def wavelengths_nm(self) -> np.ndarray:
        """The wavelengths in nm (spectral bands only)."""
        if self.is_rgb:
            raise BRDFKitError("RGB bands have no wavelength grid")
        return np.asarray(self.nm)

    @property
    def labels(self) -> list[str]:
        """Human-readable names of the bands: ``R, G, B`` or ``550 nm``."""
        if self.is_rgb:
            return list(RGB_LABELS)
        return [f"{w:g} nm" for w in self.nm]

    def to_json(self) -> str | list[float]:
        return "rgb" if self.is_rgb else list(self.nm)

    def __len__(self) -> int:
        return 3 if self.is_rgb else len(self.nm)

    def __str__(self) -> str:
        if self.is_rgb:
            return "rgb"
        return f"{len(self.nm)} wavelengths {self.nm[0]:g}-{self.nm[-1]:g} nm"
