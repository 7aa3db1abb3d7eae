"""The explorer: controls read from the parameter declarations, parameters routed to
sources, and the page in headless Chromium (Selenium): moving a slider changes the lobe."""

import io
import json
import math
import shutil
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest

from brdfkit.errors import BRDFKitError
from brdfkit.explore import controls as ctl
from brdfkit.explore import load_sources
from brdfkit.models import make_model
from brdfkit.params import ParameterSpec

pytest.importorskip("trame")
pytest.importorskip("trame_vtk")
pytest.importorskip("trame_vuetify")


# -- controls from ParameterSpec --------------------------------------------------------
def _spec_control(spec, current):
    return ctl._control(spec, current, "k")


def test_log_parameter_slides_over_log10_of_its_bounds():
    c = _spec_control(ParameterSpec("alpha", 0.2, bounds=(0.001, 1.0), log=True), 0.2)
    assert (c.lo, c.hi) == pytest.approx((-3.0, 0.0))
    assert c.position == pytest.approx(math.log10(0.2))
    assert c.value(c.position) == pytest.approx(0.2)
    assert c.value(-1.0) == pytest.approx(0.1)
    assert c.step == pytest.approx(3.0 / ctl.STEPS)


def test_angle_in_radians_slides_in_degrees():
    c = _spec_control(ParameterSpec("sigma", 0.3, bounds=(0.0, math.pi / 2), unit="rad"), 0.3)
    assert (c.lo, c.hi) == pytest.approx((0.0, 90.0))
    assert c.position == pytest.approx(0.3 * 180 / math.pi)
    assert c.value(45.0) == pytest.approx(math.pi / 4)
    assert c.shown(45.0) == "45°"


def test_log_scale_angle_slides_over_log10_of_degrees():
    """Torrance-Sparrow's m: log-scale and in radians, so its slider is log10 of degrees."""
    c = _spec_control(ParameterSpec("m", 0.2, bounds=(1e-3, 1.0), log=True, unit="rad"), 0.2)
    assert (c.lo, c.hi) == pytest.approx((math.log10(math.degrees(1e-3)), math.log10(57.29578)))
    assert c.position == pytest.approx(math.log10(math.degrees(0.2)))
    assert c.value(1.0) == pytest.approx(math.radians(10.0))
    assert c.shown(1.0) == "10°"
    assert "[deg]" in c.label and "(log)" in c.label


def test_choices_are_a_dropdown_and_unbounded_sides_are_closed():
    c = _spec_control(ParameterSpec("form", "full", choices=("full", "qualitative")), "full")
    assert c.choices == ("full", "qualitative") and c.value("qualitative") == "qualitative"
    c = _spec_control(ParameterSpec("x", 2.0), 2.0)
    assert (c.lo, c.hi) == pytest.approx((2.0 - 20.0, 2.0))  # span 10 × |2|, hi from lo
    assert math.isfinite(c.lo) and math.isfinite(c.hi)


def test_spectral_parameter_gets_one_grey_slider_and_a_material_none():
    spec = ParameterSpec("albedo", 0.5, bounds=(0.0, 1.0), spectral=True)
    c = _spec_control(spec, spec.coerce((0.2, 0.4, 0.6)))
    assert c.position == pytest.approx(0.4) and "grey" in c.label
    ior = ParameterSpec("eta", 1.5, bounds=(0.001, 20.0), spectral=True)
    assert _spec_control(ior, ior.coerce("Au")) is None


def test_every_settable_parameter_of_a_sum_has_a_control():
    model = make_model("lambert+ggx")
    names = [c.parameter for c in ctl.parameter_controls(model, 0)]
    assert names == [s.name for s in model.specs()]
    keys = [c.key for c in ctl.parameter_controls(model, 3)]
    assert all(k.isidentifier() and k.startswith("s3p") for k in keys)


