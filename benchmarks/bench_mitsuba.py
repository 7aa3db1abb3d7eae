"""The ggx conductor eval of brdfkit against Mitsuba 3's roughconductor, on 10^6 pairs.

    python benchmarks/bench_mitsuba.py [--n 1000000] [--repeat 5]

brdfkit: ``make_model("ggx", alpha_u=0.3, alpha_v=0.15, eta=..., k=...).eval(wi, wo, bands)``
on RGB and on 4 wavelengths (450, 520, 600, 680 nm), for two conductors: ``grey``
(η = 0.2 + 3i given as numbers: the same F on every channel, which Mitsuba's JIT computes
once and brdfkit's kernel too) and ``gold-like`` (n, k that differ per band, roughly gold's,
listed in CONDUCTORS: every channel's F is computed; Mitsuba gets them as an ``rgb`` value,
or in the spectral variant as an ``irregular`` spectrum on the 4 wavelengths, which it
interpolates per lane since its wavelengths may differ per ray, where brdfkit resolves
its bands once per call, so that row is not like for like), with float32 directions (computed in
float32, as Mitsuba computes) and with float64 ones (brdfkit's default precision), the
fused microfacet kernel compiled by numba on all cores (brdfkit/models/kernels.py; the
untimed warm-up call loads it from numba's cache), which also tests the directions for
unit length and zeroes the horizon. The ratio that the target reads is the float32 one.
Mitsuba 3: the same BSDF (``roughconductor``, ggx, sample_visible, separable Smith) in the
``llvm_ad_rgb`` and ``llvm_ad_spectral`` variants (float32, Dr.Jit's LLVM JIT, vectorized
over all pairs, all cores), one variant per subprocess (a process holds one variant);
``bsdf.eval`` on Dr.Jit arrays already built from the same directions, ``dr.eval`` and
``dr.sync_thread`` inside the timing. The first Mitsuba call (which traces and compiles
the kernel) is reported apart; the others hit the kernel cache. Times are medians of
``--repeat`` calls after one warm-up. The LLVM library is found through
DRJIT_LIBLLVM_PATH (default: Debian's /usr/lib/x86_64-linux-gnu/libLLVM-19.so).
Prints a table; writes benchmarks/results/mitsuba.json with the ratios
brdfkit time / Mitsuba time.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from common import directions, median_seconds

RESULTS = Path(__file__).parent / "results" / "mitsuba.json"
LLVM = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"
WAVELENGTHS = (450.0, 520.0, 600.0, 680.0)
PARAMS = {"alpha_u": 0.3, "alpha_v": 0.15}
CONDUCTORS = {  # name: {bands: (n per band, k per band)}
    "grey": {"rgb": ((0.2,) * 3, (3.0,) * 3), "4": ((0.2,) * 4, (3.0,) * 4)},
    "gold-like": {"rgb": ((0.18, 0.42, 1.37), (3.42, 2.35, 1.77)),
                  "4": ((1.38, 0.62, 0.25, 0.16), (1.92, 2.08, 2.98, 3.80))},
}
PRECISIONS = (np.float32, np.float64)
CHECK = 10_000
"""Pairs whose values are compared (f cos θi, relative) as a sanity check of the timing."""


def brdfkit_times(n: int, repeat: int) -> dict:
    from brdfkit.models import make_model
    from brdfkit.spectral.bands import Bands

    out = {}
    for conductor, per_bands in CONDUCTORS.items():
        for dtype in PRECISIONS:
            wi, wo = (w.astype(dtype) for w in directions(n))
            for name, bands in (("rgb", Bands.rgb()), ("4", Bands.wavelengths(WAVELENGTHS))):
                eta, k = per_bands[name]
                if name == "4":  # tables on the wavelengths, so that each band gets its value
                    eta, k = ({"wavelengths": list(WAVELENGTHS), "values": list(v)}
                              for v in (eta, k))
                model = make_model("ggx", {**PARAMS, "eta": eta, "k": k})
                key = f"{conductor}/{name}/{np.dtype(dtype).name}"
                out[key] = median_seconds(lambda b=bands, i=wi, o=wo, m=model: m.eval(i, o, b),
                                          repeat)
                out[key + "_check"] = model.eval(wi[:CHECK], wo[:CHECK], bands) * wi[:CHECK, 2:3]
    return out


def mitsuba_child(variant: str, conductor: str, n: int, repeat: int) -> dict:
    """Runs in the subprocess: time Mitsuba's vectorized eval in one variant."""
    import drjit as dr
    import mitsuba as mi

    mi.set_variant(variant)
    wi, wo = directions(n)
    spectral = "spectral" in variant
    eta, k = CONDUCTORS[conductor]["4" if spectral else "rgb"]

    def texture(values):
        if len(set(values)) == 1:  # a number: Mitsuba's uniform spectrum, one JIT constant
            return values[0]
        if spectral:
            return {"type": "irregular", "wavelengths": ", ".join(map(str, WAVELENGTHS)),
                    "values": ", ".join(map(str, values))}
        return {"type": "rgb", "value": list(values)}

    bsdf = mi.load_dict({"type": "roughconductor", "distribution": "ggx",
                         "alpha_u": PARAMS["alpha_u"], "alpha_v": PARAMS["alpha_v"],
                         "eta": texture(eta), "k": texture(k), "sample_visible": True})
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wi = mi.Vector3f(*(wo[:, i].astype(np.float32) for i in range(3)))  # toward the viewer
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    if spectral:
        si.wavelengths = mi.Spectrum(*(dr.full(mi.Float, w, n) for w in WAVELENGTHS))
    light = mi.Vector3f(*(wi[:, i].astype(np.float32) for i in range(3)))
    ctx = mi.BSDFContext()
    dr.eval(si, light)

    def run():
        value = bsdf.eval(ctx, si, light)
        dr.eval(value)
        dr.sync_thread()
        return value

    start = time.perf_counter()
    value = run()
    first = time.perf_counter() - start
    values = np.array(value)
    values = values if values.shape[0] == n else values.T  # (n, nb)
    return {"variant": variant, "first_call_seconds": first,
            "seconds": median_seconds(run, repeat), "check": values[:CHECK].tolist()}


