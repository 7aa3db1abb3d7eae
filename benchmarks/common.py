"""Helpers shared by the benchmark scripts: the direction pairs and the timer."""

from __future__ import annotations

import contextlib
import json
import subprocess
import sys
import time

import numpy as np

from brdfkit.geometry import uniform_hemisphere


def directions(n: int, seed: int = 1):
    """n (wi, wo) pairs, each uniform on the upper hemisphere."""
    u = np.random.default_rng(seed).random((2, n, 2))
    return uniform_hemisphere(u[0])[0], uniform_hemisphere(u[1])[0]


def timings(func, repeat: int) -> list[float]:
    """Wall-clock seconds of ``repeat`` calls, after one untimed warm-up call
    (caches, page faults of the first allocation, JIT compilation)."""
    func()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return times


def median_seconds(func, repeat: int) -> float:
    return float(np.median(timings(func, repeat)))


def cpu_name() -> str:
    """The CPU's model name (/proc/cpuinfo), to print beside every timing."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


@contextlib.contextmanager
def other_core_busy(busy: bool = True):
    """A busy loop pinned to CPU 1 while the block runs (nothing when ``busy`` is False)."""
    if not busy:
        yield
        return
    loop = subprocess.Popen(["taskset", "-c", "1", sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.5)
        yield
    finally:
        loop.kill()
        loop.wait()


def write_results(out, results: dict, describe) -> None:
    """Write ``results`` as JSON to ``out`` and print one line per run ("local", "dask")
    that it holds, ``describe(run)`` after the run's name."""
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=1))
    for name in ("local", "dask"):
        if name in results:
            print(f"{name}: {describe(results[name])}")
    print(f"written {out}")
