"""Vector helpers on arrays of shape (..., 3) in the local shading frame
(z = normal, x = tangent, y = bitangent)."""

from __future__ import annotations

import numpy as np

from brdfkit.errors import BRDFKitError

NORMAL = np.array([0.0, 0.0, 1.0])


def dot(a, b) -> np.ndarray:
    """Row-wise dot product over the last axis."""
    return np.einsum("...i,...i->...", a, b)


def normalize(v) -> np.ndarray:
    """v / |v| over the last axis (zero vectors stay zero)."""
    v = np.asarray(v, dtype=np.float64)
    n = np.sqrt(dot(v, v))[..., None]
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def reflect(w, n=NORMAL) -> np.ndarray:
    """Mirror direction of ``w`` about ``n``: 2 (w·n) n - w (both leave the surface)."""
    w = np.asarray(w, dtype=np.float64)
    n = np.asarray(n, dtype=np.float64)
    return 2.0 * dot(w, n)[..., None] * n - w


def half_vector(wi, wo) -> np.ndarray:
    """The unit half vector h = (wi + wo) / |wi + wo|."""
    return normalize(np.asarray(wi) + np.asarray(wo))


def spherical_to_cartesian(theta, phi) -> np.ndarray:
    """Unit vector at polar angle ``theta`` from z and azimuth ``phi`` from x (radians)."""
    theta, phi = np.broadcast_arrays(np.asarray(theta, float), np.asarray(phi, float))
    s = np.sin(theta)
    return np.stack([s * np.cos(phi), s * np.sin(phi), np.cos(theta)], axis=-1)


def directions_from_degrees(theta, phi, what: str = "directions") -> np.ndarray:
    """Unit vectors from polar angles θ in [0°, 180°] and azimuths φ, in degrees (a file's
    or a user's angles). Raises BRDFKitError, naming ``what``, for the first θ outside
    [0, 180] or φ that is not finite. θ = 90° gives z = 0 exactly (cos 90° rounds to
    6e-17, which would put the direction above the horizon, where f is not 0)."""
    theta, phi = np.broadcast_arrays(np.asarray(theta, float), np.asarray(phi, float))
    bad = ~(np.isfinite(phi) & (theta >= 0) & (theta <= 180))
    if bad.any():
        i = np.unravel_index(np.argmax(bad), bad.shape)
        raise BRDFKitError(f"{what}: θ must be in [0, 180] degrees and φ finite; "
                           f"got θ={theta[i]:g}, φ={phi[i]:g}")
    w = spherical_to_cartesian(np.radians(theta), np.radians(phi))
    w[..., 2] = np.where(theta == 90, 0.0, w[..., 2])
    return w


def cartesian_to_spherical(w) -> tuple[np.ndarray, np.ndarray]:
    """(theta, phi) of unit vectors; theta in [0, π], phi in [0, 2π)."""
    w = np.asarray(w, dtype=np.float64)
    theta = np.arccos(np.clip(w[..., 2], -1.0, 1.0))
    phi = np.mod(np.arctan2(w[..., 1], w[..., 0]), 2 * np.pi)
    return theta, phi


def orthonormal_basis(n) -> tuple[np.ndarray, np.ndarray]:
    """Tangent and bitangent completing unit normals ``n`` to a right-handed frame.

    Branchless construction of Duff et al. 2017, "Building an Orthonormal
    Basis, Revisited" (JCGT 6(1)).
    """
    n = np.asarray(n, dtype=np.float64)
    sign = np.where(n[..., 2] >= 0, 1.0, -1.0)
    a = -1.0 / (sign + n[..., 2])
    b = n[..., 0] * n[..., 1] * a
    t = np.stack([1 + sign * n[..., 0] ** 2 * a, sign * b, -sign * n[..., 0]], -1)
    s = np.stack([b, sign + n[..., 1] ** 2 * a, -n[..., 1]], -1)
    return t, s


class Frame:
    """A local shading frame (tangent, bitangent, normal) at each of many points."""

    def __init__(self, normal, tangent=None):
        self.n = normalize(normal)
        if tangent is None:
            self.t, self.s = orthonormal_basis(self.n)
        else:
            t = np.asarray(tangent, dtype=np.float64)
            self.t = normalize(t - dot(t, self.n)[..., None] * self.n)
            self.s = np.cross(self.n, self.t)

    def to_local(self, w) -> np.ndarray:
        """World vectors to (x = tangent, y = bitangent, z = normal) coordinates."""
        return np.stack([dot(w, self.t), dot(w, self.s), dot(w, self.n)], axis=-1)

    def to_world(self, v) -> np.ndarray:
        v = np.asarray(v, dtype=np.float64)
        return v[..., 0:1] * self.t + v[..., 1:2] * self.s + v[..., 2:3] * self.n
