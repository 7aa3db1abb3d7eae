"""Slices in the plane of incidence: f (or f cos θo) against the view angle θo.

The slice for an incidence (θi, φi) runs through the plane that holds the
normal and wi. Its signed view angle t ∈ [-90°, 90°] puts wo at θo = |t|,
on the mirror side (φo = φi + π) for t > 0 and on the light's side
(φo = φi, retro-reflection) for t < 0, so the mirror direction is t = +θi.
``slice_plot`` draws it on Cartesian axes, ``polar_plot`` on a polar half
disk (the normal up, the mirror side to the right). One colour per θi, one
line style per SOURCE (measured against fitted: solid against dashed).
"""

from __future__ import annotations

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.geometry.vectors import spherical_to_cartesian
from brdfkit.plots.common import (
    as_sources,
    channel_name,
    channel_values,
    check_figure_path,
    finish,
    incidence,
    labels_for,
    new_figure,
    value_label,
)
from brdfkit.spectral.bands import Bands

THETA_I = tuple(np.radians((0.0, 30.0, 60.0)))
LINE_STYLES = ("-", "--", ":", "-.")
DYNAMIC_RANGE = 1e4
"""On a log scale, values below max / DYNAMIC_RANGE are cut off."""


def slice_directions(theta_i: float, phi_i: float = 0.0, n: int = 721):
    """(signed view angles t (n,) in radians, wi (3,), wo (n, 3)) of one slice."""
    t = np.linspace(-np.pi / 2, np.pi / 2, n)
    wo = spherical_to_cartesian(np.abs(t), np.where(t > 0, phi_i + np.pi, phi_i))
    return t, incidence(theta_i, phi_i), wo


def slice_values(source, theta_i: float, phi_i: float = 0.0, n: int = 721, cosine=False,
                 bands: Bands | str = "rgb", channel="luminance"):
    """(t (n,), plotted values (n,)) of one slice: f or f cos θo, in the channel."""
    bands = Bands.parse(bands)
    t, wi, wo = slice_directions(theta_i, phi_i, n)
    f = channel_values(source.eval(wi, wo, bands), bands, channel)
    return t, f * np.cos(t) if cosine else f


def slice_plot(sources, theta_i=THETA_I, phi_i: float = 0.0, cosine=False, log=False,
               bands: Bands | str = "rgb", channel="luminance", labels=None, n: int = 721,
               ax=None, out=None, source_theta_i=None):
    """f or f cos θo against the signed θo (degrees) for several θi (radians), on ``ax``
    or a new figure; returns the Figure, written to ``out`` as well where one is given.
    ``source_theta_i``: per SOURCE, None or a list beside ``theta_i`` of the θi to draw it
    at instead (None for that θi), e.g. the incidences a measured table holds nearest
    (brdfkit.measured.info.answered_incidence); the legend names them."""
    return _plot(sources, theta_i, phi_i, cosine, log, bands, channel, labels, n, ax, out,
                 source_theta_i, polar=False)


def polar_plot(sources, theta_i=THETA_I, phi_i: float = 0.0, cosine=False, log=False,
               bands: Bands | str = "rgb", channel="luminance", labels=None, n: int = 721,
               ax=None, out=None, source_theta_i=None):
    """The same slices on a polar half disk, the value as the radius (``ax``: polar axes);
    returns the Figure, written to ``out`` as well where one is given; ``source_theta_i`` as
    for :func:`slice_plot`."""
    return _plot(sources, theta_i, phi_i, cosine, log, bands, channel, labels, n, ax, out,
                 source_theta_i, polar=True)


def _plot(sources, theta_i, phi_i, cosine, log, bands, channel, labels, n, ax, out,
          source_theta_i, polar):
    if out is not None:
        check_figure_path(out)
    sources = as_sources(sources)
    labels = labels_for(sources, labels)
    bands = Bands.parse(bands)
    theta_i = np.atleast_1d(np.asarray(theta_i, float))
    drawn = [[None] * len(theta_i) if d is None else list(d)
             for d in (source_theta_i or [None] * len(sources))]
    if len(drawn) != len(sources) or any(len(d) != len(theta_i) for d in drawn):
        raise BRDFKitError("source_theta_i needs one entry per SOURCE, each one per θi")
    if ax is None:
        fig, ax = new_figure((6.4, 4.0 + 0.5 * len(sources)) if polar else (7.2, 4.4),
                             subplot_kw={"projection": "polar"} if polar else {})
    fig = ax.get_figure()
    colours = _colours(len(theta_i))
    top, low = 0.0, np.inf
    for k, (source, label) in enumerate(zip(sources, labels, strict=True)):
        for th, at, colour in zip(theta_i, drawn[k], colours, strict=True):
            t, v = slice_values(source, th if at is None else at, phi_i, n, cosine, bands,
                                channel)
            x = t if polar else np.degrees(t)
            name = f"θi = {np.degrees(th):g}°" + (f", {label}" if len(sources) > 1 else "")
            if at is not None:
                name += f" (drawn at its nearest, {np.degrees(at):.3g}°)"
            ax.plot(x, v, LINE_STYLES[k % len(LINE_STYLES)], color=colour, lw=1.6, label=name)
            top = max(top, float(np.nanmax(v)))
            low = min(low, float(np.min(v[v > 0], initial=np.inf)))
    ylabel = value_label(cosine, channel_name(bands, channel))
    title = labels[0] if len(sources) == 1 else " vs ".join(labels)
    bottom = max(top / DYNAMIC_RANGE, 0.5 * low) if np.isfinite(low) else top / DYNAMIC_RANGE
    if polar:
        _polar_axes(ax, ylabel, log, top, bottom)
    else:
        ax.set_xlabel("θo [deg] in the plane of incidence (+ = mirror side, − = light side)")
        ax.set_ylabel(ylabel)
        ax.set_xlim(-90, 90)
        ax.set_xticks(np.arange(-90, 91, 30))
        ax.grid(alpha=0.3)
        if log:
            ax.set_yscale("log")
            ax.set_ylim(bottom, top * 2)
        else:
            ax.set_ylim(0, top * 1.05 if top > 0 else 1)
    where = f"slices in the plane of incidence, φi = {np.degrees(phi_i):g}°"
    if polar:
        where += f"\nradius: {ylabel}; angle: θo [deg], normal up, mirror side right"
    ax.set_title(f"{title}: {where}", fontsize=10)
    if polar:
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, 0.04), frameon=False,
                  ncol=min(len(theta_i), 3 if len(sources) == 1 else 2))
    else:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    return finish(fig, out)


def _polar_axes(ax, ylabel, log, top, bottom):
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)  # positive t (mirror side) to the right
    ax.set_thetamin(-90)
    ax.set_thetamax(90)
    ax.set_xticks(np.radians(np.arange(-90, 91, 30)))
    if log:
        ax.set_rscale("log")
        ax.set_rlim(bottom, top * 2)
    else:
        from matplotlib.ticker import MaxNLocator

        ax.set_rlim(0, top * 1.05 if top > 0 else 1)
        ax.yaxis.set_major_locator(MaxNLocator(4))
    ax.tick_params(axis="y", labelsize=8)
    # a polar half disk has no room for axis labels that read well: they go in the title
    ax.set_xlabel("θo [deg]: normal up, mirror side right")
    ax.set_ylabel(ylabel)
    ax.xaxis.label.set_visible(False)
    ax.yaxis.label.set_visible(False)


def _colours(n):
    from matplotlib import colormaps

    return colormaps["viridis"](np.linspace(0.0, 0.85, max(n, 1)))[:n]
