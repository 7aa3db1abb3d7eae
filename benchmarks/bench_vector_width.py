"""Does the full AVX-512 vector width pay? 256-bit against 512-bit code for the same evals,
model by model, on one thread.

    python benchmarks/bench_vector_width.py [--models ggx he-torrance …] [--n 1000000]
        [--repeat 15] [--rounds 3]

LLVM tunes recent Intel server CPUs to prefer 256-bit vectors ("prefer-256-bit"), so
numba's code for this CPU uses ymm registers even where zmm exist. The 512-bit build
drops that preference: ``NUMBA_CPU_NAME=host`` with ``NUMBA_CPU_FEATURES`` = the host's
features plus ``-prefer-256-bit`` (each build compiles into its own numba cache folder,
so that neither reads the other's code). Each round runs both builds in fresh
processes, one after the other, ``NUMBA_NUM_THREADS=1``; each times ``--repeat``
calls of each model (default parameters, RGB; every registered model by default) on 10^6
float32 and float64 pairs by the thread's CPU time (``time.thread_time``, less sensitive
than wall time to other jobs on a shared machine), keeping the fastest. Also reported:
how many instructions of the (serial) float32 microfacet kernel name zmm and ymm
registers. Writes benchmarks/results/vector_width.json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import cpu_name  # noqa: E402

import brdfkit  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "vector_width.json"
CHILD = """
import json, re, sys, time
sys.path.insert(0, {bench!r})
from common import directions
from brdfkit import make_model
from brdfkit.models import kernels
from brdfkit.terms.distribution import formulas
out = {{}}
for name in {models!r}:
    model = make_model(name)
    for precision in ("float32", "float64"):
        wi, wo = (w.astype(precision) for w in directions({n}))
        model.eval(wi, wo)
        best = float("inf")
        for _ in range({repeat}):
            start = time.thread_time()
            model.eval(wi, wo)
            best = min(best, time.thread_time() - start)
        out[name + " " + precision + "_ms"] = 1e3 * best
model = make_model("ggx")
model.eval(*(w.astype("float32") for w in directions(1 << 16)))
kernel = kernels._microfacet(*formulas()).serial
asm = "".join(kernel.inspect_asm(s) for s in kernel.signatures if "float32" in str(s[0]))
out["zmm"], out["ymm"] = len(re.findall(r"zmm\\d", asm)), len(re.findall(r"ymm\\d", asm))
print(json.dumps(out))
"""


def host_features() -> str:
    import llvmlite.binding as ll

    return ",".join(("+" if on else "-") + name for name, on in ll.get_host_cpu_features().items())


def run(build: str, cache: Path, models: list[str], n: int, repeat: int) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(NUMBA_NUM_THREADS="1", NUMBA_CACHE_DIR=str(cache / build))
    if build == "512-bit":
        import llvmlite.binding as ll

        env.update(NUMBA_CPU_NAME=ll.get_host_cpu_name(),
                   NUMBA_CPU_FEATURES=host_features() + ",-prefer-256-bit")
    code = CHILD.format(bench=str(ROOT / "benchmarks"), models=models, n=n, repeat=repeat)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, cwd=tempfile.gettempdir()).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", help="registered model names (default: all)")
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    models = args.models or brdfkit.model_names()
    builds = ("256-bit (default)", "512-bit")
    rows = {b: [] for b in builds}
    with tempfile.TemporaryDirectory() as cache:
        for _ in range(args.rounds):
            for b in builds:
                rows[b].append(run(b.split()[0], Path(cache), models, args.n, args.repeat))
    result = {"cpu": cpu_name(), "date": time.strftime("%Y-%m-%d %H:%M:%S"), "pairs": args.n,
              "threads": 1, "builds": {}}
    for b in builds:
        result["builds"][b] = {"zmm": rows[b][0]["zmm"], "ymm": rows[b][0]["ymm"], "models": {
            name: {p: [r[f"{name} {p}_ms"] for r in rows[b]] for p in ("float32", "float64")}
            for name in models}}
    print(f"{result['cpu']}, {args.n} pairs, RGB, 1 thread, best CPU time of {args.repeat} "
          f"calls in each of {args.rounds} rounds (ms); the microfacet kernel's zmm / ymm: "
          + ", ".join(f"{b} {rows[b][0]['zmm']} / {rows[b][0]['ymm']}" for b in builds))
    print("| model | float32 256-bit | float32 512-bit | ratio | float64 256-bit | "
          "float64 512-bit | ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name in models:
        cells = []
        for p in ("float32", "float64"):
            narrow, wide = (min(result["builds"][b]["models"][name][p]) for b in builds)
            cells += [f"{narrow:.1f}", f"{wide:.1f}", f"{wide / narrow:.2f}"]
        print(f"| {name} | " + " | ".join(cells) + " |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1))
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
