"""An error the objective raises reaches the caller as itself, even through nlopt's CRS2,
which wraps what a Python objective raises in a SystemError (issue 17)."""

import nlopt
import numpy as np
import pytest

from brdfkit.errors import BRDFKitError
from brdfkit.fitting.driver import _nlopt


@pytest.mark.parametrize("algorithm", [nlopt.GN_CRS2_LM, nlopt.LN_BOBYQA])
def test_objective_error_is_raised_as_itself(algorithm):
    def f(x, grad):
        raise BRDFKitError("the objective refused x")

    with pytest.raises(BRDFKitError, match="refused x"):
        _nlopt(algorithm, f, np.array([0.5, 0.5]), np.zeros(2), np.ones(2), 50, 0, 1e-9)
