"""Interrupts stop the work (DESIGN.md: exit 130, nothing written as if complete; issue 17).

In-process: a signal that a library swallows still keeps every file from being put in
place; nlopt's CRS2, which turns a KeyboardInterrupt raised in the objective into a
SystemError, no longer makes compare record the fit as failed and write a report.
As processes: SIGINT and SIGTERM during ``measure`` and a Ctrl-C (SIGINT to the process
group) during ``compare --workers 2`` exit with status 130, leave the user's file as it
was, no ``.part`` file, no report, and no worker process.
"""

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from brdfkit import interrupts
from brdfkit.cli import main
from brdfkit.files import atomic_write

REPO = Path(__file__).resolve().parents[1]
needs_proc = pytest.mark.skipif(not Path("/proc/self/status").exists(),
                                reason="reads /proc to see the handlers and the children")
main_thread = pytest.mark.skipif(threading.current_thread() is not threading.main_thread(),
                                 reason="signal handlers are set on the main thread only")


def small_table(path: Path) -> Path:
    """A scattered table of a Lambertian of albedo 0.5, 48 samples."""
    f = 0.5 / np.pi
    rows = [f"{ti},0,{to},{po},{f!r},{f!r},{f!r}" for ti in (0, 30, 60)
            for to in (10, 30, 50, 70) for po in (0, 90, 180, 270)]
    path.write_text("theta_i,phi_i,theta_o,phi_o,R,G,B\n" + "\n".join(rows) + "\n")
    return path


def files(root: Path) -> dict:
    return {str(p.relative_to(root)): p.read_bytes() for p in root.rglob("*") if p.is_file()}


# in-process ---------------------------------------------------------------------------
@main_thread
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_writing_removes_the_temporary_file(tmp_path, signum):
    target = tmp_path / "x.json"
    target.write_text("mine")
    with interrupts.stop_on_signals(), pytest.raises(KeyboardInterrupt):
        with atomic_write(target, "w") as f:
            f.write("half")
            signal.raise_signal(signum)
    assert files(tmp_path) == {"x.json": b"mine"}


@main_thread
def test_a_swallowed_signal_still_stops_every_write(tmp_path):
    target = tmp_path / "x.json"
    with interrupts.stop_on_signals():
        try:
            signal.raise_signal(signal.SIGINT)
        except BaseException:  # what a library that catches too much does
            pass
        assert interrupts.requested()
        with pytest.raises(KeyboardInterrupt), atomic_write(target, "w") as f:
            f.write("complete-looking")
    assert files(tmp_path) == {}
    assert not interrupts.requested()  # remembered only inside


@main_thread
def test_a_signal_in_a_finalizer_prints_nothing_and_is_remembered(capfd):
    class Finalized:
        def __del__(self):
            signal.raise_signal(signal.SIGTERM)  # lands while __del__ runs

    with interrupts.stop_on_signals():
        Finalized()  # collected at once
        assert interrupts.requested()
    assert capfd.readouterr().err == ""


def test_signal_handlers_are_restored():
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    hook = sys.unraisablehook
    with interrupts.stop_on_signals():
        assert signal.getsignal(signal.SIGTERM) is not before[0]
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before
    assert sys.unraisablehook is hook


def test_nlopt_crs2_hides_a_keyboard_interrupt_that_reraise_finds():
    import nlopt

    def objective(x, grad):
        raise KeyboardInterrupt

    opt = nlopt.opt(nlopt.GN_CRS2_LM, 2)
    opt.set_min_objective(objective)
    opt.set_lower_bounds([-1.0, -1.0])
    opt.set_upper_bounds([1.0, 1.0])
    opt.set_maxeval(10)
    with pytest.raises(Exception) as caught:  # noqa: PT011 (the point: not a KeyboardInterrupt)
        opt.optimize([0.1, 0.1])
    assert not isinstance(caught.value, KeyboardInterrupt)
    with pytest.raises(KeyboardInterrupt):
        interrupts.reraise_interrupt(caught.value)
    interrupts.reraise_interrupt(ValueError("not an interrupt"))  # returns


