"""The default fit against its derivative-free peer, quiet and with the other core busy.

    python benchmarks/bench_fit_load.py [--material gold-metallic-paint] [--out FILE]

``lambert+cook-torrance`` (loss ngan, seed 0) on a MERL stand-in (1.46 M bins;
../shared/tools/merl_standin.py), fitted with the default ``crs2+lbfgs`` (exact
variable-projection gradient) and with ``crs2+bobyqa`` (the derivative-free local stage
of before), one after the other in the same run, each in a fresh process (its kernels
loaded from numba's disk cache). Once on a quiet machine, once with a busy loop pinned
to CPU 1. Writes benchmarks/results/fit_load.json.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import cpu_name, other_core_busy  # noqa: E402

SHARED = ROOT.parent / "shared"
OUT = ROOT / "benchmarks" / "results" / "fit_load.json"
CHILD = """
import json, sys, time
from brdfkit.fitting import fit
from brdfkit.measured import read_table
from brdfkit.models import make_model
table = read_table(sys.argv[1])
start = time.perf_counter()
r = fit(make_model("lambert+cook-torrance"), table, loss="ngan", seed=0,
        local_optimizer=sys.argv[2])
print(json.dumps({"seconds": time.perf_counter() - start, "loss": r.loss_value,
                  "nfev": r.nfev}))
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--material", default="gold-metallic-paint")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    if not (SHARED / "tools" / "merl_standin.py").is_file():
        print("needs ../shared (the MERL stand-in tool)")
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, str(SHARED / "tools" / "merl_standin.py"),
                        args.material, "--out", tmp], check=True, capture_output=True)
        table = str(Path(tmp) / f"{args.material}.binary")
        results = {"cpu": cpu_name(), "date": time.strftime("%Y-%m-%d %H:%M:%S"),
                   "model": "lambert+cook-torrance", "table": f"{args.material} stand-in"}
        for condition, busy in (("quiet", False), ("other core busy", True)):
            rows = {}
            with other_core_busy(busy):
                for local in ("lbfgs", "bobyqa"):
                    out = subprocess.run([sys.executable, "-c", CHILD, table, local],
                                         capture_output=True, text=True, check=True).stdout
                    rows[local] = json.loads(out.strip().splitlines()[-1])
            rows["ratio lbfgs/bobyqa"] = rows["lbfgs"]["seconds"] / rows["bobyqa"]["seconds"]
            results[condition] = rows
            print(condition, json.dumps(rows), flush=True)
    busy, quiet = results["other core busy"], results["quiet"]
    results["busy/quiet lbfgs"] = busy["lbfgs"]["seconds"] / quiet["lbfgs"]["seconds"]
    print(f"{results['cpu']}: busy/quiet (lbfgs) {results['busy/quiet lbfgs']:.2f}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1))
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
