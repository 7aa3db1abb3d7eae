"""Every fenced ``python`` and ``sh`` block of the README runs as a user would run it.

Each block runs in a fresh working directory that holds what a user's would:
the repository's ``measurements/``, ``examples/`` and shipped report fits
(``reports/measurements/*/fits``, which a clone has), a fetched MERL material
(``pink-felt``: a Lambert+GGX table written by ``write_merl``, served to
``brdfkit fetch merl`` by a local HTTP server into the user cache that
``BRDFKIT_CACHE_DIR`` names), and the user files the commands name
(``pairs.csv``, ``tape.dat``, ``bunny.obj``), made here. Shell commands run
through bash as written, but for the substitutions in :data:`SMALLER` and
:data:`LOCAL` (each with its reason; each must still match the README, so none
goes stale). Every command must exit 0 without a traceback, and every
``--out`` it names must exist afterwards.
"""

from __future__ import annotations

import functools
import http.server
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BIN = Path(sys.executable).parent
TIMEOUT = 300

SMALLER = [
    (r"--size \d+", "--size 32", "images: 32 pixels high"),
    (r"--spp \d+", "--spp 4", "4 paths per pixel"),
    (r"--rays 400000", "--rays 20000", "20 000 goniometer rays per incidence"),
    (r"--nworkers 4", "--nworkers 1", "one Dask worker process"),
    (r"brdfkit\.model_names\(\)", "brdfkit.model_names()[:2]",
     "`check` on two models (tests/checks checks every model)"),
]
"""(pattern, replacement, what the CI run does instead): sizes that CI makes smaller."""

LOCAL = [
    (r"bash \.ci/setup && ", "", "CI has just run .ci/setup (.ci/run)"),
    (r"\.venv/bin/", f"{BIN}/", "the environment CI made"),
    (r"/shared/tables/\*\.csv", "measurements/red_plastic.csv measurements/rough_gold.csv",
     "tables on a shared file system"),
    (r"tcp://SCHEDULER:8786", "tcp://127.0.0.1:{port}", "the scheduler on this machine"),
    (r"--port 8786", "--port {port}", "a free port"),
    (r"(brdfkit explore .*?)--port 8765", r"\1--no-browser --port {port}",
     "a free port; no browser to open"),
]
"""Substitutions for this machine: paths, ports, and set-up CI has done."""

SKIPPED = {f"bash .ci/setup && {BIN}/python -m pytest".replace(f"{BIN}/", ".venv/bin/"):
           "the test command itself: it is what runs this test (.ci/run)"}
"""Commands not run, and why."""


def fenced_blocks(language: str) -> list[tuple[str, str]]:
    """(the section heading above it, the text) of every ```language block of the README."""
    heading, blocks, inside, body = "", [], False, []
    for line in README.read_text().splitlines():
        if not inside and line.startswith("#"):
            heading = line.lstrip("#").strip()
        if line.strip() == f"```{language}":
            inside, body = True, []
        elif inside and line.strip() == "```":
            inside = False
            blocks.append((heading, "\n".join(body)))
        elif inside:
            body.append(line)
    return blocks


def commands(block: str) -> list[str]:
    """The block's commands, with backslash continuations joined."""
    out, current = [], ""
    for line in block.splitlines():
        current += line.rstrip()
        if current.endswith("\\"):
            current = current[:-1].rstrip() + " "
            continue
        if current.strip():
            out.append(current.strip())
        current = ""
    return out


def localized(command: str, port: int) -> str:
    for pattern, replacement, _ in SMALLER + LOCAL:
        command = re.sub(pattern, replacement.replace("{port}", str(port)), command)
    return command


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


SH = fenced_blocks("sh")
PYTHON = fenced_blocks("python")


def test_every_substitution_still_matches_the_readme():
    text = "\n".join(c for _, b in SH for c in commands(b))
    for pattern, _, reason in SMALLER + LOCAL:
        assert re.search(pattern, text), f"{pattern!r} ({reason}) matches no README command"
    assert SH and PYTHON


def test_the_readme_test_command_is_what_ci_runs():
    listed = [c for _, b in SH for c in commands(b) if c in SKIPPED]
    assert listed, "the README lost its test command"
    ci = (ROOT / ".ci" / "run").read_text()
    assert listed[0].replace("bash .ci/setup && ", "") in ci


# -- the working directory ---------------------------------------------------------------

@pytest.fixture(scope="module")
def merl_server(tmp_path_factory):
    """A local MERL mirror serving pink-felt.binary (a Lambert + GGX table)."""
    from brdfkit.measured import MeasuredBRDF, write_table
    from brdfkit.models import make_model

    root = tmp_path_factory.mktemp("merl-mirror")
    felt = make_model("lambert+ggx", {"albedo": "0.6,0.2,0.3", "alpha": 0.5, "eta": 1.5})
    write_table(MeasuredBRDF.sampled(felt), root / "pink-felt.binary")
    httpd = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(_QuietHandler, directory=str(root)))
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.shutdown()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def user_cache(tmp_path_factory, merl_server):
    """A user cache where ``brdfkit fetch merl pink-felt`` has been run; the tables brdfkit
    computes at first use (``tables/``) are this machine's, so that no command recomputes
    one the suite has made (the He-Torrance series, the Kulla-Conty albedos)."""
    from brdfkit.files import tables_dir
    from brdfkit.measured.fetch import fetch_merl

    cache = tmp_path_factory.mktemp("user-cache")
    shared = tables_dir()
    shared.mkdir(parents=True, exist_ok=True)
    (cache / "tables").symlink_to(shared, target_is_directory=True)
    fetch_merl("pink-felt", merl_server, cache, progress=False)
    return cache


