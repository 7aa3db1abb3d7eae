"""Eval throughput of every registered model: 10^6 direction pairs, RGB and
81 wavelengths (380:780:5).

    python benchmarks/bench_eval.py [--n 1000000] [--repeat 7] [--models a,b] [--busy]

Directions are uniform on the upper hemisphere (seeded), so every pair is
evaluated and none is masked. Each time is the median of ``--repeat`` calls (on
RGB and on 81 bands) of ``model.eval(wi, wo, bands)`` with the model's default
parameters, after one untimed call (which also compiles or loads a model's numba
kernel, and resolves spectral parameters: ``Spectrum.on`` caches). Peak
memory is the largest traced allocation above the inputs during one further
call (tracemalloc, which numpy reports its buffers to), the output included.
Two reference rows give the floor a model pays: the direction check
(``as_directions``; the compiled kernels fold it into their own pass) and writing an
output array of that shape once. On RGB, ggx is timed again just before each model
(``ggx_seconds_beside``): the "× ggx" column is the ratio to that, so that a shared
machine's load, which changes from one model's row to the next, cancels.
``--busy``: a busy loop in another process holds one core for the whole run (the shared
machine's case). Prints a Markdown table; writes benchmarks/results/eval.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
from common import cpu_name, directions, timings

import brdfkit
from brdfkit.brdf import as_directions
from brdfkit.spectral import Bands

BANDS = {"rgb": Bands.rgb(), "81": Bands.parse("380:780:5")}
RESULTS = Path(__file__).parent / "results" / "eval.json"


def peak_bytes(func) -> int:
    tracemalloc.start()
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    out = func()
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    del out
    return int(peak)


def measure(name: str, func, n: int, repeat: int) -> dict:
    times = timings(func, repeat)
    t = float(np.median(times))
    return {"name": name, "seconds": t, "min_seconds": min(times), "pairs_per_second": n / t,
            "peak_bytes": peak_bytes(func)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="direction pairs")
    ap.add_argument("--repeat", type=int, default=7, help="timed calls per row (median)")
    ap.add_argument("--models", default="", help="comma-separated registry names (default all)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--busy", action="store_true",
                    help="hold one core with a busy loop in another process meanwhile")
    args = ap.parse_args(argv)
    spinner = (subprocess.Popen([sys.executable, "-c", "while True: pass"]) if args.busy
               else None)
    try:
        return run(args)
    finally:
        if spinner is not None:
            spinner.kill()


def run(args) -> int:

    wi, wo = directions(args.n)
    ggx = brdfkit.make_model("ggx")
    ggx.eval(wi, wo)  # compiled or loaded before the first row
    names = args.models.split(",") if args.models else brdfkit.model_names()
    rows = []
    for label, bands in BANDS.items():
        repeat = args.repeat
        rows.append({"bands": label, **measure("(as_directions)", lambda: as_directions(wi, wo),
                                               args.n, repeat)})
        shape = (args.n, len(bands))
        rows.append({"bands": label, **measure("(write output once)",
                                               lambda s=shape: np.full(s, 0.5), args.n, repeat)})
        for name in names:
            model = brdfkit.make_model(name)
            beside = {}
            if label == "rgb":
                beside["ggx_seconds_beside"] = float(np.median(timings(
                    lambda b=bands: ggx.eval(wi, wo, b), repeat)))
            rows.append({"bands": label, **measure(
                name, lambda m=model, b=bands: m.eval(wi, wo, b), args.n, repeat), **beside})

    rgb = {r["name"]: r["seconds"] for r in rows if r["bands"] == "rgb"}
    print("| model | RGB ms | × ggx | 81 bands ms | 81 / RGB | RGB peak MiB | 81 peak MiB |"
          "\n|---|---:|---:|---:|---:|---:|---:|")
    for r in (r for r in rows if r["bands"] == "81"):
        r_rgb = next(x for x in rows if x["bands"] == "rgb" and x["name"] == r["name"])
        times_ggx = (f"{r_rgb['seconds'] / r_rgb['ggx_seconds_beside']:.2f}"
                     if "ggx_seconds_beside" in r_rgb else "")
        print(f"| {r['name']} | {rgb[r['name']] * 1e3:.1f} | {times_ggx} | "
              f"{r['seconds'] * 1e3:.1f} | {r['seconds'] / rgb[r['name']]:.1f} | "
              f"{r_rgb['peak_bytes'] / 2**20:.0f} | {r['peak_bytes'] / 2**20:.0f} |")

    load = os.getloadavg()
    print(f"\n{args.n} pairs, median of {args.repeat} calls; {cpu_name()}, load average "
          f"during the run {load[0]:.1f} on {os.cpu_count()} CPUs"
          + ("; a busy loop held one core" if args.busy else ""))
    meta = {"pairs": args.n, "repeat": args.repeat, "numpy": np.__version__,
            "numba": getattr(sys.modules.get("numba"), "__version__", None),
            "brdfkit": brdfkit.__version__, "python": platform.python_version(),
            "machine": platform.machine(), "cpus": os.cpu_count(),
            "load_average": load, "other_core_busy": args.busy, "cpu": cpu_name(),
            "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    tmp.replace(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
