"""The fit store: one key of everything that changes a fit, one file name, JSON round trips."""

import hashlib
import json

import pytest
from fit_tables import noisy_table

import brdfkit.fitting.cache as cache_module
from brdfkit.fitting import fit
from brdfkit.fitting.cache import FitCache, fit_key, slug, table_hash
from brdfkit.models import make_model

DEFAULTS = {"global_optimizer": "crs2", "local_optimizer": "lbfgs", "cutoff_deg": 80.0,
            "spectral": "joint", "starts": 2, "global_samples": 8192, "global_evals": None,
            "local_evals": None, "linear": True}


def test_table_hash_is_the_sha256_of_the_bytes(tmp_path):
    path = tmp_path / "t.csv"
    path.write_bytes(b"theta_i,phi_i\n")
    assert table_hash(path) == hashlib.sha256(b"theta_i,phi_i\n").hexdigest()[:16]


def test_the_key_fills_in_fit_defaults_and_ignores_progress():
    key = fit_key("abc", "lambert", "ngan", 0)
    assert len(key) == 16 and int(key, 16) >= 0
    assert fit_key("abc", "lambert", "ngan", 0, {**DEFAULTS, "progress": True}) == key


@pytest.mark.parametrize("change", [
    {"digest": "abd"}, {"spec": "lambert+ward"}, {"loss": "l2"}, {"seed": 1},
    {"options": {"cutoff_deg": 60.0}}, {"options": {"global_optimizer": None}},
    {"options": {"local_optimizer": "neldermead"}}, {"options": {"global_evals": 100}},
    {"options": {"starts": 3}}, {"options": {"fixed": {"albedo": 0.5}}},
])
def test_every_setting_that_changes_a_fit_changes_the_key(change):
    args = {"digest": "abc", "spec": "lambert", "loss": "ngan", "seed": 0, "options": None}
    base = fit_key(*args.values())
    assert fit_key(*{**args, **change}.values()) != base


def test_another_brdfkit_version_changes_the_key(monkeypatch):
    before = fit_key("abc", "lambert", "ngan", 0)
    monkeypatch.setattr(cache_module, "__version__", "99.0")
    assert fit_key("abc", "lambert", "ngan", 0) != before


def test_store_round_trip(tmp_path):
    table = noisy_table(make_model("lambert", {"albedo": 0.4}), n=50)
    result = fit(make_model("lambert"), table, loss="l2", global_evals=30, local_evals=20)
    store = FitCache(tmp_path / "fits", "abc", {"global_evals": 30, "local_evals": 20})
    assert store.load("lambert", "l2", 0) is None and store.load_checks("lambert", "l2", 0) is None
    path = store.save(result, "lambert", "l2", 0)
    assert path.name == f"lambert__l2__s0__{store.key('lambert', 'l2', 0)}.json"
    assert json.loads(path.read_text()) == json.loads(json.dumps(result.to_dict()))
    assert store.load("lambert", "l2", 0).to_dict() == result.to_dict()
    assert store.load("lambert", "l2", 1) is None  # another seed: another entry
    assert FitCache(tmp_path / "fits", "abc").load("lambert", "l2", 0) is None  # other budgets
    store.save_checks({"energy": {"passed": True}}, "lambert", "l2", 0)
    assert store.load_checks("lambert", "l2", 0) == {"energy": {"passed": True}}
    path.write_text("{ truncated")
    assert store.load("lambert", "l2", 0) is None  # unreadable: fitted again


def test_slug():
    assert slug("lambert+cook-torrance") == "lambert+cook-torrance"
    assert slug("a b/c\\d") == "a_b_c_d"


def test_key_changes_with_the_fit_version(monkeypatch):
    """A fit whose results changed (FIT_VERSION) is not served from an older cache."""
    before = fit_key("abc", "lambert", "ngan", 0)
    monkeypatch.setattr(cache_module, "FIT_VERSION", cache_module.FIT_VERSION + 1)
    assert fit_key("abc", "lambert", "ngan", 0) != before