@pytest.fixture
def workdir(tmp_path):
    return users_directory(tmp_path)


def users_directory(tmp_path: Path) -> Path:
    """What a user's directory holds: a clone's measurements, examples and shipped fits,
    and the files the README's commands take as their own."""
    import trimesh

    from brdfkit.geometry import spherical_to_cartesian
    from brdfkit.measured.alta import write_alta
    from brdfkit.measured.table import MeasuredBRDF
    from brdfkit.spectral import Bands

    for name in ("measurements", "examples"):
        (tmp_path / name).symlink_to(ROOT / name)
    for fits in (ROOT / "reports" / "measurements").glob("*/fits"):
        shutil.copytree(fits, tmp_path / fits.relative_to(ROOT))
    (tmp_path / "docs" / "images").mkdir(parents=True)
    np.savetxt(tmp_path / "pairs.csv", [[30, 0, 30, 180], [45, 0, 20, 90], [10, 0, 60, 0]],
               delimiter=",", header="theta_i,phi_i,theta_o,phi_o", comments="", fmt="%g")
    # an ALTA file of f cos θo without #PARAM_OUT (as the CEA tape's): a grey Lambert
    t_i, t_o, p_o = np.meshgrid(np.radians([0, 30, 60]), np.radians([10, 40, 70]),
                                np.radians([0, 90, 180, 270]), indexing="ij")
    wi = spherical_to_cartesian(t_i.ravel(), 0.0 * t_i.ravel())
    wo = spherical_to_cartesian(t_o.ravel(), p_o.ravel())
    grey = MeasuredBRDF.from_samples(wi, wo, np.full((wi.shape[0], 1), 0.4 / np.pi),
                                     Bands.wavelengths([550.0]))
    write_alta(grey, tmp_path / "tape.dat", param_out="INV_STERADIAN_COSINE_FACTOR")
    text = (tmp_path / "tape.dat").read_text()
    (tmp_path / "tape.dat").write_text(re.sub(r"(?m)^#PARAM_OUT.*\n", "", text))
    trimesh.creation.icosphere(subdivisions=2).export(tmp_path / "bunny.obj")
    return tmp_path


def environment(user_cache, merl_server) -> dict:
    from brdfkit.files import cache_root

    env = dict(os.environ, BRDFKIT_CACHE_DIR=str(user_cache), BRDFKIT_MERL_URL=merl_server,
               MPLBACKEND="Agg", PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    # compiled kernels and Mitsuba's probe stay in this machine's cache: a fresh one would
    # recompile every kernel in every command
    env.setdefault("NUMBA_CACHE_DIR", str(cache_root() / "numba"))
    # a command takes one core, as each of the test workers does (brdfkit.parallel): the
    # kernels' one-thread copies, which the rest of the suite compiles too
    env.setdefault("NUMBA_NUM_THREADS", "1")
    env.pop("BRDFKIT_PROGRESS", None)
    return env


# -- running them ------------------------------------------------------------------------

@pytest.mark.parametrize("heading, block", SH,
                         ids=[f"sh{i}-{h[:24]}" for i, (h, _) in enumerate(SH)])
def test_shell_block_runs(heading, block, workdir, user_cache, merl_server):
    env = environment(user_cache, merl_server)
    port = free_port()
    background = []
    try:
        for command in commands(block):
            if command in SKIPPED:
                continue
            line = localized(command, port)
            if line.startswith("dask "):
                background.append(_start(line, workdir, env))
                if line.startswith("dask scheduler"):
                    _wait_for_port(port)
            elif line.startswith("brdfkit explore"):
                _serve_then_interrupt(line, workdir, env, port)
            else:
                _run(line, workdir, env)
    finally:
        for process in background:
            os.killpg(process.pid, signal.SIGTERM)
            process.wait(30)


@pytest.mark.parametrize("heading, block", PYTHON, ids=[f"py{i}-{h[:24]}" for i, (h, _) in
                                                        enumerate(PYTHON)])
def test_python_block_runs(heading, block, workdir, user_cache, merl_server):
    _run_args([sys.executable, "-c", block], workdir, environment(user_cache, merl_server),
              "the Python block")


def _run(line: str, cwd: Path, env: dict) -> None:
    _run_args(["bash", "-o", "pipefail", "-c", line], cwd, env, line)
    for out in re.findall(r"--out (\S+)", line):
        assert (cwd / out).exists(), f"{line}: wrote no {out}"


def _run_args(args, cwd, env, what) -> None:
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=TIMEOUT)
    assert done.returncode == 0, f"{what}: exit {done.returncode}\n{done.stderr[-3000:]}"
    assert "Traceback" not in done.stderr, f"{what}:\n{done.stderr[-3000:]}"


def _start(line, cwd, env):
    return subprocess.Popen(["bash", "-c", f"exec {line}"], cwd=cwd, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)


def _wait_for_port(port: int, timeout: float = 60.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise AssertionError(f"nothing listens on port {port} after {timeout} s")


def _serve_then_interrupt(line, cwd, env, port) -> None:
    """``explore`` serves until Ctrl-C: the page must load, and SIGINT end it with 0."""
    process = subprocess.Popen(["bash", "-c", f"exec {line}"], cwd=cwd, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    try:
        _wait_for_port(port, TIMEOUT / 2)
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=90) as page:
            assert page.status == 200 and b"<html" in page.read().lower()
    finally:
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=60)
    assert process.returncode == 0, f"{line}: exit {process.returncode}\n{err[-3000:]}"
    assert "Traceback" not in err, err[-3000:]
