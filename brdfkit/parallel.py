"""How brdfkit's compiled (numba) kernels are built and use threads: the one policy,
written once.

- Kernels are plain Python loops compiled by :func:`compile_kernels`, which binds every
  function they call by a global name in one namespace (never by closure: numba keys its
  on-disk cache on a closure's cells, and a compiled function there is a new object in
  every process, so closures recompiled in each process, ~7 s for the microfacet kernel).
- Small work runs on one thread. A kernel is compiled twice (:func:`jit_by_size`),
  parallel and serial, and a call with fewer than :data:`PARALLEL_ROWS` rows runs the
  serial copy, which never wakes numba's thread pool. That covers every caller, the
  fitting loop's small subsamples included: it needs no thread setting of its own.
- Waiting threads sleep (:data:`THREAD_ENVIRONMENT`): OpenMP's default spin-wait made a
  2-thread eval 1.3-4x slower than one thread while another process held a core.
- A worker process of a pool takes its share of the cores (:func:`share_cores`): one
  thread unless it is alone, so that the workers never run more threads than cores.
- Kernels may ask for the fast-math flags in :data:`FAST_MATH`, never more.

numba is imported on the first compile, never by ``import brdfkit``; its on-disk cache
goes to brdfkit's user cache (``NUMBA_CACHE_DIR`` = :func:`brdfkit.files.cache_root`/numba,
unless set), never into the installed package's ``__pycache__``.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import sys
import types
from pathlib import Path

PARALLEL_ROWS = 1 << 15
"""From how many rows a compiled kernel runs on every core: below it, waking numba's
thread pool costs more than the work (about 1 ms a call on a loaded 2-core machine)."""

FAST_MATH = frozenset({"nsz", "contract", "afn", "reassoc"})
"""LLVM fast-math flags a kernel may ask for: fused multiply-adds and reordering. Left
out: "nnan" and "ninf", so NaN and inf keep their meaning (kernels test for them), and
"arcp", with which LLVM turns float32 1/sqrt(t) into an
estimate-plus-Newton sequence that gives NaN at t = 0 and t = inf (a direction along the
normal). The microfacet kernel also leaves out "reassoc": regrouping ks F D G lets an
intermediate product overflow float32 where f itself does not."""

THREAD_ENVIRONMENT = {"OMP_WAIT_POLICY": "PASSIVE", "KMP_BLOCKTIME": "0"}
"""Set (where the user has not) before numba starts its OpenMP thread pool: threads that
wait at the end of a parallel loop sleep instead of spinning. A spinning thread that
shares its core with another process holds the core its sibling needs; on a 2-core Intel
Xeon, 10^6 float32 ggx pairs took 5.7 ms quiet and a median 13.7 ms (up to 40 ms) with a
busy loop on the other core, against 10.5 ms on one thread; passive: 5.8 ms and 11 ms
(benchmarks/bench_threads.py)."""


def _numba():
    """numba, imported with :data:`THREAD_ENVIRONMENT` in place (OpenMP reads it once, when
    the thread pool's library loads)."""
    for name, value in THREAD_ENVIRONMENT.items():
        os.environ.setdefault(name, value)
    if "numba" not in sys.modules:  # numba reads NUMBA_CACHE_DIR once, at import
        from brdfkit.files import cache_root

        os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_root() / "numba"))
    import numba

    if not numba.config.CACHE_DIR:  # numba was imported first, without NUMBA_CACHE_DIR
        from brdfkit.files import cache_root

        numba.config.CACHE_DIR = str(cache_root() / "numba")
    return numba


