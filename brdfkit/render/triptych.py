"""Renders side by side: the lecture's triptych (local, direct, global illumination of one
scene under one camera), one labelled panel each.

``.png``: a matplotlib figure, one panel per render in display sRGB (linear sRGB clipped to
[0, 1], the sRGB transfer function), titled by its label, axes off (the panels are images
of one scene, in pixels). ``.exr`` / ``.npy``: the linear values side by side, separated by
a black column :data:`GAP` pixels wide, no labels (the labels go into the metadata).
"""

from __future__ import annotations

import io

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write
from brdfkit.render.image import check_output, write_image
from brdfkit.spectral.colorimetry import encode_srgb

GAP = 4


def side_by_side(values: list[np.ndarray]) -> np.ndarray:
    """H × (Σ W + gaps) × C of equally tall H × W × C arrays."""
    if len({v.shape[0] for v in values}) != 1 or len({v.shape[2] for v in values}) != 1:
        raise BRDFKitError("panels side by side need one height and one band count")
    gap = np.zeros((values[0].shape[0], GAP, values[0].shape[2]))
    parts = [values[0]]
    for v in values[1:]:
        parts += [gap, v]
    return np.concatenate(parts, axis=1)


def write_panels(path, panels: list[tuple[str, np.ndarray]], bands, metadata: dict | None = None):
    """Write labelled panels (label, H × W × bands linear values) to ``path`` (module doc)."""
    path = check_output(path)
    if path.suffix.lower() != ".png":
        return write_image(path, side_by_side([v for _, v in panels]), bands,
                           metadata=dict(metadata or {}, panels=[label for label, _ in panels]))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from brdfkit.render.image import linear_srgb

    h, w = panels[0][1].shape[:2]
    panel = 2.4  # inches of image height
    fig, axes = plt.subplots(1, len(panels), figsize=(panel * len(panels) * w / h, panel + 0.4),
                             squeeze=False, dpi=max(100, int(h / panel)))
    for ax, (label, values) in zip(axes[0], panels, strict=True):
        ax.imshow(encode_srgb(np.clip(linear_srgb(values, bands), 0, 1)), interpolation="nearest")
        ax.set_title(label, fontsize=10)
        ax.set_axis_off()
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata={"Description": str(metadata or {})})
    plt.close(fig)
    with atomic_write(path) as f:
        f.write(buffer.getvalue())
    return path