# -- parameters routed to sources -------------------------------------------------------
def test_params_go_to_the_sources_that_have_them():
    (ggx, lam), labels = load_sources(["ggx", "lambert"], {"alpha_u": 0.3, "2.albedo": 0.7})
    assert labels == ["ggx", "lambert"]
    assert ggx.params["alpha_u"] == pytest.approx(0.3)
    assert float(np.mean(lam.params["albedo"].numbers())) == pytest.approx(0.7)
    with pytest.raises(BRDFKitError, match="no SOURCE has a parameter"):
        load_sources(["lambert", "phong"], {"alpha_u": 0.3})
    with pytest.raises(BRDFKitError, match="unknown parameter 'alpha_u'; known: albedo"):
        load_sources(["lambert"], {"alpha_u": 0.3})  # one SOURCE: its own message
    with pytest.raises(BRDFKitError, match="no SOURCE 3"):
        load_sources(["ggx", "lambert"], {"3.alpha_u": 0.3})
    with pytest.raises(BRDFKitError, match="at least one SOURCE"):
        load_sources([], {})


def test_command_line_values_take_angles_in_degrees():
    (model,), _ = load_sources(["oren-nayar"], {"sigma": "20"}, command_line=True)
    assert model.params["sigma"] == pytest.approx(math.radians(20))
    (model,), _ = load_sources(["oren-nayar"], {"sigma": 0.5})  # the library's: radians
    assert model.params["sigma"] == 0.5


# -- the page in headless Chromium ------------------------------------------------------
PROBE = """
import os
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
import pyvista as pv
p = pv.Plotter(off_screen=True, window_size=(32, 32))
p.add_mesh(pv.Sphere())
assert p.screenshot(None, return_img=True).std() > 0
"""
BRDFKIT = "import sys\nfrom brdfkit.cli import main\nsys.exit(main())"


def _wait(condition, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value is not None and value is not False:
            return value
        time.sleep(0.2)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.fixture(scope="module")
def offscreen():
    """Skips where pyvista cannot render offscreen (the explorer draws its lobe so)."""
    probe = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, timeout=120)
    if probe.returncode != 0:
        pytest.skip("pyvista cannot render offscreen here (EGL)")


@pytest.fixture(scope="module")
def served(offscreen, tmp_path_factory):
    """``brdfkit explore ggx lambert --json``: (its URL, the process); the URL is the one
    line it prints on stdout once serving."""
    import select

    log = tmp_path_factory.mktemp("explore") / "stderr.txt"
    with open(log, "w") as err:
        server = subprocess.Popen([sys.executable, "-c", BRDFKIT, "explore", "ggx", "lambert",
                                   "--no-browser", "--json"],
                                  stdout=subprocess.PIPE, stderr=err, text=True)
    try:
        ready, _, _ = select.select([server.stdout], [], [], 120)
        line = server.stdout.readline() if ready else ""
        assert line, f"the explorer did not serve: {log.read_text()}"
        yield json.loads(line)["url"], server
    finally:
        server.terminate()
        server.wait(timeout=20)


def test_explore_json_prints_the_url_once_serving(served):
    """The page is there as soon as the line {"url": ...} is printed."""
    url, server = served
    assert url.startswith("http://127.0.0.1:") and server.poll() is None
    assert urllib.request.urlopen(url, timeout=90).status == 200


@pytest.fixture(scope="module")
def page(served):
    """A served explorer (ggx and lambert) open in headless Chromium."""
    pytest.importorskip("selenium")
    chromium, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if not (chromium and driver):
        pytest.skip("headless Chromium needs Debian's chromium and chromium-driver")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    url, _ = served
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                "--window-size=1400,1100"):
        options.add_argument(arg)
    browser = None
    try:
        browser = webdriver.Chrome(service=Service(driver), options=options)
        browser.get(url)
        yield browser
    finally:
        if browser is not None:
            browser.quit()


def _redraws(browser) -> int:
    """How many times the server has redrawn the page (0 until the page is up)."""
    from selenium.webdriver.common.by import By

    found = browser.find_elements(By.ID, "redraws")
    return int(found[0].get_attribute("textContent").strip() or 0) if found else 0


def _lobe_picture(browser) -> np.ndarray:
    from matplotlib.image import imread
    from selenium.webdriver.common.by import By

    png = browser.find_element(By.ID, "lobe-view").screenshot_as_png
    return imread(io.BytesIO(png), format="png")[..., :3]


def _src(browser, element_id) -> str:
    from selenium.webdriver.common.by import By

    return browser.find_element(By.ID, element_id).get_attribute("src")


def _move(browser, key: str, keys) -> str:
    """Focus the thumb of slider ``key``, press ``keys``; return its new aria-valuenow."""
    from selenium.webdriver.common.by import By

    thumb = browser.find_element(By.CSS_SELECTOR, f"#control-{key} [role=slider]")
    before = thumb.get_attribute("aria-valuenow")
    thumb.send_keys(*keys)
    return _wait(lambda: (v := thumb.get_attribute("aria-valuenow")) != before and v, 10,
                 f"slider {key} to move")


