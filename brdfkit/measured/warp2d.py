"""Mitsuba's ``Marginal2D<Float, D, Continuous=true>`` in numpy: interpolation and inversion.

A 2-D table on [0, 1]² (shape (*params, h, w), x along the last axis), linearly
interpolated in x, y and in D parameters (the table's leading axes, at given
parameter values; outside them the end values hold), as mitsuba
``include/mitsuba/core/distr_2d.h`` builds and evaluates it:

- ``eval(pos, params)``: bilinear interpolation of the data (per slice
  normalized to integrate to 1 when the warp was built with ``normalize``);
- ``invert(sample, params)``: the inverse of the continuous marginal/
  conditional warp: the x coordinate goes through the conditional CDF of the
  (y-interpolated) row, y through the marginal CDF. The CDFs are the exact
  integrals of the bilinear interpolant (trapezoids), built per slice; every
  table (data, conditional, marginal) is interpolated in the parameters
  before use, exactly as mitsuba's ``lookup`` does.

Used for the RGL tables (measured/rgl.py). Float64 throughout (mitsuba's
scalar variants use float32 tables, so results agree to about 1e-6).
"""

from __future__ import annotations

import itertools

import numpy as np


class Marginal2D:
    """One (conditional) 2-D warp; ``normalize=True`` also builds the CDFs for ``invert``."""

    def __init__(self, data, param_values=(), normalize: bool = False):
        data = np.asarray(data, dtype=np.float64)
        self.params = [np.asarray(v, dtype=np.float64) for v in param_values]
        self.res = data.shape[:-2]
        self.h, self.w = data.shape[-2:]
        slices = data.reshape(-1, self.h, self.w).copy()
        self.cond = self.marg = None
        if normalize:
            cond = np.cumsum(0.5 / (self.w - 1) * (slices[..., :-1] + slices[..., 1:]), -1)
            rows = cond[..., -1]
            marg = np.cumsum(0.5 / (self.h - 1) * (rows[:, :-1] + rows[:, 1:]), -1)
            norm = 1.0 / marg[:, -1]
            self.cond = (cond * norm[:, None, None]).reshape(len(slices), -1)
            self.marg = marg * norm[:, None]
            slices *= norm[:, None, None]
        self.data = slices.reshape(len(slices), -1)

    def eval(self, pos, params=()) -> np.ndarray:
        """The interpolated (normalized) data at ``pos`` (n, 2) in [0, 1]²."""
        corners = self._corners(params, len(pos))
        index, frac = self._patch(pos)
        v00, v10, v01, v11 = (self._lookup(self.data, corners, index + d)
                              for d in (0, 1, self.w, self.w + 1))
        fx, fy = frac.T
        return _lerp(_lerp(v00, v10, fx), _lerp(v01, v11, fx), fy)

    def invert(self, sample, params=()) -> np.ndarray:
        """The uniform variate (n, 2) that ``sample()`` maps to ``sample`` (n, 2)."""
        corners = self._corners(params, len(sample))
        index, frac = self._patch(sample)
        px, py = index % self.w, index // self.w
        v00, v10, v01, v11 = (self._lookup(self.data, corners, index + d)
                              for d in (0, 1, self.w, self.w + 1))
        sx, sy = frac.T
        c0, c1 = _lerp(v00, v01, sy), _lerp(v10, v11, sy)
        x = sx * _lerp(c0, c1, 0.5 * sx) / (self.w - 1)
        row = py * (self.w - 1)

        def conditional(i):
            return _lerp(self._lookup(self.cond, corners, row + i),
                         self._lookup(self.cond, corners, row + i + self.w - 1), sy)

        x = x + np.where(px > 0, conditional(np.maximum(px - 1, 0)), 0.0)
        r0 = self._lookup(self.cond, corners, row + self.w - 2)
        r1 = self._lookup(self.cond, corners, row + 2 * (self.w - 1) - 1)
        x = x / _lerp(r0, r1, sy)
        y = sy * _lerp(r0, r1, 0.5 * sy) / (self.h - 1)
        y = y + np.where(py > 0, self._lookup(self.marg, corners, np.maximum(py - 1, 0)), 0.0)
        return np.stack([x, y], -1)

    def _patch(self, pos):
        """Flat index of each point's patch corner (x0, y0) and the fraction inside it; a NaN
        position (the inverse of a row of zeros) reads patch 0 with a NaN fraction, so what
        is interpolated there is NaN too."""
        scaled = np.clip(np.asarray(pos, dtype=np.float64), 0.0, 1.0) * [self.w - 1, self.h - 1]
        corner = np.minimum(np.nan_to_num(scaled).astype(np.intp), [self.w - 2, self.h - 2])
        return corner[:, 0] + corner[:, 1] * self.w, scaled - corner

    def _corners(self, params, n):
        """(slices (n, K), weights (n, K)) of the 2^D parameter corners of each point."""
        lower, weight, strides = [], [], np.cumprod((1,) + self.res[::-1])[-2::-1]
        for values, p in zip(self.params, params, strict=True):
            p = np.broadcast_to(np.asarray(p, dtype=np.float64), (n,))
            if len(values) == 1:
                lower.append(np.zeros(n, np.intp))
                weight.append(np.zeros(n))
                continue
            i = np.clip(np.searchsorted(values, p, side="left") - 1, 0, len(values) - 2)
            weight.append(np.clip((p - values[i]) / (values[i + 1] - values[i]), 0.0, 1.0))
            lower.append(i)
        slices, weights = [], []
        for corner in itertools.product((0, 1), repeat=len(self.params)):  # 2^D corners
            s, w = np.zeros(n, np.intp), np.ones(n)
            for d, up in enumerate(corner):
                step = up if len(self.params[d]) > 1 else 0
                s = s + (lower[d] + step) * strides[d]
                w = w * (weight[d] if up else 1.0 - weight[d])
            slices.append(s)
            weights.append(w)
        return np.stack(slices, -1), np.stack(weights, -1)

    @staticmethod
    def _lookup(table, corners, index):
        slices, weights = corners
        return np.sum(weights * table[slices, index[:, None]], -1)


def _lerp(a, b, t):
    return a + (b - a) * t
