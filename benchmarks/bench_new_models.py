"""Issue 14's models against a peer, quiet and with the other core busy.

    python benchmarks/bench_new_models.py [--skip-compare] [--out FILE]

1. ``model.eval`` of 10^5 pairs (RGB) of every model issue 14 added, median of 5 warm
   calls, each as a ratio to ``lambert+ggx`` (compiled) timed in the same run.
2. ``brdfkit compare`` from nothing (fresh output folder, no figures) on two shipped
   tables with six models, ``--workers 2`` against ``--workers 1`` in the same run.

Each part runs once on a quiet machine and once with a busy loop pinned to CPU 1
(``taskset``), so that the other core is busy. Writes benchmarks/results/new_models.json.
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

from common import cpu_name, directions, median_seconds, other_core_busy  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "new_models.json"
PEER = "lambert+ggx"
MODELS = ("low-smooth", "low-microfacet", "bagher-sgd", "he-torrance", "disney",
          "retro-beckmann", "retro-blinn")
TABLES = ("red_plastic.csv", "retro_gray_tape.csv")
SPECS = ("lambert+ggx", "lambert+low-microfacet", "lambert+retro-beckmann", "disney",
         "lafortune", "ward")


def eval_times() -> dict:
    from brdfkit.models import make_model

    wi, wo = directions(100_000)
    peer = median_seconds(lambda: make_model(PEER).eval(wi, wo), 5)
    out = {PEER: {"seconds": peer, "ratio": 1.0}}
    for name in MODELS:
        model = make_model(name)
        t = median_seconds(lambda m=model: m.eval(wi, wo), 5)
        out[name] = {"seconds": t, "ratio": t / peer}
    return out


def compare_time(workers: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([str(Path(sys.executable).parent / "brdfkit"), "compare",
                        *(str(ROOT / "measurements" / t) for t in TABLES), "--models", *SPECS,
                        "--workers", str(workers), "--no-figures", "--json", "--out", tmp],
                       check=True, capture_output=True)
        return time.perf_counter() - start


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--skip-compare", action="store_true")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    results = {"cpu": cpu_name(), "date": time.strftime("%Y-%m-%d %H:%M"),
               "peer": PEER, "compare": {"tables": TABLES, "specs": SPECS}}
    for label, busy in (("quiet", False), ("other core busy", True)):
        with other_core_busy(busy):
            results[label] = {"eval_1e5_pairs": eval_times()}
            if not args.skip_compare:
                one, two = compare_time(1), compare_time(2)
                results[label]["compare_seconds"] = {"workers 1": one, "workers 2": two,
                                                     "ratio 2/1": two / one}
        print(label, json.dumps(results[label], indent=1), flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1))
    print(f"{results['cpu']}: written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
