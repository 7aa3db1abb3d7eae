"""fit-batch: a real dask.distributed LocalCluster, the local process pool, kill and rerun."""

import json
import sqlite3
from pathlib import Path

import pytest
from fit_tables import noisy_table

from brdfkit.cli import main
from brdfkit.errors import BRDFKitError
from brdfkit.fitting.batch import SCHEMA, run_batch
from brdfkit.measured import write_table
from brdfkit.models import make_model

OPTIONS = {"loss": "l2", "global_evals": 60, "local_evals": 40}


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    d = tmp_path_factory.mktemp("tables")
    paths = []
    for i, albedo in enumerate(("0.2,0.3,0.4", "0.5,0.5,0.1")):
        p = d / f"t{i}.csv"
        write_table(noisy_table(make_model("blinn-phong", {"kd": albedo}), n=100, seed=i), p)
        paths.append(p)
    return paths


def _rows(out):
    with sqlite3.connect(out / "results.sqlite") as db:
        return {(t, m): (s, fin) for t, m, s, fin in
                db.execute("SELECT table_path, model, status, finished FROM fits")}


def test_dask_local_cluster_kill_and_rerun(tables, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    specs = ["lambert", "blinn-phong"]
    out = tmp_path / "batch"
    seen = []

    def stop_after_one(row):
        seen.append(row)
        raise KeyboardInterrupt  # as if the batch were killed after its first result

    with distributed.LocalCluster(processes=False, n_workers=1, threads_per_worker=2,
                                  dashboard_address=None) as cluster:
        with pytest.raises(KeyboardInterrupt):
            run_batch(tables, specs, out, scheduler=cluster, options=OPTIONS,
                      on_result=stop_after_one)
        first = _rows(out)
        assert len(first) == 1 and next(iter(first.values()))[0] == "done"
        assert (out / next(iter(json.loads((out / "results.json").read_text())))["fit_file"]
                ).exists()
        counts = run_batch(tables, specs, out, scheduler=cluster, options=OPTIONS)
    assert counts["pairs"] == 4 and counts["skipped"] == 1 and counts["fitted"] == 3
    rows = _rows(out)
    assert len(rows) == 4 and all(s == "done" for s, _ in rows.values())
    key = next(iter(first))
    assert rows[key] == first[key]  # the finished pair was not redone (same timestamp)


def test_process_pool_and_cli(tables, tmp_path, capsys):
    out = tmp_path / "pool"
    assert main(["fit-batch", str(tables[0]), "--model", "lambert", "--loss", "l2",
                 "--workers", "1", "--out", str(out), "--json"]) == 0
    counts = json.loads(capsys.readouterr().out)
    assert counts["fitted"] == 1 and counts["skipped"] == 0
    csv_text = (out / "results.csv").read_text().splitlines()
    assert csv_text[0].startswith("table_path,model,loss,status") and len(csv_text) == 2
    # a rerun does nothing new
    assert main(["fit-batch", str(tables[0]), "--model", "lambert", "--loss", "l2",
                 "--out", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["skipped"] == 1


def test_batch_bad_input(tables, tmp_path):
    with pytest.raises(BRDFKitError, match="cannot parse model spec"):
        run_batch(tables, ["lambert+"], tmp_path)
    with pytest.raises(BRDFKitError, match="no such table file"):
        run_batch([tmp_path / "missing.csv"], ["lambert"], tmp_path)


def _fit_in_process(calls):
    """An in-process stand-in for the worker pool that records what it was asked to fit."""
    from brdfkit.fitting import fit
    from brdfkit.measured import read_table

    def execute(pending, options, workers, scheduler, progress):
        for t, s in pending:
            calls.append((s, options.get("seed", 0), options.get("cutoff_deg")))
            yield (t, s), {"fit": fit(make_model(s), read_table(t), **options).to_dict()}

    return execute


def test_rerun_refits_what_changed(tables, tmp_path, monkeypatch):
    """Same seed, cutoff and table: skipped. Another seed, cutoff or optimizer, or the table's
    bytes changed: fitted again. Back to settings fitted before: taken from the fit store."""
    import brdfkit.fitting.batch as batch
    from brdfkit.fitting.cache import FitCache, table_hash

    calls = []
    monkeypatch.setattr(batch, "_execute", _fit_in_process(calls))
    table = tmp_path / "t.csv"
    table.write_bytes(tables[0].read_bytes())
    out = tmp_path / "batch"

    def run(**changes):
        calls.clear()
        counts = run_batch([table], ["lambert"], out, options={**OPTIONS, **changes})
        return counts["fitted"], counts["skipped"], list(calls)

    assert run() == (1, 0, [("lambert", 0, None)])
    assert run() == (0, 1, [])
    assert run(seed=1) == (1, 0, [("lambert", 1, None)])
    assert run(seed=1) == (0, 1, [])
    assert run(cutoff_deg=60.0) == (1, 0, [("lambert", 0, 60.0)])
    assert run(local_optimizer="neldermead")[0] == 1
    assert run(cutoff_deg=80.0) == (0, 1, [])  # fit's default cutoff: the first fit, stored
    with sqlite3.connect(out / "results.sqlite") as db:
        (key, fit_file), = db.execute("SELECT key, fit_file FROM fits")
    store = FitCache(out / "fits", table_hash(table), {"global_evals": 60, "local_evals": 40})
    assert key == store.key("lambert", "l2", 0) and (out / fit_file) == store.path(
        "lambert", "l2", 0)
    write_table(noisy_table(make_model("lambert", {"albedo": 0.7}), n=100, seed=5), table)
    assert run() == (1, 0, [("lambert", 0, None)])  # same path, other content
    assert len(list((out / "fits").glob("lambert__l2__s*__*.json"))) == 5


def test_a_database_without_keys_is_refitted_once(tables, tmp_path, monkeypatch):
    import brdfkit.fitting.batch as batch

    calls = []
    monkeypatch.setattr(batch, "_execute", _fit_in_process(calls))
    out = tmp_path / "old"
    out.mkdir()
    with sqlite3.connect(out / "results.sqlite") as db:  # the schema before keys
        db.execute("""CREATE TABLE fits (table_path TEXT, model TEXT, loss TEXT, status TEXT,
            loss_value REAL, rmse TEXT, nfev INTEGER, time_s REAL, fit_file TEXT, error TEXT,
            finished TEXT, PRIMARY KEY (table_path, model, loss))""")
        db.execute("INSERT INTO fits VALUES (?, 'lambert', 'l2', 'done', 1.0, '[1]', 1, 1.0, "
                   "'fits/old.json', NULL, '2020-01-01T00:00:00')", (str(tables[0].resolve()),))
    db.close()
    counts = run_batch([tables[0]], ["lambert"], out, options=OPTIONS)
    assert counts["fitted"] == 1 and counts["skipped"] == 0 and len(calls) == 1
    rows = json.loads((out / "results.json").read_text())
    assert len(rows) == 1 and rows[0]["key"] and rows[0]["finished"] != "2020-01-01T00:00:00"
    assert run_batch([tables[0]], ["lambert"], out, options=OPTIONS)["skipped"] == 1


def _no_work(*a, **k):
    raise AssertionError("a fit started although an option was bad")


@pytest.mark.parametrize("options, message", [
    ({"loss": "bogus"}, "unknown loss 'bogus'"),
    ({"global_optimizer": "foo"}, "unknown global optimizer 'foo'"),
    ({"local_optimizer": "bar"}, "unknown local optimizer 'bar'"),
    ({"cutoff_deg": -5.0}, r"--cutoff must be in \(0, 90\]"),
    ({"cutoff_deg": float("nan")}, r"--cutoff must be in \(0, 90\]"),
    ({"cutoff_deg": 95.0}, r"--cutoff must be in \(0, 90\]"),
    ({"seed": -1}, "--seed must be an integer"),
    ({"seed": 1.5}, "--seed must be an integer"),
    ({"global_evals": 0}, "global_evals must be a positive integer"),
    ({"starts": 0}, "starts must be a positive integer"),
    ({"holdout": 1.0}, r"holdout fraction must be in \[0, 1\)"),
    ({"spectral": "both"}, "spectral must be joint or per-channel"),
    ({"cutoff": 60.0}, "unknown fit option 'cutoff'"),
    ({"fix": {"bogus": "1"}}, "--fix bogus: no model of the batch"),
    ({"ties": {"kd": "nonsense"}}, "unknown parameter 'nonsense'"),
    ({"fix": {"albedo": "7"}}, "outside its bounds"),
    ({"material": "Au"}, "--material Au: no model of the batch"),
])
def test_every_option_is_checked_before_any_work(tables, tmp_path, monkeypatch, options,
                                                 message):
    import brdfkit.fitting.batch as batch

    monkeypatch.setattr(batch, "_execute", _no_work)
    out = tmp_path / "never"
    with pytest.raises(BRDFKitError, match=message):
        run_batch(tables[:1], ["lambert", "blinn-phong"], out, options=options)
    assert not out.exists()  # nothing written either


@pytest.mark.parametrize("argv", [["--loss", "bogus"], ["--optimizer", "foo+lbfgs"],
                                  ["--optimizer", "crs2+bar"], ["--cutoff", "-5"],
                                  ["--seed", "-1"], ["--fix", "nope=1"]])
def test_cli_bad_options_exit_2_with_one_line(tables, tmp_path, capsys, monkeypatch, argv):
    import brdfkit.fitting.batch as batch

    monkeypatch.setattr(batch, "_execute", _no_work)
    out = tmp_path / "never"
    assert main(["fit-batch", str(tables[0]), "--model", "lambert", *argv, "--out",
                 str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("brdfkit: error: ") and err.count("\n") == 1
    assert not out.exists()


def _pairs_in_process(pending, options, workers, scheduler, progress):
    """The pool's work, in this process: fit_pair on each pair."""
    from brdfkit.fitting.batch import fit_pair

    for t, s in pending:
        yield (t, s), fit_pair(t, s, options)


def test_a_bad_table_fails_its_pairs_and_the_cli_exits_1(tables, tmp_path, capsys,
                                                         monkeypatch):
    """A table that cannot be decoded is recorded as failed pairs, the other table is
    fitted, and the command exits 1 with a summary line on stderr."""
    import brdfkit.fitting.batch as batch

    monkeypatch.setattr(batch, "_execute", _pairs_in_process)
    bad = tmp_path / "bad.csv"
    bad.write_bytes(b"theta_i,phi_i,theta_o,phi_o,r\n\xff\xfe\x00\x81,1,2,3,4\n")
    out = tmp_path / "batch"
    argv = ["fit-batch", str(tables[0]), str(bad), "--model", "lambert", "--loss", "l2",
            "--out", str(out)]
    assert main(argv) == 1
    cap = capsys.readouterr()
    assert cap.err == f"brdfkit: 1 of 2 pairs failed; their errors are in {out / 'results.csv'}\n"
    rows = {Path(r["table_path"]).name: r for r in
            json.loads((out / "results.json").read_text())}
    assert rows["t0.csv"]["status"] == "done" and rows["bad.csv"]["status"] == "error"
    assert rows["bad.csv"]["error"]
    assert main(argv) == 1  # a rerun tries the failed pair again, and skips the done one
    assert "1 already done, 1 failed" in capsys.readouterr().out


def test_each_model_takes_the_fixes_that_name_its_parameters(tables, tmp_path, monkeypatch):
    """As in compare: --fix n=… concerns blinn-phong only; lambert is fitted without it."""
    import brdfkit.fitting.batch as batch

    monkeypatch.setattr(batch, "_execute", _pairs_in_process)
    out = tmp_path / "batch"
    counts = run_batch(tables[:1], ["lambert", "blinn-phong"], out,
                       options={**OPTIONS, "fix": {"n": "25"}})
    assert counts["fitted"] == 2 and counts["failed"] == 0
    rows = {r["model"]: r for r in json.loads((out / "results.json").read_text())}
    fitted = json.loads((out / rows["blinn-phong"]["fit_file"]).read_text())["parameters"]
    assert fitted["n"]["value"] == 25.0 and fitted["n"]["vary"] is False


@pytest.mark.parametrize("damage", ["random bytes", "damaged pages", "foreign table"])
def test_a_corrupt_database_is_one_clear_error(tables, tmp_path, capsys, damage):
    out = tmp_path / "batch"
    out.mkdir()
    db_path = out / "results.sqlite"
    if damage == "random bytes":
        db_path.write_bytes(bytes(range(256)) * 20)
    elif damage == "foreign table":
        with sqlite3.connect(db_path) as db:
            db.execute("CREATE TABLE fits (a, b)")
        db.close()
    else:
        with sqlite3.connect(db_path) as db:
            db.execute(SCHEMA)
            db.executemany("INSERT INTO fits (table_path, model, loss, status) VALUES "
                           "(?, 'm', 'ngan', 'done')", [(f"/t{i}" * 30,) for i in range(2000)])
        db.close()
        data = bytearray(db_path.read_bytes())
        data[len(data) // 3: 2 * len(data) // 3] = b"\x5a" * (len(data) // 3)
        db_path.write_bytes(bytes(data))
    before = db_path.read_bytes()
    with pytest.raises(BRDFKitError, match="results.sqlite: not (a readable )?fit-batch'?s? "
                                           "database"):
        run_batch(tables[:1], ["lambert"], out, options=OPTIONS)
    assert main(["fit-batch", str(tables[0]), "--model", "lambert", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("brdfkit: error: ") and err.count("\n") == 1
    assert db_path.read_bytes() == before  # the user's file is left as it was