def mitsuba_times(n: int, repeat: int) -> dict:
    env = dict(os.environ)
    env.setdefault("DRJIT_LIBLLVM_PATH", LLVM)
    out = {}
    for conductor in CONDUCTORS:
        for name, variant in (("rgb", "llvm_ad_rgb"), ("4", "llvm_ad_spectral")):
            with tempfile.NamedTemporaryFile(suffix=".json") as tmp:
                subprocess.run([sys.executable, __file__, "--child", variant,
                                "--conductor", conductor, "--n", str(n), "--repeat",
                                str(repeat), "--out", tmp.name], check=True, env=env)
                out[f"{conductor}/{name}"] = json.loads(Path(tmp.name).read_text())
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--conductor", help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        Path(args.out).write_text(json.dumps(mitsuba_child(args.child, args.conductor, args.n,
                                                           args.repeat)))
        return
    ours = brdfkit_times(args.n, args.repeat)
    theirs = mitsuba_times(args.n, args.repeat)
    rows = []
    print(f"{'conductor':>10} {'bands':>6} {'brdfkit':>8} {'brdfkit s':>10} {'mitsuba s':>10} "
          f"{'first call s':>12} {'ratio':>7} {'max rel diff':>12}")
    for conductor, name, dtype in itertools.product(CONDUCTORS, ("rgb", "4"), PRECISIONS):
        key = f"{conductor}/{name}/{np.dtype(dtype).name}"
        theirs_here = theirs[f"{conductor}/{name}"]
        ratio = ours[key] / theirs_here["seconds"]
        ref = np.array(theirs_here["check"])
        agree = float(np.max(np.abs(ours[key + "_check"] - ref)
                             / np.maximum(np.abs(ref), 1e-6 * np.abs(ref).max())))
        rows.append({"conductor": conductor, "bands": name, "pairs": args.n,
                     "brdfkit_precision": np.dtype(dtype).name, "brdfkit_seconds": ours[key],
                     "mitsuba_variant": theirs_here["variant"],
                     "mitsuba_seconds": theirs_here["seconds"],
                     "mitsuba_first_call_seconds": theirs_here["first_call_seconds"],
                     "ratio_brdfkit_over_mitsuba": ratio,
                     "max_relative_difference_first_pairs": agree})
        print(f"{conductor:>10} {name:>6} {np.dtype(dtype).name:>8} {ours[key]:10.4f} "
              f"{theirs_here['seconds']:10.4f} {theirs_here['first_call_seconds']:12.4f} "
              f"{ratio:7.2f} {agree:12.2e}")
    import mitsuba

    meta = {"pairs": args.n, "repeat": args.repeat, "numpy": np.__version__,
            "mitsuba": mitsuba.__version__, "python": platform.python_version(),
            "machine": platform.machine(), "cpus": os.cpu_count(),
            "load_average": list(os.getloadavg()), "params": PARAMS, "conductors": CONDUCTORS,
            "wavelengths": list(WAVELENGTHS), "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".json", dir=RESULTS.parent)
    with os.fdopen(fd, "w") as f:
        json.dump({"meta": meta, "rows": rows}, f, indent=1)
    os.replace(tmp, RESULTS)


if __name__ == "__main__":
    main()
