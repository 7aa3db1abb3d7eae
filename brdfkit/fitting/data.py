"""A table's samples prepared once for fitting, and how a model is scored on them.

``FitData.from_table`` reads ``table.to_samples()`` (directions, values and
solid-angle weights of the measured entries above the horizon) and the values'
standard errors (``sample_stderr``, where the table has them), leaves out
samples with θi or θo above the grazing cutoff (80° by default), and keeps
cos θi and the normalized weights ŵ = w / Σ w. ``subsample`` draws a seeded
subset for the global search, ``split`` a seeded random part (20 % by
default) held out from the fit (both without replacement, weights renormalized
in each part); every per-sample array (values, weights, standard errors, bin
nodes) follows.

Binned tables. A goniometer table (metadata ``bins``: ``n_theta`` rings of
equal Δθ over [0°, 90°] by ``n_phi`` equal azimuth sectors, the layout of
``brdfkit.goniometer.histogram``) holds in each row the average of f over the
row's outgoing bin in projected solid angle,
f̄ = ∫_bin f cos θo dωo / ∫_bin cos θo dωo, listed at the bin's centroid. A
model is scored as the table measured it: :meth:`FitData.evaluate` averages it
over each bin at K = 4 × 4 sub-bin nodes, the midpoints of a 4 × 4 split of
the bin in (u = sin²θo, φo) with equal weights (``BinLayout.nodes``). Since
cos θ dω = ½ du dφ, equal cells in (u, φ) have equal projected solid angle:
this is the midpoint rule for f̄, exact for f linear in (u, φ) over a cell.
It costs K model evaluations per sample. A lobe narrower than a bin is then
judged by what it puts into the bin, not by its value at the centroid: fitted
to exact bin averages of Phong lobes n = 100, 300, 1000 (about 5.7°, 3.3°,
1.8° wide; a bin is 10° × 15°), the exponent comes back as 98, 288, 879, and
as 75, 144, 181 when the model is evaluated at the centroids (the fit of
tests/fitting/test_bins.py, which tests n = 300). Tables without ``bins`` are
evaluated at their sample directions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.goniometer.histogram import BinLayout
from brdfkit.spectral.bands import Bands

DEFAULT_CUTOFF_DEG = 80.0
HOLDOUT = 0.2
SUB_BINS = 4
"""Sub-bin nodes per bin side: K = SUB_BINS² nodes per bin (module doc)."""


@dataclass(eq=False)
class FitData:
    wi: np.ndarray
    wo: np.ndarray
    r: np.ndarray
    w_hat: np.ndarray
    bands: Bands
    cutoff_deg: float = DEFAULT_CUTOFF_DEG
    source: dict = field(default_factory=dict)
    channels: np.ndarray | None = None
    """0/1 per band: which bands the loss counts (all, unless fitting one channel)."""
    sigma: np.ndarray | None = None
    """(n, nb) standard errors of r, or None where the table has none."""
    nodes: np.ndarray | None = None
    """(n, K, 3) outgoing sub-bin nodes of a binned table (module doc), or None."""

    def __post_init__(self):
        self.cos_i = self.wi[:, 2]
        self.cos_o = self.wo[:, 2]
        if self.channels is None:
            self.channels = np.ones(len(self.bands))

    @property
    def n(self) -> int:
        return len(self.r)

    @classmethod
    def from_table(cls, table, cutoff_deg: float = DEFAULT_CUTOFF_DEG) -> FitData:
        if not 0 < cutoff_deg <= 90:
            raise BRDFKitError(f"the grazing cutoff must be in (0, 90] degrees, got {cutoff_deg:g}")
        bands = table.bands
        values = getattr(table, "values", None)
        if values is not None:
            flat = np.asarray(values).reshape(-1, len(bands))
            if flat.shape[0] == 0:
                raise BRDFKitError("the table is empty: no samples to fit")
            empty = ~np.isfinite(flat).any(axis=0)
            if empty.any():
                label = bands.labels[int(np.argmax(empty))]
                raise BRDFKitError(f"band {label} of the table has no finite value (all NaN); "
                                   f"nothing to fit in it")
        wi, wo, r, w = table.to_samples()
        if len(r) == 0:
            raise BRDFKitError("the table has no measured samples above the horizon")
        cos_cut = math.cos(math.radians(cutoff_deg))
        keep = (wi[:, 2] >= cos_cut) & (wo[:, 2] >= cos_cut) & (w > 0)
        if not keep.any():
            raise BRDFKitError(f"no table samples left with θi, θo <= {cutoff_deg:g}° "
                               f"(the grazing cutoff)")
        w = w[keep]
        meta = getattr(table, "metadata", {}) or {}
        source = {"source": meta.get("source", ""), "samples": int(keep.sum()),
                  "samples_total": int(len(r))}
        sigma = table.sample_stderr()
        layout = _bin_layout(meta)
        wo = np.ascontiguousarray(wo[keep])
        nodes = None if layout is None else layout.nodes(SUB_BINS)[layout.index(wo)]
        return cls(np.ascontiguousarray(wi[keep]), wo, np.ascontiguousarray(r[keep]),
                   w / w.sum(), bands, cutoff_deg, source,
                   sigma=None if sigma is None else sigma[keep], nodes=nodes)

    def evaluate(self, fn) -> np.ndarray:
        """(n, nb) values of ``fn(wi, wo)`` (a model's values at directions of any leading
        shape) as the table measured them: at the sample directions, or averaged over
        each outgoing bin of a binned table (module doc)."""
        if self.nodes is None:
            return fn(self.wi, self.wo)
        n, k = self.nodes.shape[:2]
        if getattr(self, "_flat", None) is None:  # (n k, 3) pairs: the kernels' one layout
            self._flat = (np.repeat(self.wi, k, axis=0),
                          np.ascontiguousarray(self.nodes.reshape(-1, 3)))
        # the sum over the k nodes by einsum: numpy's mean over a middle axis takes ~5x longer
        return np.einsum("nkc->nc", fn(*self._flat).reshape(n, k, -1)) / k

    def subsample(self, size: int, rng: np.random.Generator) -> FitData:
        if size >= self.n:
            return self
        return self._take(np.sort(rng.choice(self.n, size=size, replace=False)))

    def split(self, fraction: float = HOLDOUT, seed: int = 0) -> tuple[FitData, FitData | None]:
        """(fitted, held out): a seeded random ``fraction`` of the samples, round(fraction n)
        of them, held out, the rest fitted; held out is None where that rounds to 0."""
        if not 0 <= fraction < 1:
            raise BRDFKitError(f"the held-out fraction must be in [0, 1), got {fraction:g}")
        size = min(round(fraction * self.n), self.n - 1)
        if size == 0:
            return self, None
        out = np.zeros(self.n, dtype=bool)
        out[np.random.default_rng(seed).choice(self.n, size=size, replace=False)] = True
        return self._take(np.flatnonzero(~out)), self._take(np.flatnonzero(out))

    def only_band(self, c: int) -> FitData:
        """The same samples with the loss counting band ``c`` alone (per-channel fitting)."""
        channels = np.zeros(len(self.bands))
        channels[c] = 1.0
        return replace(self, channels=channels)

    def _take(self, pick: np.ndarray) -> FitData:
        """The samples ``pick`` (indices), weights renormalized."""
        w = self.w_hat[pick]
        return replace(self, wi=self.wi[pick], wo=self.wo[pick], r=self.r[pick],
                       w_hat=w / w.sum(),
                       sigma=None if self.sigma is None else self.sigma[pick],
                       nodes=None if self.nodes is None else self.nodes[pick])


def _bin_layout(meta: dict) -> BinLayout | None:
    """The outgoing bins a goniometer table's metadata describes, or None."""
    bins = meta.get("bins")
    if bins is None:
        return None
    try:
        n_theta, n_phi = int(bins["n_theta"]), int(bins["n_phi"])
    except (KeyError, TypeError, ValueError):
        raise BRDFKitError("metadata bins must give the integers n_theta and n_phi (rings of "
                           "equal Δθ over [0, 90]° by equal azimuth sectors)") from None
    return BinLayout(n_theta, n_phi)
