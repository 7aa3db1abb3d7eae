"""Which Mitsuba 3 variant renders: ``llvm_ad_rgb`` / ``llvm_ad_spectral`` where Dr.Jit's
LLVM backend works, else ``scalar_rgb`` / ``scalar_spectral``.

The LLVM backend loads ``libLLVM`` at run time (``DRJIT_LIBLLVM_PATH``; Debian's
``libllvm19`` puts it at :data:`LLVM_LIBRARY`), and an older LLVM can crash the
interpreter, so the first use probes it in a subprocess (:func:`llvm_works`), once per
process. ``BRDFKIT_MITSUBA_VARIANT=scalar`` forces the scalar variants (``llvm`` the LLVM
ones, with no probe). The scalar variants trace one ray at a time: a Python BSDF is then
called once per ray, which is slow but needs nothing beyond the wheel.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from pathlib import Path

from brdfkit.errors import BRDFKitError

LLVM_LIBRARY = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"
PROBE = ("import mitsuba as mi, drjit as dr; mi.set_variant('llvm_ad_rgb'); "
         "print(dr.sum(mi.Float([1.0, 2.0]))[0])")


def _environment() -> dict:
    env = dict(os.environ)
    if "DRJIT_LIBLLVM_PATH" not in env and Path(LLVM_LIBRARY).exists():
        env["DRJIT_LIBLLVM_PATH"] = LLVM_LIBRARY
    return env


@functools.cache
def llvm_works() -> bool:
    """Whether ``llvm_ad_rgb`` runs a kernel, tried in a subprocess (module doc)."""
    try:
        run = subprocess.run([sys.executable, "-c", PROBE], env=_environment(),
                             capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return run.returncode == 0 and run.stdout.strip() == "3.0"


def choose(spectral: bool) -> str:
    """The variant name for RGB or spectral rendering (module doc)."""
    forced = os.environ.get("BRDFKIT_MITSUBA_VARIANT", "").strip().lower()
    if forced not in ("", "scalar", "llvm"):
        raise BRDFKitError(f"BRDFKIT_MITSUBA_VARIANT must be scalar or llvm, got {forced!r}")
    llvm = forced == "llvm" or (forced == "" and llvm_works())
    return ("llvm_ad_" if llvm else "scalar_") + ("spectral" if spectral else "rgb")


def use(spectral: bool = False):
    """Set and return the ``mitsuba`` module in the chosen variant."""
    name = choose(spectral)
    if name.startswith("llvm") and "DRJIT_LIBLLVM_PATH" not in os.environ:
        path = _environment().get("DRJIT_LIBLLVM_PATH")
        if path:
            os.environ["DRJIT_LIBLLVM_PATH"] = path
    try:
        import mitsuba as mi
    except ImportError as e:  # a dependency: only a broken install lands here
        raise BRDFKitError(f"global illumination renders through Mitsuba 3, which does not "
                           f"import: {e}") from None
    if name not in mi.variants():
        raise BRDFKitError(f"this Mitsuba 3 build has no variant {name}")
    mi.set_variant(name)
    return mi
