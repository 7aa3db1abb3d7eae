"""The main job and the reference fit, against a peer checkout in the same run.

    python benchmarks/bench_main_job.py --peer DIR --table FILE [--peer-cache DIR]
                                        [--rounds N] [--out FILE]

``--peer`` is another checkout of brdfkit (e.g. ``git worktree add /tmp/peer REV``),
imported through PYTHONPATH with its own numba cache (``--peer-cache``, warmed
beforehand so that neither side compiles). In each round and each condition (quiet, and
with a busy loop holding the other core) the two checkouts alternate:

- ``brdfkit compare --workers 2`` on the shipped measurements, no fits kept: wall and
  CPU seconds (its processes' user + system time);
- ``lambert+cook-torrance`` fitted to ``--table`` (the gold-metallic-paint MERL stand-in
  of ../shared/tools/merl_standin.py) in a fresh process: the fit's seconds and loss.

Writes benchmarks/results/main_job.json: each run, and this checkout's time as a ratio to
the peer's in the same round and condition.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "results" / "main_job.json"
FIT = """import sys, time
from brdfkit.fitting import fit
from brdfkit.measured import read_table
t = read_table(sys.argv[1])
t0 = time.perf_counter()
r = fit("lambert+cook-torrance", t, loss="ngan", seed=0, progress=False)
print(time.perf_counter() - t0, r.loss_value)
"""
COMPARE = "import sys; from brdfkit.cli import main; sys.exit(main(sys.argv[1:]))"


def cpu_name() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return f"{line.split(':', 1)[1].strip()}, {os.cpu_count()} cores"
    return platform.processor()


def revision(tree: Path) -> str | None:
    """The commit checked out in ``tree`` (None where it is not a git checkout)."""
    p = subprocess.run(["git", "-C", str(tree), "rev-parse", "HEAD"], capture_output=True,
                       text=True)
    return p.stdout.strip() if p.returncode == 0 else None


def run(tree: Path, env: dict, args: list[str]) -> tuple[float, float, str]:
    """(wall s, CPU s of the child processes, stdout) of python ``args`` in ``tree``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, *args], cwd=tree, env=env, capture_output=True,
                       text=True, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return wall, cpu, p.stdout


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--peer", type=Path, required=True)
    ap.add_argument("--peer-cache", type=Path, default=None)
    ap.add_argument("--table", type=Path, required=True,
                    help="the gold-metallic-paint stand-in (../shared/tools/merl_standin.py)")
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    trees = {"this": (ROOT, dict(os.environ, PYTHONPATH=str(ROOT))),
             "peer": (args.peer.resolve(), dict(os.environ, PYTHONPATH=str(args.peer.resolve()),
                                                **({"BRDFKIT_CACHE_DIR": str(args.peer_cache)}
                                                   if args.peer_cache else {})))}
    runs = []
    for rnd in range(args.rounds):
        for condition in ("quiet", "busy"):
            spinner = (subprocess.Popen([sys.executable, "-c", "while True: pass"])
                       if condition == "busy" else None)
            try:
                order = ("peer", "this") if rnd % 2 == 0 else ("this", "peer")
                for name in order:
                    tree, env = trees[name]
                    with tempfile.TemporaryDirectory() as tmp:
                        wall, cpu, _ = run(tree, env, ["-c", COMPARE, "compare", "--workers",
                                                       "2", "--out", str(Path(tmp) / "r")])
                    _, _, out = run(tree, env, ["-c", FIT, str(args.table)])
                    fit_s, loss = (float(x) for x in out.split())
                    runs.append({"round": rnd, "condition": condition, "tree": name,
                                 "compare_wall_s": round(wall, 1), "compare_cpu_s": round(cpu, 1),
                                 "fit_s": round(fit_s, 2), "fit_loss": loss})
                    print(runs[-1], flush=True)
            finally:
                if spinner is not None:
                    spinner.kill()
    ratios = []
    for rnd in range(args.rounds):
        for condition in ("quiet", "busy"):
            pair = {r["tree"]: r for r in runs if r["round"] == rnd and r["condition"] == condition}
            ratios.append({"round": rnd, "condition": condition, **{
                f"{k}_this_over_peer": round(pair["this"][k] / pair["peer"][k], 3)
                for k in ("compare_wall_s", "compare_cpu_s", "fit_s")}})
    result = {"cpu": cpu_name(), "date": time.strftime("%Y-%m-%d %H:%M"),
              "this": revision(ROOT), "peer": str(args.peer), "peer_revision": revision(
                  args.peer), "runs": runs, "ratios": ratios}
    args.out.write_text(json.dumps(result, indent=1))
    for r in ratios:
        print(r)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
