"""brdfkit atlas on MERL stand-ins: wall time and per-fit median, local workers and Dask.

    python benchmarks/bench_atlas.py [--materials 10] [--models SPEC,SPEC,...] [--workers 2]
                                     [--skip-local] [--skip-dask] [--out FILE]

``--materials`` stand-ins of the MERL materials (../shared/tools/merl_standin.py: the
neural stand-ins of Sztrajman et al. 2021, not the measurements), spread over the sorted
list of 100 (every k-th name, so that every class is represented), are written into a
temporary directory; the atlas fits every model (default: the atlas's default models) to
each of them:

- local: ``atlas_main(..., workers=2)``, a process pool of 2;
- Dask: a ``dask scheduler`` on tcp and 2 ``dask worker`` processes, one thread each
  (bench_batch_load.dask_cluster), ``atlas_main(..., scheduler=tcp://…)``.

Each starts from an empty directory. Reported: the wall time of the whole atlas (fits,
analysis, figures, page), the total and the median of the fits' own times, per model too.
Writes benchmarks/results/atlas.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_batch_load import dask_cluster  # noqa: E402
from common import cpu_name, write_results  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "atlas.json"
STANDIN = ROOT.parent / "shared" / "tools" / "merl_standin.py"


def standins(directory: Path, count: int) -> list[Path]:
    """``count`` stand-in .binary tables, every k-th of the sorted MERL names."""
    names = subprocess.run([sys.executable, str(STANDIN), "--list"], capture_output=True,
                           text=True, check=True).stdout.split()
    step = max(len(names) // count, 1)
    picks = names[::step][:count]
    subprocess.run([sys.executable, str(STANDIN), *picks, "--out", str(directory)],
                   check=True, stdout=subprocess.DEVNULL)
    return [directory / f"{n}.binary" for n in picks]


def timed_atlas(tables, models, out: Path, **where) -> dict:
    from brdfkit.reports.atlas import atlas_main

    t0 = time.perf_counter()
    summary = atlas_main(tables, models, out, progress=False,
                         source_description="neural stand-ins (Sztrajman et al. 2021), not "
                                            "the measurements", **where)
    wall = time.perf_counter() - t0
    atlas = json.loads((out / "atlas.json").read_text())
    times = [f["time_s"] for by in atlas["fits"].values() for f in by.values()]
    return {"wall_s": wall, "fits": len(times), "failed": summary["failed"],
            "fit_total_s": sum(times),
            "fit_median_s": statistics.median(times) if times else None,
            "fit_median_s_per_model": atlas["time"]["median_s"],
            "own_vs_published": summary["own_vs_published"],
            "best_overall": summary["best_overall"]}


def main(argv=None) -> int:
    from brdfkit.reports.atlas import DEFAULT_MODELS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--materials", type=int, default=10)
    ap.add_argument("--models", default=",".join(DEFAULT_MODELS),
                    help="comma-separated specs (default: the atlas's default models)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-local", action="store_true")
    ap.add_argument("--skip-dask", action="store_true")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    if not STANDIN.is_file():
        raise SystemExit(f"{STANDIN} is not there (../shared holds the stand-ins)")
    import brdfkit

    models = args.models.split(",")
    results = {"cpu": cpu_name(), "cores": os.cpu_count(),
               "date": time.strftime("%Y-%m-%d %H:%M:%S"), "brdfkit": brdfkit.__version__,
               "python": sys.version.split()[0], "models": models, "workers": args.workers}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "tables").mkdir()
        tables = standins(work / "tables", args.materials)
        results["materials"] = [t.stem for t in tables]
        if not args.skip_local:
            results["local"] = timed_atlas(tables, models, work / "local",
                                           workers=args.workers)
            print("local", json.dumps(results["local"]), flush=True)
        if not args.skip_dask:
            import distributed

            results["dask_version"] = distributed.__version__
            with dask_cluster(work, args.workers) as (address, _):
                results["dask"] = {"address": address, **timed_atlas(
                    tables, models, work / "dask", scheduler=address)}
            print("dask", json.dumps(results["dask"]), flush=True)
    write_results(args.out, results, lambda r: (
        f"{len(tables)} materials x {len(models)} models, {r['wall_s']:.0f} s wall, "
        f"per-fit median {r['fit_median_s']:.2f} s"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
