"""The one thread policy (brdfkit.parallel): which compiled copy runs, and worker threads."""

import os
import subprocess
import sys

import pytest

pytest.importorskip("numba")
import numba  # noqa: E402

from brdfkit import parallel  # noqa: E402
from brdfkit.models import REGISTRY  # noqa: E402
from brdfkit.parallel import FAST_MATH, THREAD_ENVIRONMENT, jit_by_size  # noqa: E402


def _total(w):
    s = 0.0
    for i in numba.prange(w.shape[0]):
        s += w[i]
    return s


SIZES = """
import numpy as np
from brdfkit.parallel import PARALLEL_ROWS, jit_by_size
from tests.test_parallel import _total
kernel = jit_by_size(_total, rows=3)
below, at = np.ones(3 * (PARALLEL_ROWS - 1)), np.ones(3 * PARALLEL_ROWS)
print(kernel(below) == below.size, len(kernel.serial.signatures),
      len(kernel.parallel.signatures), kernel(at) == at.size,
      len(kernel.parallel.signatures))
"""


@pytest.mark.parametrize("threads, want", [("2", "True 1 0 True 1"),
                                           ("1", "True 1 0 True 0")])
def test_small_work_runs_the_serial_copy_large_work_the_parallel_one(threads, want):
    """From PARALLEL_ROWS rows the parallel copy, unless numba has one thread."""
    env = {**os.environ, "NUMBA_NUM_THREADS": threads}
    out = subprocess.run([sys.executable, "-c", SIZES], env=env, capture_output=True,
                         text=True, check=True).stdout
    assert out.split() == want.split()


def test_fast_math_flags_beyond_the_set_are_refused():
    assert {"nnan", "ninf", "arcp"}.isdisjoint(FAST_MATH)
    with pytest.raises(ValueError, match="arcp"):
        jit_by_size(_total, FAST_MATH | {"arcp"})


def test_the_kernels_take_their_policy_from_here():
    """brdf.py's unit check and the model kernels compile through brdfkit.parallel."""
    import brdfkit.brdf
    import brdfkit.models.kernels

    assert brdfkit.brdf.compile_kernels is parallel.compile_kernels
    assert brdfkit.models.kernels.compile_kernels is parallel.compile_kernels
    assert not hasattr(brdfkit.brdf, "PARALLEL_ROWS")


def _threads_after(code: str) -> int:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_NUM_THREADS"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout
    return int(out)


def test_a_fresh_worker_takes_its_share_of_the_cores():
    cores = os.cpu_count()
    assert parallel.threads_per_worker(1) == cores  # alone: every core
    assert parallel.threads_per_worker(cores) == 1
    assert parallel.threads_per_worker(10 * cores) == 1
    share = ("from brdfkit.parallel import share_cores; share_cores({}); "
             "import numba; print(numba.get_num_threads())")
    assert _threads_after(share.format(cores)) == 1
    assert _threads_after(share.format(1)) == min(cores, numba.config.NUMBA_DEFAULT_NUM_THREADS)
    assert _threads_after(share.format("")) == 1  # pool size unknown (a Dask worker)
    # where numba already runs (threads of the caller's own process) its setting stays
    late = ("import numba; from brdfkit.parallel import share_cores; "
            "share_cores(); print(numba.get_num_threads())")
    assert _threads_after(late) == numba.config.NUMBA_DEFAULT_NUM_THREADS


HELPER = """
def scale(x):
    return {factor} * x
"""

KERNEL = """
import numpy as np
from brdfkit.parallel import compile_kernels
from helper import scale

prange = range


def twice(x):
    return x + x


def total(w):
    s = 0.0
    for i in prange(w.shape[0]):
        s += scale(twice(w[i]))
    return s


kernel = compile_kernels(globals(), [total], inline=[twice, scale])[0]
value = kernel(np.ones(10))
stats = kernel.serial.stats
print(value, len(stats.cache_hits), len(stats.cache_misses))
"""


def _run_kernel(where):
    env = {**os.environ, "PYTHONPATH": str(where)}
    out = subprocess.run([sys.executable, str(where / "kernel.py")], env=env, cwd=where,
                         capture_output=True, text=True, check=True).stdout.split()
    return float(out[0]), int(out[1]), int(out[2])


def test_compiled_kernels_are_served_from_the_cache_in_the_next_process(tmp_path):
    """Functions bound by name, not by closure: the second process loads the kernel from
    numba's cache; a change to a helper's file (another module) compiles it anew."""
    (tmp_path / "kernel.py").write_text(KERNEL)
    (tmp_path / "helper.py").write_text(HELPER.format(factor=3.0))
    assert _run_kernel(tmp_path) == (60.0, 0, 1)
    assert _run_kernel(tmp_path) == (60.0, 1, 0)
    (tmp_path / "helper.py").write_text(HELPER.format(factor=5.0))
    assert _run_kernel(tmp_path) == (100.0, 0, 1)


def test_waiting_threads_sleep_unless_the_user_said_otherwise():
    code = ("import os, numpy as np; from brdfkit.brdf import check_unit; "
            "check_unit('w', np.eye(3)); print(os.environ.get('OMP_WAIT_POLICY'))")
    env = {k: v for k, v in os.environ.items() if k not in THREAD_ENVIRONMENT}
    run = [sys.executable, "-c", code]
    assert subprocess.run(run, env=env, capture_output=True, text=True,
                          check=True).stdout.strip() == "PASSIVE"
    env["OMP_WAIT_POLICY"] = "ACTIVE"
    assert subprocess.run(run, env=env, capture_output=True, text=True,
                          check=True).stdout.strip() == "ACTIVE"


PARALLEL_MODELS = """
import sys
import numpy as np
from brdfkit import make_model
from brdfkit.parallel import PARALLEL_ROWS
rng = np.random.default_rng(3)
v = rng.normal(size=(2, PARALLEL_ROWS + 5, 3))
wi, wo = v / np.linalg.norm(v, axis=-1, keepdims=True)
worst = 0.0
for name in sys.argv[1:]:
    model = make_model(name)
    whole = model.eval(wi, wo)  # the parallel copy
    parts = np.concatenate([model.eval(wi[:9], wo[:9]), model.eval(wi[9:], wo[9:])])
    worst = max(worst, float(np.max(np.abs(whole - parts) / np.maximum(np.abs(parts), 1e-300))))
print(worst)
"""


SAMPLE = ("blinn-phong",)


@pytest.mark.parametrize("names", [
    SAMPLE, pytest.param(tuple(sorted(set(REGISTRY) - set(SAMPLE))), marks=pytest.mark.heavy)])
def test_model_kernels_give_the_same_values_on_two_threads(names):
    """Each model's parallel copy (two threads, from PARALLEL_ROWS pairs) against its
    serial copy on the same pairs (in two calls below the threshold): CI runs a sample,
    ``-m heavy`` every model."""
    env = {**os.environ, "NUMBA_NUM_THREADS": "2"}
    out = subprocess.run([sys.executable, "-c", PARALLEL_MODELS, *names], env=env,
                         capture_output=True, text=True, check=True).stdout
    assert float(out) <= 1e-12
