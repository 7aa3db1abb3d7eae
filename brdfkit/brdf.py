"""The protocol every evaluable thing keeps, and direction checking.

A BRDF value is ``f(wi, wo)`` in 1/sr, without any cosine factor (DESIGN.md).
``wi`` points from the surface toward the light, ``wo`` toward the viewer;
both are unit vectors of shape ``(..., 3)`` in the local frame (z = normal).
``eval`` returns ``(..., len(bands))`` and is 0 where either direction is at
or below the horizon. Precision follows the directions, as in numpy: float32
``wi`` and ``wo`` give a float32 result (the compiled kernels then compute in
float32, as a renderer does; the numpy models compute in float64 and cast),
anything else float64 (:func:`precision`).
"""

from __future__ import annotations

import functools
from typing import Protocol, runtime_checkable

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.parallel import compile_kernels
from brdfkit.spectral.bands import Bands

UNIT_TOLERANCE = 1e-5
"""How far from 1 a direction's length may be before it is refused."""
NORM2_TOLERANCE = 2 * UNIT_TOLERANCE
"""The same bound on |‖w‖² - 1|, which is what the checks compute."""


@runtime_checkable
class BRDF(Protocol):
    """Anything that evaluates a BRDF: a model, a measured table, a fit result."""

    def eval(self, wi: np.ndarray, wo: np.ndarray, bands: Bands) -> np.ndarray:
        """f(wi, wo) in 1/sr, shape ``broadcast(wi, wo).shape[:-1] + (len(bands),)``."""
        ...


def precision(wi, wo) -> type:
    """``np.float32`` where both direction arrays are float32, else ``np.float64``."""
    single = all(getattr(w, "dtype", None) == np.float32 for w in (wi, wo))
    return np.float32 if single else np.float64


def as_directions(wi, wo, dtype=np.float64, unit=True) -> tuple[np.ndarray, np.ndarray]:
    """Check two direction arrays, as ``dtype``, and broadcast them against each other.

    Raises BRDFKitError for a last axis that is not 3, non-finite entries,
    vectors that are not unit length, or shapes that do not broadcast.
    ``unit=False`` leaves the finite and unit-length tests to a compiled kernel that
    counts the rows failing them in its own pass over the directions and then calls
    :func:`check_unit`.
    """
    wi = _as_vectors("wi", wi, dtype, unit)
    wo = _as_vectors("wo", wo, dtype, unit)
    try:
        return np.broadcast_arrays(wi, wo)
    except ValueError:
        raise BRDFKitError(
            f"wi of shape {wi.shape} and wo of shape {wo.shape} do not broadcast"
        ) from None


def _as_vectors(name: str, w, dtype, unit: bool) -> np.ndarray:
    w = np.asarray(w, dtype=dtype)
    if w.ndim == 0 or w.shape[-1] != 3:
        raise BRDFKitError(f"{name} must have shape (..., 3), got {w.shape}")
    if unit:
        check_unit(name, w)
    return w


def check_unit(name: str, w: np.ndarray) -> None:
    """Raise BRDFKitError naming the first entry of ``w`` (..., 3) that is not a finite
    unit vector, if there is one."""
    if w.size and _count_not_unit()(as_rows(w), NORM2_TOLERANCE):
        norm2 = np.einsum("...i,...i->...", w, w)
        bad = ~(np.abs(norm2 - 1.0) <= NORM2_TOLERANCE)
        index = tuple(int(i) for i in np.unravel_index(np.argmax(bad), bad.shape))
        raise BRDFKitError(
            f"{name} must be unit vectors: {name}{list(index)} = {np.array2string(w[index])} "
            f"has length {np.sqrt(norm2[index]):.6g}"
        )


def as_rows(w: np.ndarray) -> np.ndarray:
    """``w`` (..., 3) as read-only (N, 3) for a compiled kernel: a view where the strides
    allow (any 2-d input, a contiguous one of any rank), else one copy (e.g. (N, 1, 3)
    against (1, M, 3)). Read-only also spares numba numpy's warning on the writeable flag
    of broadcast views."""
    w = w.reshape(-1, 3).view()
    w.flags.writeable = False
    return w


prange = range  # numba's prange in the compiled namespace (brdfkit.parallel)


def _count_loop(w, tolerance):
    bad = 0
    for i in prange(w.shape[0]):
        n2 = w[i, 0] * w[i, 0] + w[i, 1] * w[i, 1] + w[i, 2] * w[i, 2]
        bad += 0 if abs(n2 - 1.0) <= tolerance else 1  # NaN fails the test
    return bad


@functools.cache
def _count_not_unit():
    """How many rows have |‖w‖² - 1| > tolerance or a non-finite entry: one compiled pass
    (about 3x faster than numpy's einsum and two reductions on 10^6 vectors); numba is
    imported on the first check, never by ``import brdfkit``."""
    return compile_kernels(globals(), [_count_loop])[0]