def _changed_lobe(browser, before, redraws):
    """Wait for a redraw after ``redraws`` and for the lobe picture to differ from ``before``."""
    _wait(lambda: _redraws(browser) > redraws, 30, "a redraw")

    def differs():
        now = _lobe_picture(browser)
        return now.shape == before.shape and float(np.abs(now - before).max()) > 0.1 and now
    return _wait(differs, 15, "the lobe picture to change")


@pytest.mark.slow
def test_moving_a_slider_changes_the_lobe(page):
    from selenium.webdriver.common.keys import Keys

    _wait(lambda: _redraws(page) >= 1, 60, "the first drawing")
    first = _wait(lambda: p if (p := _lobe_picture(page)).std() > 0.01 else None, 30,
                  "a lobe picture")
    # the picture is stable before anything moves
    time.sleep(1.0)
    lobe = _lobe_picture(page)
    slice_before, sphere_before = _src(page, "slice-view"), _src(page, "sphere-view")
    assert lobe.shape == first.shape

    # θi: 30° -> 60°: the lobe, the slice move; the spheres do not depend on θi
    redraws = _redraws(page)
    start = time.monotonic()
    assert _move(page, "theta_i", [Keys.ARROW_RIGHT] * 30) == "60"
    lobe_60 = _changed_lobe(page, lobe, redraws)
    elapsed = time.monotonic() - start
    assert _src(page, "slice-view") != slice_before
    assert _src(page, "sphere-view") == sphere_before
    assert elapsed < 20

    # ggx's roughness alpha_u (the first slider after its two dropdowns): the lobe and the
    # spheres change
    redraws = _redraws(page)
    _move(page, "s0p2", [Keys.ARROW_LEFT] * 40)
    _changed_lobe(page, lobe_60, redraws)
    _wait(lambda: _src(page, "sphere-view") != sphere_before, 15, "the spheres to change")


# -- the albedo curve ---------------------------------------------------------------------
def _albedo_gauss(model, theta_i, n_theta=400, n_phi=128):
    """a(θi) by Gauss-Legendre in θo and the periodic trapezoid rule in φo (luminance)."""
    from brdfkit.plots.common import channel_values
    from brdfkit.spectral.bands import Bands

    x, w = np.polynomial.legendre.leggauss(n_theta)
    theta, w_theta = (x + 1) * np.pi / 4, w * np.pi / 4
    phi = np.arange(n_phi) * 2 * np.pi / n_phi
    t, p = np.meshgrid(theta, phi, indexing="ij")
    wo = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)
    wi = np.array([np.sin(theta_i), 0.0, np.cos(theta_i)])
    f = channel_values(model.eval(wi, wo, Bands.rgb()), Bands.rgb())
    weight = (w_theta * np.sin(theta) * np.cos(theta))[:, None] * (2 * np.pi / n_phi)
    return float(np.sum(f * weight))


@pytest.mark.slow
def test_albedo_curves_match_an_independent_quadrature():
    from brdfkit.explore import views

    (ggx, lam), labels = load_sources(["ggx", "lambert"], {"2.albedo": 0.6})
    figure = views.AlbedoFigure()
    figure.recompute([ggx, lam], labels)
    assert figure.url(0.5).startswith("data:image/png;base64,")
    ggx_line, lambert_line = figure.fig.axes[0].get_lines()[:2]
    np.testing.assert_allclose(lambert_line.get_ydata(), 0.6, rtol=1e-6)  # ∫ ρ/π cos dω = ρ
    for k in (0, 10):
        theta_i = views.ALBEDO_THETA[k]
        assert ggx_line.get_ydata()[k] == pytest.approx(_albedo_gauss(ggx, theta_i), abs=1e-3)


@pytest.mark.parametrize(("argv", "message"), [
    (["explore", "nope", "--no-browser"], "unknown model 'nope'"),
    (["explore", "ggx", "--port", "70000", "--no-browser"], "--port must be 0 to 65535"),
    (["explore", "ggx", "-p", "3.alpha=0.2", "--no-browser"], "3"),
])
def test_cli_refuses_bad_input_before_serving(capsys, argv, message):
    from brdfkit.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
