"""Does the full AVX-512 vector width pay for the microfacet kernel? 256-bit against
512-bit code for the same ggx eval, on one thread.

    python benchmarks/bench_vector_width.py [--n 1000000] [--repeat 15] [--rounds 3]

LLVM tunes recent Intel server CPUs to prefer 256-bit vectors ("prefer-256-bit"), so
numba's code for this CPU uses ymm registers even where zmm exist. The 512-bit build
drops that preference: ``NUMBA_CPU_NAME=host`` with ``NUMBA_CPU_FEATURES`` = the host's
features plus ``-prefer-256-bit`` (each build compiles into its own numba cache folder,
so that neither reads the other's code). Each round runs both builds in fresh
processes, one after the other, ``NUMBA_NUM_THREADS=1``; each times ``--repeat``
calls of ``ggx`` (alpha 0.3 / 0.15, RGB) on 10^6 float32 and float64 pairs by the
thread's CPU time (``time.thread_time``, less sensitive than wall time to other jobs on
a shared machine), keeping the fastest. Also reported: how many instructions of the
parallel float32 kernel name zmm and ymm registers. Writes
benchmarks/results/vector_width.json.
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

OUT = ROOT / "benchmarks" / "results" / "vector_width.json"
CHILD = """
import json, re, sys, time
sys.path.insert(0, {bench!r})
from common import directions
from brdfkit import make_model
from brdfkit.models import kernels
from brdfkit.terms.distribution import formulas
model = make_model("ggx", {{"alpha_u": 0.3, "alpha_v": 0.15}})
out = {{}}
for precision in ("float32", "float64"):
    wi, wo = (w.astype(precision) for w in directions({n}))
    model.eval(wi, wo)
    best = float("inf")
    for _ in range({repeat}):
        start = time.thread_time()
        model.eval(wi, wo)
        best = min(best, time.thread_time() - start)
    out[precision + "_ms"] = 1e3 * best
kernel = kernels._microfacet(*formulas()).parallel
asm = "".join(kernel.inspect_asm(s) for s in kernel.signatures if "float32" in str(s[0]))
out["zmm"], out["ymm"] = len(re.findall(r"zmm\\d", asm)), len(re.findall(r"ymm\\d", asm))
print(json.dumps(out))
"""


def host_features() -> str:
    import llvmlite.binding as ll

    return ",".join(("+" if on else "-") + name for name, on in ll.get_host_cpu_features().items())


def run(build: str, cache: Path, n: int, repeat: int) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(NUMBA_NUM_THREADS="1", NUMBA_CACHE_DIR=str(cache / build))
    if build == "512-bit":
        import llvmlite.binding as ll

        env.update(NUMBA_CPU_NAME=ll.get_host_cpu_name(),
                   NUMBA_CPU_FEATURES=host_features() + ",-prefer-256-bit")
    code = CHILD.format(bench=str(ROOT / "benchmarks"), n=n, repeat=repeat)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, cwd=tempfile.gettempdir()).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    builds = ("256-bit (default)", "512-bit")
    rows = {b: [] for b in builds}
    with tempfile.TemporaryDirectory() as cache:
        for _ in range(args.rounds):
            for b in builds:
                rows[b].append(run(b.split()[0], Path(cache), args.n, args.repeat))
    result = {"cpu": cpu_name(), "date": time.strftime("%Y-%m-%d %H:%M:%S"), "pairs": args.n,
              "threads": 1, "builds": {}}
    print(f"{result['cpu']}, ggx, {args.n} pairs, RGB, 1 thread, best CPU time of "
          f"{args.repeat} calls in each of {args.rounds} rounds")
    print("| build | float32 ms (rounds) | float64 ms (rounds) | zmm / ymm in the kernel |")
    print("|---|---|---|---|")
    for b in builds:
        f32 = [r["float32_ms"] for r in rows[b]]
        f64 = [r["float64_ms"] for r in rows[b]]
        result["builds"][b] = {"float32_ms": f32, "float64_ms": f64, "zmm": rows[b][0]["zmm"],
                               "ymm": rows[b][0]["ymm"]}
        print(f"| {b} | {min(f32):.2f} ({', '.join(f'{x:.2f}' for x in f32)}) | "
              f"{min(f64):.2f} ({', '.join(f'{x:.2f}' for x in f64)}) | "
              f"{rows[b][0]['zmm']} / {rows[b][0]['ymm']} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1))
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
