"""What the physical constraint and the bin averages cost a fit, as ratios to their peers in
the same run: the same fit --unconstrained, and the same fit scored at bin centres.

    .venv/bin/python benchmarks/bench_constraints.py [--table measurements/red_plastic.csv]
        [--model lambert+ggx] [--repeat 3]

Each variant is fitted once to compile its kernels, then timed ``--repeat`` times (median
wall time, seed 0). Run it again with the other core busy (``taskset -c 1 sh -c 'while :;
do :; done' &``) to see what a shared machine does to it.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from common import cpu_name, median_seconds

from brdfkit.fitting import fit
from brdfkit.measured import read_table
from brdfkit.models.registry import make_model


def timed(model, table, repeat, **kw) -> float:
    return median_seconds(lambda: fit(make_model(model), table, **kw), repeat)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", default="measurements/red_plastic.csv")
    ap.add_argument("--model", default="lambert+ggx")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    table = read_table(args.table)
    centres = replace(table, metadata={k: v for k, v in table.metadata.items() if k != "bins"})
    held = timed(args.model, table, args.repeat)
    free = timed(args.model, table, args.repeat, constrained=False)
    centre = timed(args.model, centres, args.repeat)
    print(f"{cpu_name()}; {args.model} on {args.table}, median of {args.repeat}")
    print(f"  constrained, bin-averaged (default) {held:8.2f} s")
    print(f"  unconstrained, bin-averaged         {free:8.2f} s   default / this = "
          f"{held / free:.2f}")
    print(f"  constrained, at bin centres         {centre:8.2f} s   default / this = "
          f"{held / centre:.2f}")


if __name__ == "__main__":
    main()
