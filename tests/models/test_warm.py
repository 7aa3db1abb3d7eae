"""Compiling the models' kernels before parallel work (brdfkit.models.warm)."""

import os
import subprocess
import sys

from brdfkit.models.registry import model_names
from brdfkit.models.warm import kernel_groups


def test_models_sharing_a_kernel_are_one_group():
    names = model_names()
    groups = kernel_groups(["lambert+ggx", "cook-torrance", "ward", "lambert", "nosuch"])
    assert groups == [["lambert"], ["ggx", "cook-torrance"], ["ward"]]
    assert sorted(n for g in kernel_groups(names) for n in g) == names  # all compiled


def test_compiled_models_are_written_to_the_cache(tmp_path):
    """A process that compiles ward leaves its kernel in a fresh numba cache."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(BRDFKIT_CACHE_DIR=str(tmp_path), NUMBA_NUM_THREADS="1")
    subprocess.run([sys.executable, "-c", "from brdfkit.models.warm import compile_models; "
                    "compile_models(['ward'])"], env=env, check=True, timeout=300)
    written = [p.name for p in (tmp_path / "numba").rglob("*.nbi")]
    assert any("ward" in name.lower() for name in written), written
