"""The thread policy under load: a compiled eval while another process holds one core.

    python benchmarks/bench_threads.py [--n 1000000] [--repeat 21] [--rounds 3] [--out FILE]

``ggx`` eval of 10^6 pairs (RGB, float32 and float64 directions) in four settings, each
in its own process (numba reads its thread settings once):

- ``1 thread``: ``NUMBA_NUM_THREADS=1``, the reference (it runs the kernels' serial
  copies, :mod:`brdfkit.parallel`);
- ``2 threads, spinning``: ``OMP_WAIT_POLICY=ACTIVE``, OpenMP's spin-wait (what
  brdfkit ran before its thread policy set the wait policy);
- ``2 threads, sleeping``: brdfkit's policy (:data:`brdfkit.parallel.THREAD_ENVIRONMENT`);
- ``2 threads, workqueue``: numba's own thread pool instead of OpenMP, for comparison.

Each setting runs quiet and with a busy loop pinned to CPU 1 (``taskset``). A process
times ``--repeat`` calls after one warm-up; ``--rounds`` processes per setting alternate
with the others, so that slow phases of a shared machine fall on every setting alike.
Reported: the median and the worst call over all rounds, and the ratio of each median to
the 1-thread median in the same condition (the issue's target: <= 1.5 with the other core
busy). Writes benchmarks/results/threads.json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import cpu_name, other_core_busy  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "threads.json"
SETTINGS = {
    "1 thread": {"NUMBA_NUM_THREADS": "1"},
    "2 threads, spinning": {"OMP_WAIT_POLICY": "ACTIVE", "KMP_BLOCKTIME": "200"},
    "2 threads, sleeping": {},
    "2 threads, workqueue": {"NUMBA_THREADING_LAYER": "workqueue"},
}
CHILD = """
import json, sys, time
import numpy as np
sys.path.insert(0, {bench!r})
from common import directions
from brdfkit import make_model
model = make_model("ggx")
out = {{}}
for precision in ("float32", "float64"):
    wi, wo = (w.astype(precision) for w in directions({n}))
    model.eval(wi, wo)
    times = []
    for _ in range({repeat}):
        start = time.perf_counter()
        model.eval(wi, wo)
        times.append(time.perf_counter() - start)
    out[precision] = times
import numba
try:
    out["layer"] = numba.threading_layer()
except ValueError:  # one thread: the serial copies ran, no thread pool started
    out["layer"] = "none"
print(json.dumps(out))
"""


def run_setting(env_extra: dict, n: int, repeat: int) -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_NUM_THREADS", "OMP_WAIT_POLICY", "KMP_BLOCKTIME",
                        "NUMBA_THREADING_LAYER")}
    env.update(env_extra)
    code = CHILD.format(bench=str(ROOT / "benchmarks"), n=n, repeat=repeat)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=21)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)

    results = {"cpu": f"{cpu_name()}, {os.cpu_count()} cores", "pairs": args.n,
               "date": time.strftime("%Y-%m-%d %H:%M:%S"), "conditions": {}}
    for condition, busy in (("quiet", False), ("other core busy", True)):
        times = {name: {"float32": [], "float64": []} for name in SETTINGS}
        with other_core_busy(busy):
            for _ in range(args.rounds):
                for name, env in SETTINGS.items():
                    got = run_setting(env, args.n, args.repeat)
                    for precision in ("float32", "float64"):
                        times[name][precision] += got[precision]
                    times[name]["layer"] = got["layer"]
        rows = {}
        for name in SETTINGS:
            rows[name] = {"layer": times[name]["layer"]}
            for precision in ("float32", "float64"):
                t = sorted(times[name][precision])
                ref = sorted(times["1 thread"][precision])
                rows[name][precision] = {
                    "median_ms": 1e3 * t[len(t) // 2], "worst_ms": 1e3 * t[-1],
                    "ratio_to_1_thread": t[len(t) // 2] / ref[len(ref) // 2]}
        results["conditions"][condition] = rows
        print(f"\n{condition} ({results['cpu']}; ggx, {args.n} pairs, RGB)")
        print("| setting | float32 ms (worst) | × 1 thread | float64 ms (worst) | × 1 thread |")
        print("|---|---:|---:|---:|---:|")
        for name, row in rows.items():
            a, b = row["float32"], row["float64"]
            print(f"| {name} | {a['median_ms']:.1f} ({a['worst_ms']:.1f}) | "
                  f"{a['ratio_to_1_thread']:.2f} | {b['median_ms']:.1f} ({b['worst_ms']:.1f}) | "
                  f"{b['ratio_to_1_thread']:.2f} |", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1))
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