@pytest.fixture
def interrupted_global_stage(monkeypatch):
    """Every nlopt run's objective raises KeyboardInterrupt at its first call, as Ctrl-C
    does while the first call compiles a kernel."""
    from brdfkit.fitting import driver

    real = driver._nlopt

    def run(algorithm, f, *args):
        def interrupted(z, grad):
            raise KeyboardInterrupt
        return real(algorithm, interrupted, *args)

    monkeypatch.setattr(driver, "_nlopt", run)


def test_compare_does_not_record_an_interrupted_fit_as_failed(tmp_path,
                                                            interrupted_global_stage):
    from brdfkit.measured import read_table
    from brdfkit.reports.compare import fit_record

    table = read_table(small_table(tmp_path / "t.csv"))
    with pytest.raises(KeyboardInterrupt):
        fit_record("phong", table, "ngan", 0, None)


def test_an_interrupted_compare_exits_130_and_writes_no_report(tmp_path, capsys,
                                                             interrupted_global_stage):
    table = small_table(tmp_path / "t.csv")
    assert main(["compare", str(table), "--models", "phong", "--out", str(tmp_path / "rep"),
                 "--no-figures"]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("brdfkit: interrupted")
    assert set(files(tmp_path)) == {"t.csv"}


# processes ---------------------------------------------------------------------------
def _handlers_installed(pid: int) -> bool:
    """Whether brdfkit's main has set its SIGTERM handler (Linux: /proc SigCgt)."""
    with open(f"/proc/{pid}/status") as f:
        caught = next(int(line.split()[1], 16) for line in f if line.startswith("SigCgt:"))
    return bool(caught & (1 << (signal.SIGTERM - 1)))


def _workers(pid: int) -> list[int]:
    """The multiprocessing workers that process ``pid`` started (not its resource tracker)."""
    out = []
    for task in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{task}/children") as f:
            out += [int(c) for c in f.read().split()]
    return [c for c in out if _alive(c) and b"spawn_main" in _cmdline(c)]


def _cmdline(pid: int) -> bytes:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read()
    except FileNotFoundError:
        return b""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def _start(argv, cwd, **popen):
    script = "import sys; from brdfkit.cli import main; sys.exit(main(sys.argv[1:]))"
    p = subprocess.Popen([sys.executable, "-c", script, *argv], cwd=cwd,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)
    deadline = time.monotonic() + 60
    while not _handlers_installed(p.pid):
        assert p.poll() is None and time.monotonic() < deadline, p.communicate()
        time.sleep(0.02)
    return p


@pytest.mark.slow
@needs_proc
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_measure_stops_on_a_signal(tmp_path, signum):
    out = tmp_path / "m.csv"
    out.write_text("mine")
    p = _start(["measure", "gaussian", "--rays", "20000000", "--theta-i", "0,30",
                "--out", str(out)], tmp_path)
    time.sleep(1.0)
    assert p.poll() is None  # still measuring (10^7 rays take tens of seconds)
    p.send_signal(signum)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert err.strip().splitlines()[-1] == (f"brdfkit: interrupted ({signal.Signals(signum).name})"
                                            "; nothing more was written")
    assert "Traceback" not in err
    assert files(tmp_path) == {"m.csv": b"mine"}


@pytest.mark.slow
@needs_proc
def test_ctrl_c_stops_compare_and_its_workers(tmp_path):
    table = REPO / "measurements" / "red_plastic.csv"
    p = _start(["compare", str(table), "--out", str(tmp_path / "rep"), "--no-figures",
                "--workers", "2"], tmp_path, start_new_session=True)
    deadline = time.monotonic() + 60
    while len(_workers(p.pid)) < 2:
        assert p.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    workers = _workers(p.pid)
    time.sleep(1.0)
    assert p.poll() is None  # 19 fits on 2 workers take minutes
    os.killpg(p.pid, signal.SIGINT)  # what Ctrl-C does: the whole process group
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "Traceback" not in err
    deadline = time.monotonic() + 5
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(w) for w in workers)
    left = files(tmp_path)
    assert not any(name.endswith(".part") for name in left)
    assert "rep/report.json" not in left and "rep/index.html" not in left
    # what remains are fits finished before the interrupt, each complete
    assert all(name.startswith("rep/fits/") for name in left), left