def jit_by_size(func, fastmath=frozenset(), rows=1, cache_name=None):
    """``func`` compiled twice by numba (parallel, and serial with prange as range), both
    cached on disk; the returned callable picks one by the length of its first argument
    divided by ``rows`` (its entries per row: 3 for a flat (3N,) direction array), the
    parallel copy from :data:`PARALLEL_ROWS` rows, and never in a process whose numba has
    one thread (each copy compiles at its first call, seconds each). The serial copy gets
    its own name so the two cache entries stay apart (the callable keeps them as ``.serial`` and
    ``.parallel``). ``fastmath``: a subset of :data:`FAST_MATH`. ``cache_name``: the name
    the cache files carry (default the function's qualified name)."""
    numba = _numba()
    if not set(fastmath) <= FAST_MATH:
        raise ValueError(f"fast-math flags {sorted(set(fastmath) - FAST_MATH)} are not in "
                         f"FAST_MATH")
    name = cache_name or func.__qualname__

    def named(suffix):
        f = types.FunctionType(func.__code__, func.__globals__, func.__name__ + suffix,
                               func.__defaults__, func.__closure__)
        f.__qualname__ = name + suffix
        return f

    flags = {"cache": True, "nogil": True, "error_model": "numpy",  # x/0 is inf, not raise
             "fastmath": set(fastmath)}
    small = numba.njit(**flags)(named("_serial"))
    large = numba.njit(parallel=True, **flags)(named(""))
    # a process of one thread (a pool's worker) never runs, nor compiles, the parallel copy
    threshold = PARALLEL_ROWS * rows if numba.config.NUMBA_NUM_THREADS > 1 else math.inf

    def call(*args):
        return (large if args[0].shape[0] >= threshold else small)(*args)

    call.serial, call.parallel = small, large
    return call


def compile_kernels(namespace: dict, kernels, inline=(), called=(), fastmath=frozenset(),
                    rows=1, depends=()):
    """``kernels`` (plain Python loops) compiled by :func:`jit_by_size`, in order, so that
    numba's on-disk cache serves them in every later process.

    Each kernel, and each function of ``inline`` (compiled with ``inline="always"``) and
    ``called`` (compiled, called), is rebuilt over one namespace: a copy of ``namespace``
    (the module's ``globals()``, plus any extra names) where ``prange`` is numba's and
    each compiled function's name is bound to its compiled form. So the loops call each
    other by global name, never by closure. An entry may be a function or a pair (name,
    function) that binds it under another name; a function from another module keeps its
    own globals (it is compiled as it is), and a numba dispatcher is bound as it is. The
    kernels' cache names carry a digest of the names and source files of every function
    here and of the functions in ``depends`` (those a bound dispatcher calls), so that a
    change to any of them recompiles (numba itself compares only the time stamp of the
    kernel's own file)."""
    numba = _numba()
    env = dict(namespace, prange=numba.prange)
    entries = [(f if isinstance(f, tuple) else (f.__name__, f)) for f in (*inline, *called)]
    kernels = [(k if isinstance(k, tuple) else (k.__name__, k)) for k in kernels]
    digest = _digest([(name, getattr(f, "py_func", f)) for name, f in (*entries, *kernels)]
                     + [(f.__name__, f) for f in depends])

    def rebuilt(f):
        if f.__globals__ is not namespace:
            return f
        return types.FunctionType(f.__code__, env, f.__name__, f.__defaults__)

    for i, (name, f) in enumerate(entries):
        if hasattr(f, "py_func"):
            env[name] = f
            continue
        options = {"inline": "always"} if i < len(inline) else {}
        env[name] = numba.njit(error_model="numpy", fastmath=set(fastmath),
                               **options)(rebuilt(f))
    return tuple(jit_by_size(rebuilt(k), fastmath, rows, f"{k.__qualname__}_{digest}")
                 for _, k in kernels)


def _digest(named) -> str:
    """12 hex digits of the names and the source files of these (name, function) pairs."""
    h = hashlib.sha256(repr([(n, f.__qualname__) for n, f in named]).encode())
    for file in sorted({f.__code__.co_filename for _, f in named}):
        h.update(_file_digest(file))
    return h.hexdigest()[:12]


@functools.cache
def _file_digest(file: str) -> bytes:
    return hashlib.sha256(Path(file).read_bytes()).digest()


def threads_per_worker(workers: int) -> int:
    """The kernel threads of one of ``workers`` processes that share this machine: its
    share of the cores, at least one (on 2 cores: a pool of one worker gets 2, of two 1)."""
    return max(1, (os.cpu_count() or 1) // max(1, int(workers)))


def share_cores(workers: int = 0) -> None:
    """Give the compiled kernels of this fresh worker process its share of the cores, as
    the first thing the process does: :func:`threads_per_worker` of ``workers`` (0, where
    the pool's size is not known, as in a Dask worker: one thread). Where numba is already
    imported (an in-process Dask worker, threads of the caller's own process) or the user
    set ``NUMBA_NUM_THREADS``, that setting is left alone."""
    if "numba" not in sys.modules:
        os.environ.setdefault("NUMBA_NUM_THREADS",
                              str(threads_per_worker(workers) if workers else 1))
