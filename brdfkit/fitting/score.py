"""Every loss and the RMSE of any BRDF (a model, a fit, a published fit) on a table,
the BRDF evaluated as the table measured it (``FitData.evaluate``: bin averages for a
binned table)."""

from __future__ import annotations

from brdfkit.fitting.data import DEFAULT_CUTOFF_DEG, FitData
from brdfkit.fitting.losses import LOSS_NAMES, get_loss, rmse


def losses_of(f, data: FitData) -> dict:
    """{loss name: value} of values ``f`` (n, nb) against ``data``."""
    return {name: get_loss(name, data.r, data.w_hat).value(f, data.r, data.cos_i, data.cos_o,
                                                             data.w_hat, data.channels)
            for name in LOSS_NAMES}


def score(brdf, table, cutoff_deg: float = DEFAULT_CUTOFF_DEG) -> dict:
    """{"losses": {...}, "rmse": [...], "samples": n} of ``brdf`` on ``table``'s samples."""
    data = FitData.from_table(table, cutoff_deg)
    f = data.evaluate(lambda wi, wo: brdf.eval(wi, wo, data.bands))
    return {"losses": losses_of(f, data), "rmse": rmse(f, data.r, data.w_hat).tolist(),
            "samples": data.n}
