"""brdfkit check shows its progress (a line per check, brdfkit.progress), and the energy
sweeps advance their line by exactly the work they announce."""

import json

import numpy as np
import pytest

from brdfkit.checks.energy import refined_sweep, sweep_directions, sweep_work
from brdfkit.cli import main


class Counter:
    """A stand-in for brdfkit.progress.Task that adds up what it is advanced by."""

    def __init__(self):
        self.done = 0

    def advance(self, n=1):
        self.done += n


@pytest.mark.parametrize("rtol, levels", [(1e-5, 2), (0.0, 2), (0.0, 3)])
def test_a_sweep_advances_by_its_announced_work(rtol, levels):
    """Converged at the first doubling (a constant integrand, rtol 1e-5) or never
    (rtol 0 with an integrand whose quadrature changes with the nodes): either way
    the task ends at sweep_work."""
    _, dirs = sweep_directions((0.0, 40.0, 80.0), (0.0,))

    def integrand(w, nodes):
        return np.ones((len(nodes), 1)) if rtol else nodes[:, :1] ** 8 + len(nodes) * 1e-9

    task = Counter()
    *_, converged = refined_sweep(integrand, dirs, rtol=rtol, start=(4, 16), levels=levels,
                                  task=task)
    assert converged is bool(rtol)
    assert task.done == sweep_work(len(dirs), levels) == len(dirs) * sum(
        4**k for k in range(levels + 1))


@pytest.mark.slow
def test_check_draws_a_line_per_check_on_stderr(monkeypatch, capsys):
    monkeypatch.setenv("BRDFKIT_PROGRESS", "1")
    assert main(["check", "lambert", "--samples", "65536"]) == 0
    captured = capsys.readouterr()
    for title in ("reciprocity", "positivity", "albedo (quadrature)", "furnace (quadrature)",
                  "sampling (chi-square)"):
        assert title in captured.err
    work = sweep_work(len(sweep_directions()[1]))
    assert f"{work}/{work}" in captured.err and "4/4" in captured.err
    assert f"{work}/{work}" not in captured.out and "(quadrature)" not in captured.out


def test_check_json_draws_no_progress(monkeypatch, capsys):
    """--json leaves stderr quiet (the library is asked for no display) even where a
    display is forced."""
    import brdfkit.checks

    asked = []

    class Report:
        contradictions = []

        def to_dict(self):
            return {"contradictions": []}

    def fake(model, bands, progress=None, **kwargs):
        asked.append(progress)
        return Report()

    monkeypatch.setenv("BRDFKIT_PROGRESS", "1")
    monkeypatch.setattr(brdfkit.checks, "check_model", fake)
    assert main(["check", "lambert", "--json"]) == 0
    assert asked == [False] and json.loads(capsys.readouterr().out) == {"contradictions": []}
