"""The test session's set-up.

- One numba cache for the whole session: ``NUMBA_CACHE_DIR`` is fixed here, before any test
  runs. brdfkit sets it where numba is first imported, from ``BRDFKIT_CACHE_DIR``; a test
  that points that at a temporary folder would otherwise send every kernel its xdist worker
  compiles afterwards (and its subprocesses) into that folder, unshared.
- A pytest-xdist worker gives the compiled kernels its share of the cores, as brdfkit's own
  worker processes do (brdfkit.parallel.share_cores): two workers on the two cores of the
  CI machine would otherwise run four threads and stall each other.
- A run of the whole suite first compiles every registered model's kernel once, in float64
  and float32 (:func:`warm_kernels`), on as many processes as it has workers. Left to the
  tests, the two workers compiled the same kernels at the same time (bagher-sgd's took
  about 21 s a precision, twice over, on a cold CI machine); afterwards every test process
  loads them from the cache.
"""

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from brdfkit.files import cache_root

os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_root() / "numba"))

if os.environ.get("PYTEST_XDIST_WORKER"):
    from brdfkit.parallel import share_cores

    share_cores(int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))

TESTS = Path(__file__).parent

WARM = """
import sys
import numpy as np
from brdfkit.models.warm import compile_models
compile_models(sys.argv[1:], (np.float64, np.float32))
"""

COMPILE_SECONDS = {("bagher-sgd",): 43, ("cook-torrance", "torrance-sparrow"): 15,
                   ("he-torrance",): 95, ("microfacet", "ggx"): 14, ("ashikhmin-shirley",): 10,
                   ("oren-nayar",): 6.5, ("disney",): 5.3, ("ward",): 4,
                   ("retro-beckmann", "retro-blinn"): 2}
"""Seconds to compile the kernel of these models (which share one kernel), both precisions,
cold, on the 2-core Intel Xeon; any other model counts 3 s. (he-torrance's includes its
series kernels and table: 52 s float64 + 44 s float32, measured; at the 15 s it was listed
at, the warm-up put it behind others on one process and took 134 s, against 84 s now.)"""


def warm_kernels(processes: int) -> None:
    """Compile (or load) every registered model's kernel, in float64 and float32 directions,
    into the session's numba cache, on ``processes`` processes of one thread each, the
    models shared out longest first to the least loaded (models sharing a kernel together)."""
    from brdfkit.models.registry import model_names

    listed = {n for names in COMPILE_SECONDS for n in names}
    jobs = list(COMPILE_SECONDS.items()) + [((n,), 3) for n in model_names() if n not in listed]
    shares, loads = [[] for _ in range(processes)], [0.0] * processes
    for names, seconds in sorted(jobs, key=lambda job: -job[1]):
        least = loads.index(min(loads))
        shares[least] += [n for n in names if n in model_names()]
        loads[least] += seconds
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    with ThreadPoolExecutor(processes) as pool:
        runs = list(pool.map(lambda share: subprocess.run(
            [sys.executable, "-c", WARM, *share], env=env, capture_output=True, text=True),
            shares))
    failed = [r.stderr.strip().splitlines()[-1] for r in runs if r.returncode]
    if failed:
        raise RuntimeError(f"compiling the model kernels failed: {failed[0]}")


def pytest_configure(config):
    """Warm the kernels before the workers start, where the whole suite runs."""
    if os.environ.get("PYTEST_XDIST_WORKER") or getattr(config.option, "collectonly", False):
        return
    whole = all(Path(a).resolve() == TESTS for a in config.args) if config.args else True
    if whole:
        workers = getattr(config.option, "numprocesses", None)
        warm_kernels(max(1, int(workers)) if isinstance(workers, int) else 2)
