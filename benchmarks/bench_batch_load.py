"""fit-batch under kills: nothing lost, nothing done twice, no process left behind.

    python benchmarks/bench_batch_load.py [--tables 100] [--kills 5] [--seed 0]
                                          [--skip-local] [--skip-dask] [--out FILE]

100 small synthetic tables (a Blinn-Phong with random kd, ks and exponent, 16000
direction pairs, 2 % noise, written with brdfkit's CSV writer) × 3 models (phong,
blinn-phong, ward; each fit about 0.5 s) = 300 pairs.

Local: ``brdfkit fit-batch ... --workers 2`` is killed 5 times, each after a random
3-15 s (SIGKILL, SIGTERM or SIGINT, drawn at random), and started again each time, then
run to its end and once more (everything already done). After each kill the batch's
processes (workers, reaper, resource tracker) are counted 5 s later: orphans.

Dask: a separately started ``dask scheduler`` and two ``dask worker`` processes (each
under its nanny, one thread) over tcp on 127.0.0.1; ``fit-batch --scheduler`` runs the
same 300 pairs; one ``dask worker`` (the nanny) is SIGKILLed when a random 20-60 % of
the pairs are done; the batch finishes on the other.

Both check the database at the end: exactly 300 rows, all ``done``, one per pair
(none lost, none duplicated), results.json and fits/ agree, and every row written
before a kill is unchanged at the end (no finished fit redone). Writes
benchmarks/results/batch_load.json.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import cpu_name, write_results  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "batch_load.json"
MODELS = ("phong", "blinn-phong", "ward")
SIGNALS = ("SIGKILL", "SIGTERM", "SIGINT")
SAMPLES = 16000
"""Direction pairs per table: a fit of about 0.5 s on one core."""
BIN = Path(sys.executable).parent


def make_tables(directory: Path, count: int, seed: int) -> list[Path]:
    """``count`` Blinn-Phong tables with random parameters (CSV)."""
    from brdfkit.geometry.quadrature import cosine_hemisphere
    from brdfkit.measured import MeasuredBRDF, write_table
    from brdfkit.models import make_model
    from brdfkit.spectral.bands import Bands

    rng = np.random.default_rng(seed)
    paths = []
    for i in range(count):
        wi, _ = cosine_hemisphere(rng.uniform(size=(SAMPLES, 2)))
        wo, _ = cosine_hemisphere(rng.uniform(size=(SAMPLES, 2)))
        kd = ",".join(f"{v:.3f}" for v in rng.uniform(0.05, 0.6, 3))
        model = make_model("blinn-phong", {"kd": kd, "ks": float(rng.uniform(0.05, 0.3)),
                                           "n": float(rng.uniform(5, 80))})
        f = model.eval(wi, wo, Bands.rgb())
        values = f * (1 + 0.02 * rng.standard_normal(f.shape))
        path = directory / f"table{i:03d}.csv"
        write_table(MeasuredBRDF.from_samples(wi, wo, values, Bands.rgb()), path)
        paths.append(path)
    return paths


def brdfkit_command() -> list[str]:
    script = BIN / "brdfkit"
    return [str(script)] if script.is_file() else [
        sys.executable, "-c", "import sys; from brdfkit.cli import main; sys.exit(main())"]


# processes (/proc) -----------------------------------------------------------
def _stat(pid):
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return fields[0], int(fields[1]), int(fields[19])


def descendants(pid) -> dict:
    """{pid: start time} of the live processes below ``pid``."""
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit() and (st := _stat(int(entry))) is not None and st[0] != "Z":
            parents.setdefault(st[1], []).append((int(entry), st[2]))
    found, todo = {}, [pid]
    while todo:
        for child, start in parents.get(todo.pop(), []):
            found[child] = start
            todo.append(child)
    return found


def alive(processes: dict) -> list:
    return [p for p, start in processes.items()
            if (st := _stat(p)) is not None and st[0] != "Z" and st[2] == start]


# the database ------------------------------------------------------------------
def rows(out: Path) -> dict:
    """{(table, model): (status, finished, time_s, key)} of the done rows; also the row
    count and the number of distinct pairs."""
    try:
        with sqlite3.connect(out / "results.sqlite") as db:
            got = list(db.execute("SELECT table_path, model, status, finished, time_s, key "
                                  "FROM fits"))
    except sqlite3.Error:
        return {}
    return {(t, m): (s, f, ts, k) for t, m, s, f, ts, k in got}


def verdict(out: Path, tables, snapshots: list[dict]) -> dict:
    """Counts at the end: results, lost, duplicated, redone."""
    with sqlite3.connect(out / "results.sqlite") as db:
        got = list(db.execute("SELECT table_path, model, status FROM fits"))
    expected = {(str(Path(t).resolve()), m) for t in tables for m in MODELS}
    pairs = [(t, m) for t, m, _ in got]
    done = {(t, m) for t, m, s in got if s == "done"}
    final = rows(out)
    redone = sum(1 for snap in snapshots for pair, row in snap.items()
                 if row[0] == "done" and final.get(pair) != row)
    exported = json.loads((out / "results.json").read_text())
    return {"expected": len(expected), "rows": len(got), "results_done": len(done),
            "lost": len(expected - done), "unexpected": len(set(pairs) - expected),
            "duplicated": len(pairs) - len(set(pairs)) + redone,
            "redone_after_kill": redone, "results_json": len(exported),
            "fit_files": len(list((out / "fits").glob("*.json")))}


# local -----------------------------------------------------------------------
def run_local(tables, work: Path, kills: int, rng) -> dict:
    out = work / "local"
    cmd = [*brdfkit_command(), "fit-batch", *map(str, tables), *sum(
        (["--model", m] for m in MODELS), []), "--workers", "2", "--out", str(out), "--json"]
    runs, snapshots, t_start = [], [], time.perf_counter()
    while len([r for r in runs if r["killed"]]) < kills:
        delay = float(rng.uniform(3, 15))
        sig = str(rng.choice(SIGNALS))
        before = len(rows(out))
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            proc.wait(delay)
            runs.append({"killed": False, "seconds": time.perf_counter() - t0,
                         "rc": proc.returncode})
            break  # it finished before the kill: the rest is the final run's
        except subprocess.TimeoutExpired:
            pass
        started = descendants(proc.pid)
        proc.send_signal(getattr(signal, sig))
        proc.wait()
        stopped = time.perf_counter()
        time.sleep(5)
        snap = rows(out)
        snapshots.append(snap)
        run = {"killed": True, "signal": sig, "after_s": delay, "rc": proc.returncode,
               "seconds": stopped - t0, "processes_at_kill": len(started),
               "orphans_after_5s": len(alive(started)), "rows_before": before,
               "rows_after": len(snap)}
        runs.append(run)
        print("local", json.dumps(run), flush=True)
    for final in ("to the end", "again"):
        t0 = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True)
        if not done.stdout.strip():
            raise SystemExit(f"fit-batch failed (exit {done.returncode}): {done.stderr}")
        counts = json.loads(done.stdout)
        runs.append({"killed": False, "final": final, "seconds": time.perf_counter() - t0,
                     "rc": done.returncode, "fitted": counts["fitted"],
                     "skipped": counts["skipped"], "failed": counts["failed"]})
        print("local", json.dumps(runs[-1]), flush=True)
    return {"runs": runs, "kills": sum(r["killed"] for r in runs),
            "orphans": sum(r.get("orphans_after_5s", 0) for r in runs),
            "wall_s": time.perf_counter() - t_start, **verdict(out, tables, snapshots)}


# dask ------------------------------------------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def dask_cluster(work: Path, workers: int = 2):
    """A ``dask scheduler`` on a free tcp port of 127.0.0.1 and ``workers`` ``dask worker``
    processes (each under its nanny, one thread), logs in ``work/dask-logs``; yields
    (address, {name: Popen}) once every worker is up, and ends them all on the way out."""
    from dask.distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = str(BIN / "dask")
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    logs = work / "dask-logs"
    logs.mkdir()
    procs = {"scheduler": subprocess.Popen(
        [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        stdout=subprocess.DEVNULL, stderr=open(logs / "scheduler.log", "w"), env=env)}
    try:
        for name in (f"w{i + 1}" for i in range(workers)):
            procs[name] = subprocess.Popen(
                [dask, "worker", address, "--name", name, "--nworkers", "1", "--nthreads", "1",
                 "--no-dashboard"], stdout=subprocess.DEVNULL,
                stderr=open(logs / f"{name}.log", "w"), env=env)
        with Client(address, timeout=60) as client:
            client.wait_for_workers(workers, timeout=120)
        yield address, procs
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.terminate()
        for p in procs.values():
            try:
                p.wait(30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def run_dask(tables, work: Path, rng) -> dict:
    with dask_cluster(work) as (address, procs):
        out = work / "dask"
        cmd = [*brdfkit_command(), "fit-batch", *map(str, tables), *sum(
            (["--model", m] for m in MODELS), []), "--scheduler", address, "--out", str(out),
            "--json"]
        fraction = float(rng.uniform(0.2, 0.6))
        victim = str(rng.choice(["w1", "w2"]))
        t0 = time.perf_counter()
        batch = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        target = int(fraction * len(tables) * len(MODELS))
        while batch.poll() is None and len(rows(out)) < target:
            time.sleep(0.2)
        killed_at = len(rows(out))
        nanny = procs[victim]
        below = descendants(nanny.pid)  # its worker process
        nanny.send_signal(signal.SIGKILL)
        nanny.wait()
        t_kill = time.perf_counter()
        snapshot = rows(out)
        time.sleep(5)
        worker_orphans = len(alive(below))
        stdout, stderr = batch.communicate()
        wall = time.perf_counter() - t0
        counts = json.loads(stdout)
        result = {"address": address, "killed_worker": victim, "killed_when_rows": killed_at,
                  "kill_after_s": t_kill - t0, "worker_processes_of_killed_nanny": len(below),
                  "their_orphans_after_5s": worker_orphans, "rc": batch.returncode,
                  "wall_s": wall, "fitted": counts["fitted"], "skipped": counts["skipped"],
                  "failed": counts["failed"], "stderr": stderr.strip()[-300:],
                  **verdict(out, tables, [snapshot])}
        t1 = time.perf_counter()
        again = subprocess.run(cmd, capture_output=True, text=True)
        result["rerun"] = {"seconds": time.perf_counter() - t1, "rc": again.returncode,
                           **{k: json.loads(again.stdout)[k]
                              for k in ("fitted", "skipped", "failed")}}
        print("dask", json.dumps(result), flush=True)
        return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tables", type=int, default=100)
    ap.add_argument("--kills", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--skip-local", action="store_true")
    ap.add_argument("--skip-dask", action="store_true")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    import brdfkit

    rng = np.random.default_rng(args.seed)
    results = {"cpu": cpu_name(), "cores": os.cpu_count(), "date": time.strftime(
        "%Y-%m-%d %H:%M:%S"), "brdfkit": brdfkit.__version__, "python": sys.version.split()[0],
        "tables": args.tables, "models": list(MODELS), "pairs": args.tables * len(MODELS),
        "seed": args.seed}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "tables").mkdir()
        tables = make_tables(work / "tables", args.tables, args.seed)
        if not args.skip_local:
            results["local"] = run_local(tables, work, args.kills, rng)
        if not args.skip_dask:
            import distributed

            results["dask_version"] = distributed.__version__
            results["dask"] = run_dask(tables, work, rng)
    write_results(args.out, results, lambda r: (
        f"{r['results_done']} of {r['expected']} results, lost {r['lost']}, "
        f"duplicated {r['duplicated']}, {r['wall_s']:.0f} s"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
