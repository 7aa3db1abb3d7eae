"""``import brdfkit`` is enough, and fast (issue 18): the public names and subpackages load
on first use; ``fit`` takes spec strings and table paths."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import brdfkit

ROOT = Path(__file__).parents[1]


def test_import_loads_nothing_heavy():
    code = ("import sys, brdfkit; heavy = [m for m in ('numpy', 'scipy', 'numba', "
            "'brdfkit.models', 'matplotlib') if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


@pytest.mark.parametrize("name", ["checks", "fitting", "measured", "plots", "render"])
def test_subpackages_without_their_own_import(name):
    code = f"import brdfkit; print(brdfkit.{name}.__name__)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == f"brdfkit.{name}"


def test_public_names_and_unknown_attribute():
    assert brdfkit.make_model("lambert").name == "lambert"
    assert "make_model" in dir(brdfkit) and "render" in dir(brdfkit)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        brdfkit.nope  # noqa: B018


def test_fit_takes_a_spec_string_and_a_table_path():
    path = ROOT / "measurements" / "red_plastic.csv"
    result = brdfkit.fit("lambert", str(path), global_optimizer=None, starts=1,
                         local_evals=40)
    table = brdfkit.read_table(path)
    same = brdfkit.fit(brdfkit.make_model("lambert"), table, global_optimizer=None,
                       starts=1, local_evals=40)
    assert result.model_spec == "lambert"
    np.testing.assert_allclose(result.loss_value, same.loss_value, rtol=1e-9)
    with pytest.raises(brdfkit.BRDFKitError, match="model spec string"):
        brdfkit.fit(3, table)


@pytest.mark.parametrize("first", ["", "import numba; "], ids=["brdfkit first", "numba first"])
def test_numba_cache_goes_to_the_user_cache(tmp_path, first):
    """Compiled kernels are cached under brdfkit's cache directory (BRDFKIT_CACHE_DIR
    here), not in the installed package's __pycache__, also where the user's program
    imported numba before brdfkit compiled anything."""
    import os

    package = Path(brdfkit.__file__).parent
    before = set(package.rglob("*.nbi"))
    code = (first + "import numpy as np; from brdfkit.models import make_model; "
            "make_model('lambert').eval(np.array([[0, 0, 1.0]]), np.array([[0, 0, 1.0]]))")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["BRDFKIT_CACHE_DIR"] = str(tmp_path)
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=300)
    assert list((tmp_path / "numba").rglob("*.nbi"))
    assert set(package.rglob("*.nbi")) == before
