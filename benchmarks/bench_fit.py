"""Fitting benchmarks: time to convergence on a MERL-size table, and brdfkit's fits
against the published parameters (Ngan 2005, Löw 2012, Bagher 2012) on the same tables.

    python benchmarks/bench_fit.py [--materials a,b,...] [--published ngan,new]
                                   [--files a.fit,...] [--skip-convergence] [--skip-ngan]
                                   [--out FILE]

1. ``lambert+cook-torrance`` fitted (loss ngan, default settings and seed) to the MERL
   stand-in of gold-metallic-paint (1.46 M bins; ../shared/tools/merl_standin.py):
   wall-clock seconds, objective and model evaluations (target: under 60 s).
2. For each material and each published-fit file (``PUBLISHED``): the published
   parameters' ngan loss on the stand-in table, and brdfkit's own fit's of the model
   they map onto (from default starts, not from the published values; the published
   categorical choices kept), same loss, same samples (θ <= 80°). Löw's and Bagher's
   parameters were fitted under other metrics (Löw's E2, Bagher's own) to the
   measurement, not to the stand-in: "not worse" says brdfkit's fitter finds
   parameters at least as good under the ngan error, on the stand-in.

Writes benchmarks/results/fit.json. Needs ../shared (skips with a message otherwise).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SHARED = Path(__file__).resolve().parents[2] / "shared"
STANDIN = SHARED / "tools" / "merl_standin.py"
FITS = SHARED / "data" / "published-fits"
OUT = Path(__file__).parent / "results" / "fit.json"
PUBLISHED = {"ngan": ("ngan_ward.fit", "ngan_wardduer.fit", "ngan_blinnphong.fit",
                      "ngan_lafortune.fit", "ngan_cooktorrance.fit",
                      "ngan_ashikhminshirley.fit"),
             "new": ("ngan_he.fit", "low_lowsmooth_E2.fit", "low_lowmicrofacet_E2.fit",
                     "bagher_sgd.fit")}
"""The published-fit files compared: Ngan 2005's six classic models, and the models of
issue 14 (He-Torrance as Ngan fitted it, Löw 2012's two, Bagher 2012's SGD)."""
FREE = {"ngan_ashikhminshirley.fit": ("ks",)}
"""Parameters a fit keeps fixed by default that the published fits vary."""


def standin(name: str, where: Path) -> Path:
    subprocess.run([sys.executable, str(STANDIN), name, "--out", str(where)], check=True,
                   capture_output=True)
    return where / f"{name}.binary"


def convergence(results: dict, tmp: Path) -> None:
    from brdfkit.fitting import fit
    from brdfkit.measured import read_table
    from brdfkit.models import make_model

    table = read_table(standin("gold-metallic-paint", tmp))
    start = time.perf_counter()
    r = fit(make_model("lambert+cook-torrance"), table, loss="ngan", seed=0)
    wall = time.perf_counter() - start
    results["convergence"] = {
        "model": "lambert+cook-torrance", "table": "gold-metallic-paint stand-in",
        "bins": int(table.values[..., 0].size), "samples_fitted": r.table["samples"],
        "seconds": round(wall, 2), "nfev": r.nfev, "model_evals": r.model_evals,
        "loss_ngan": r.loss_value, "success": r.success, "message": r.message,
        "parameters": r.params.to_dict()}
    print(f"lambert+cook-torrance: {wall:.1f} s, {r.nfev} objective / {r.model_evals} "
          f"model evaluations, ngan loss {r.loss_value:.4g}")


def own_fit_model(published):
    """The model a published fit maps onto, at its default values, with the published
    categorical choices (Ward's normalization, a Fresnel kind) and nothing else kept."""
    from brdfkit.models import make_model

    mapped = published.terms[0]
    model = make_model(mapped.spec)
    for spec in model.specs():
        if spec.categorical:
            model.params[spec.name] = mapped.params[spec.name]
    return model


def published_comparison(results: dict, tmp: Path, materials: list[str],
                         files: tuple[str, ...], key: str, save) -> None:
    """For each material and file: the published parameters' ngan loss on the stand-in,
    and brdfkit's own fit's (default starts, loss ngan, seed 0), same samples; ``save()``
    after each row, so that an interrupted run keeps what it did."""
    from brdfkit.fitting import fit
    from brdfkit.fitting.published import read_fits
    from brdfkit.fitting.score import score
    from brdfkit.measured import read_table

    done = {(m, f) for m in materials for f in files}  # an earlier run's other rows stay
    rows = [r for r in results.get(key, []) if (r["material"], r["file"]) not in done]
    for material in materials:
        t = read_table(standin(material, tmp))
        for file in files:
            published = read_fits(FITS / file).get(material)
            if published is None:
                continue
            model = own_fit_model(published)
            for name in FREE.get(file, ()):
                model.params.parameter(model.canonical_name(name)).vary = True
            t0 = time.perf_counter()
            # both scored on the whole table (a fit's loss_value is on the 80 % it saw)
            ours = score(fit(model, t, loss="ngan", seed=0).model, t)["losses"]["ngan"]
            theirs = score(published, t)["losses"]["ngan"]
            rows.append({"material": material, "file": file, "spec": model.spec,
                         "published_ngan": theirs, "brdfkit_ngan": ours,
                         "brdfkit_not_worse": bool(ours <= theirs * (1 + 1e-9)),
                         "fit_seconds": round(time.perf_counter() - t0, 2)})
            print(f"{material:22s} {file:26s} published {theirs:.4g}  brdfkit {ours:.4g}"
                  f"  ({rows[-1]['fit_seconds']} s)", flush=True)
            results[key] = rows
            save()
    worse = sum(not r["brdfkit_not_worse"] for r in rows)
    print(f"{key}: brdfkit not worse in {len(rows) - worse} of {len(rows)}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--materials", default="gold-metallic-paint,blue-acrylic,pink-felt")
    ap.add_argument("--published", default="ngan,new",
                    help="which published-fit sets to compare with: ngan, new or both")
    ap.add_argument("--skip-ngan", action="store_true", help="compare with no published fits")
    ap.add_argument("--files", default="", help="only these published-fit files (a,b,...)")
    ap.add_argument("--skip-convergence", action="store_true")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    if not STANDIN.exists():
        print("../shared is absent: nothing to benchmark")
        return 0
    results = {"machine": "2 cores shared with other jobs, no GPU",
               "date": time.strftime("%Y-%m-%d %H:%M")}
    if args.out.exists():  # keep the other part of an earlier run
        results = {**json.loads(args.out.read_text()), **results}
    def save():
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(results, indent=1))

    with tempfile.TemporaryDirectory() as tmp:
        if not args.skip_convergence:
            convergence(results, Path(tmp))
        if not args.skip_ngan and args.published:
            for part in args.published.split(","):
                files = tuple(f for f in PUBLISHED[part]
                              if not args.files or f in args.files.split(","))
                published_comparison(results, Path(tmp), args.materials.split(","),
                                     files, f"{part}_comparison", save)
    save()
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
