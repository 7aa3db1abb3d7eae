"""Compiling the models' kernels before parallel work starts.

A pool's workers that each fit whatever model comes next compile the same kernel at the
same time where two fits of one model (or of two models sharing a kernel) start together
on a cold numba cache: the bagher-sgd kernel took about 21 s a precision, twice over.
:func:`kernel_groups` puts the models of some specs into one group per kernel (models
whose class inherits one ``_eval_compiled`` share it: ggx, cook-torrance and
torrance-sparrow the microfacet kernel), so that each group is compiled once, by one
process (:func:`compile_models`), and the others load it from the cache
(:func:`brdfkit.parallel.compile_kernels`).
"""

from __future__ import annotations

import numpy as np

from brdfkit.models.registry import REGISTRY, make_model

PAIRS = 64
"""Directions evaluated to compile a model: few, so that a process of one thread compiles
the serial kernel only (brdfkit.parallel.jit_by_size)."""


def kernel_groups(specs) -> list[list[str]]:
    """The registered model names in ``specs`` (sums split into their terms) that evaluate
    through a compiled kernel, one list per kernel they share, in the order first met."""
    groups: dict[str, list[str]] = {}
    for spec in specs:
        for name in (part.strip().lower() for part in str(spec).split("+")):
            cls = REGISTRY.get(name)
            kernel = getattr(cls, "_eval_compiled", None)
            if kernel is None or not cls.compiled_eval:
                continue
            group = groups.setdefault(kernel.__qualname__, [])
            if name not in group:
                group.append(name)
    return list(groups.values())


def compile_models(names, precisions=(np.float64,)) -> None:
    """Evaluate each model of ``names`` on a few directions in each precision of
    ``precisions``: its kernels are compiled, or loaded from numba's cache, in this
    process (and written to that cache for the next)."""
    wi = np.tile([0.3, 0.1, np.sqrt(1 - 0.3**2 - 0.1**2)], (PAIRS, 1))
    for name in names:
        model = make_model(name)
        for real in precisions:
            model.eval(wi.astype(real), wi[:, [1, 0, 2]].astype(real))
