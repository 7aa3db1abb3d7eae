"""fit-batch's local workers die with the batch: SIGKILL the batch's process while its
workers start or while they fit, and no process it started is alive 5 s later (the
workers, the reaper, multiprocessing's resource tracker); the parent-death signal and the
getppid watch of a worker's initializer each end a worker on their own; an interrupt
kills the running fits instead of waiting for them. Linux: processes are found in /proc."""

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fit_tables import noisy_table

from brdfkit.fitting.batch import run_batch
from brdfkit.measured import write_table
from brdfkit.models import make_model

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")]


def _stat(pid):
    """(state, parent pid, start time) of a process, or None where there is none."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text.rsplit(")", 1)[1].split()
    return fields[0], int(fields[1]), int(fields[19])


def descendants(pid) -> dict:
    """{pid: start time} of every live process below ``pid``."""
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit() and (st := _stat(int(entry))) is not None and st[0] != "Z":
            parents.setdefault(st[1], []).append((int(entry), st[2]))
    found, todo = {}, [pid]
    while todo:
        for child, start in parents.get(todo.pop(), []):
            found[child] = start
            todo.append(child)
    return found


def alive(processes: dict) -> list:
    """The processes of {pid: start time} still running (not a zombie, not a reused pid)."""
    return [p for p, start in processes.items()
            if (st := _stat(p)) is not None and st[0] != "Z" and st[2] == start]


def _cmdline(pid) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def _wait(condition, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


@pytest.fixture(scope="module")
def slow_tables(tmp_path_factory):
    """Two tables on which a ggx fit takes seconds."""
    d = tmp_path_factory.mktemp("slow")
    paths = [d / f"s{i}.csv" for i in range(2)]
    for i, p in enumerate(paths):
        write_table(noisy_table(make_model("ggx"), n=1000, seed=i), p)
    return paths


def _workers(pid):
    return [p for p in descendants(pid) if "multiprocessing.spawn" in _cmdline(p)]


def _rows(db_path):
    try:
        with sqlite3.connect(db_path) as db:
            return db.execute("SELECT COUNT(*) FROM fits").fetchone()[0]
    except sqlite3.Error:
        return 0


@pytest.mark.parametrize("moment", ["workers starting", "workers fitting"])
def test_sigkill_of_the_batch_leaves_no_process(slow_tables, tmp_path, moment):
    out = tmp_path / "batch"
    batch = subprocess.Popen(
        [sys.executable, "-c", "import sys; from brdfkit.cli import main; sys.exit(main())",
         "fit-batch", *map(str, slow_tables), "--model", "lambert", "--model", "ggx",
         "--model", "cook-torrance", "--workers", "2", "--out", str(out)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert _wait(lambda: len(_workers(batch.pid)) == 2, 60), "no workers started"
        if moment == "workers fitting":
            assert _wait(lambda: _rows(out / "results.sqlite") >= 1, 120), "nothing fitted"
        started = descendants(batch.pid)
        assert len(started) >= 3  # two workers, the reaper (and the resource tracker)
    finally:
        batch.send_signal(signal.SIGKILL)
        batch.wait()
    assert _wait(lambda: not alive(started), 5), [_cmdline(p) for p in alive(started)]
    assert _rows(out / "results.sqlite") < 6  # it was killed before the end


CHILD = """import os, sys, time
from brdfkit.fitting.batch import die_with_parent
sys.platform = {platform!r}
die_with_parent(os.getppid(), poll_s={poll})
print("ready", flush=True)
time.sleep(120)
"""
MIDDLE = """import subprocess, sys
child = subprocess.Popen([sys.executable, "-c", sys.argv[1]])
print(child.pid, flush=True)
child.wait()
"""


@pytest.mark.parametrize("platform, poll", [
    ("linux", 600.0),  # only the parent-death signal can end it within the test
    ("darwin", 0.2),  # no prctl: the getppid watch
])
def test_a_worker_initializer_ends_the_worker_with_its_parent(platform, poll):
    middle = subprocess.Popen([sys.executable, "-c", MIDDLE,
                               CHILD.format(platform=platform, poll=poll)],
                              stdout=subprocess.PIPE, text=True)
    try:
        child = int(middle.stdout.readline())
        assert middle.stdout.readline().strip() == "ready"
        started = {child: _stat(child)[2]}
    finally:
        middle.kill()
        middle.wait()
    assert _wait(lambda: not alive(started), 5)


def test_an_interrupt_kills_the_running_fits(slow_tables, tmp_path):
    """2 s after the first result (lambert's), when a worker has taken the ggx fit (about
    15 s with a global stage of 5000 evaluations), the batch is interrupted: it returns at
    once and leaves no worker behind."""
    stopped = []

    def interrupt(row):
        time.sleep(2)
        stopped.append(time.monotonic())
        raise KeyboardInterrupt

    before = set(descendants(os.getpid()))
    with pytest.raises(KeyboardInterrupt):
        run_batch(slow_tables[:1], ["lambert", "ggx"], tmp_path / "batch", workers=2,
                  options={"global_evals": 5000}, on_result=interrupt)
    returned = time.monotonic()
    assert returned - stopped[0] < 3
    started = {p: s for p, s in descendants(os.getpid()).items() if p not in before}
    assert _wait(lambda: not [p for p in alive(started)
                              if "multiprocessing.spawn" in _cmdline(p)], 2)
    assert _rows(tmp_path / "batch" / "results.sqlite") == 1
