"""One key for every stored fit: fit-batch and compare find each other's fits in one store,
and either fits again when the seed, the table's content (its values or its bands) or any
fit() option changes."""

import functools
import inspect

import pytest
from fit_tables import noisy_table

import brdfkit.fitting.batch as batch
import brdfkit.fitting.driver as driver
import brdfkit.reports.compare as compare_module
import brdfkit.reports.run as report_run
from brdfkit.fitting.batch import fit_pair, run_batch
from brdfkit.fitting.cache import NOT_IN_KEY, fit_key
from brdfkit.measured import write_table
from brdfkit.models import make_model
from brdfkit.reports import run_compare

BUDGET = {"global_evals": 40, "local_evals": 30}


def _write(path, albedo="0.3,0.4,0.5", bands="rgb"):
    write_table(noisy_table(make_model("lambert", {"albedo": albedo}), n=60, seed=1,
                            bands=bands), path)
    return path


@pytest.fixture
def calls(monkeypatch):
    """The fits made, by fit-batch (its pairs run in this process) and by compare (without
    its checks of the fitted models and the published fits it scores: seconds each, and not
    what these tests are about)."""
    made = []

    def counting(real):
        @functools.wraps(real)  # fit-batch reads fit's signature (its known options)
        def fit(model, table, **k):
            made.append((model.spec, k["seed"]))
            return real(model, table, **k)
        return fit

    def in_process(pending, options, workers, scheduler, progress):
        for t, s in pending:
            yield (t, s), fit_pair(t, s, options)

    monkeypatch.setattr(driver, "fit", counting(driver.fit))
    monkeypatch.setattr(compare_module, "fit", counting(compare_module.fit))
    monkeypatch.setattr(batch, "_execute", in_process)
    monkeypatch.setattr(compare_module, "verdicts", lambda model, seed: {})  # not tested here
    monkeypatch.setattr(report_run, "published_fits", lambda name: {})
    return made


def _compare(table, out, seed, **fit_options):
    report = run_compare([table], out, ["lambert"], seed=seed, progress=False, figures=False,
                         fit_options={**BUDGET, **fit_options})["reports"][0]
    return report["fits"]["ngan"]["lambert"]


def _batch(table, out, seed, **fit_options):
    return run_batch([table], ["lambert"], out,
                     options={"loss": "ngan", "seed": seed, **BUDGET, **fit_options})


def test_fit_batch_and_compare_share_one_store(tmp_path, calls):
    table = _write(tmp_path / "t.csv")
    out = tmp_path / "store"
    assert _batch(table, out, 3)["fitted"] == 1 and calls == [("lambert", 3)]
    record = _compare(table, out, 3)
    assert record["cached"] and calls == [("lambert", 3)]  # compare took fit-batch's fit
    assert not _compare(table, out, 4)["cached"] and calls[-1] == ("lambert", 4)
    counts = _batch(table, out, 4)  # and fit-batch takes compare's
    assert counts["skipped"] == 1 and counts["fitted"] == 0 and len(calls) == 2
    # the cutoff and optimizer fit-batch's command line always passes are fit's defaults
    counts = _batch(table, out, 4, cutoff_deg=80.0, global_optimizer="crs2",
                    local_optimizer="lbfgs")
    assert counts["skipped"] == 1 and len(calls) == 2


def test_compare_refits_what_changed(tmp_path, calls):
    table = _write(tmp_path / "t.csv")
    out = tmp_path / "report"
    steps = [
        ("first", {}, 3, True),
        ("same again", {}, 3, False),
        ("another seed", {}, 4, True),
        ("the seed before", {}, 3, False),
        ("another cutoff", {"cutoff_deg": 60.0}, 3, True),
        ("another optimizer", {"local_optimizer": "neldermead"}, 3, True),
        ("a fixed value", {"fix": {"albedo": "0.5"}}, 3, True),
        ("a bound", {"bounds": {"albedo": (0.1, 0.9)}}, 3, True),
    ]
    for what, options, seed, refit in steps:
        before = len(calls)
        record = _compare(table, out, seed, **options)
        assert (len(calls) - before == 1) is refit and record["cached"] is not refit, what
    _write(table, albedo="0.6,0.5,0.4")  # same path, other values
    before = len(calls)
    assert not _compare(table, out, 3)["cached"] and len(calls) == before + 1
    _write(table, albedo="0.6,0.5,0.4", bands="450:650:100")  # same values, other bands
    assert not _compare(table, out, 3)["cached"] and len(calls) == before + 2


def test_fit_batch_refits_after_a_change_of_bands_fixes_or_bounds(tmp_path, calls):
    table = _write(tmp_path / "t.csv")
    out = tmp_path / "batch"
    assert _batch(table, out, 0)["fitted"] == 1
    assert _batch(table, out, 0)["skipped"] == 1
    assert _batch(table, out, 0, fix={"albedo": "0.5"})["fitted"] == 1
    assert _batch(table, out, 0, bounds={"albedo": (0.1, 0.9)})["fitted"] == 1
    _write(table, bands="450:650:100")
    assert _batch(table, out, 0)["fitted"] == 1
    assert len(calls) == 4


def _other_value(default):
    """A value of an option other than its default, by the default's type."""
    if default is None:
        return 1
    if isinstance(default, bool):
        return not default
    if isinstance(default, int | float):
        return default / 2 + 1
    if isinstance(default, str):
        return default + "x"
    return ("x",)


@pytest.mark.parametrize("name, parameter", [
    (n, p) for n, p in list(inspect.signature(driver.fit).parameters.items())[2:]
    if n not in ("loss", "seed")])
def test_every_fit_option_is_in_the_key(name, parameter):
    """Every keyword of fit() (fixes, ties, bounds, cutoff, optimizers, budgets, spectral
    mode, holdout, ...) changes the key when it differs from its default; only those of
    NOT_IN_KEY (progress) do not, and the default given explicitly is the same key."""
    base = fit_key("abc", "lambert", "ngan", 0)
    other = fit_key("abc", "lambert", "ngan", 0, {name: _other_value(parameter.default)})
    assert (other == base) is (name in NOT_IN_KEY)
    assert fit_key("abc", "lambert", "ngan", 0, {name: parameter.default}) == base
