"""Fixtures the fitting tests share: a Blinn-Phong table with 2 % noise, and its fit."""

import pytest
from fit_tables import BLINN_PHONG, noisy_table

from brdfkit.fitting import fit
from brdfkit.models import make_model


@pytest.fixture(scope="module")
def table():
    return noisy_table(make_model("blinn-phong", BLINN_PHONG), n=200, seed=5)


@pytest.fixture(scope="module")
def result(table):
    return fit(make_model("blinn-phong"), table, loss="relative", seed=2)
