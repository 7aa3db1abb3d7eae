"""3-D lobes (pyvista, offscreen EGL): mesh radii against f cos θo computed here, PNGs, CLI."""

import numpy as np
import pytest
from matplotlib.image import imread

from brdfkit.cli import main
from brdfkit.errors import BRDFKitError
from brdfkit.geometry.vectors import spherical_to_cartesian
from brdfkit.models import make_model
from brdfkit.spectral.bands import Bands

pytest.importorskip("pyvista")
from brdfkit.plots.lobes import lobe_mesh, plot_lobe  # noqa: E402

Y = np.array([0.2126, 0.7152, 0.0722])


@pytest.mark.parametrize("cosine", [True, False])
def test_lobe_vertex_radii_are_f_cos_theta(cosine):
    model = make_model("blinn-phong", {"n": 200})
    wi = spherical_to_cartesian(np.radians(35), np.radians(20))
    mesh = lobe_mesh(model, wi, cosine=cosine, resolution=np.radians(2))
    points = np.asarray(mesh.points)
    r = np.linalg.norm(points, axis=1)
    wo = points[r > 1e-9] / r[r > 1e-9, None]
    expected = model.eval(wi, wo, Bands.rgb()) @ Y * (wo[:, 2] if cosine else 1)
    # the horizon row is evaluated 1e-6 rad above the horizon (f = 0 exactly on it): atol
    np.testing.assert_allclose(r[r > 1e-9], expected, rtol=1e-6, atol=2e-6 * r.max())
    np.testing.assert_allclose(np.asarray(mesh["value"]), r, rtol=1e-9, atol=1e-12)
    # the farthest vertex is near the mirror direction (θ = 35°, φ = 200°)
    far = points[np.argmax(r)] / r.max()
    assert np.degrees(np.arccos(far @ spherical_to_cartesian(np.radians(35), np.radians(200))))\
        < 6
    assert mesh.dimensions[:2] == (46, 181)


def test_lobe_png_overlay(offscreen, tmp_path):
    out = tmp_path / "lobe.png"
    plot_lobe([make_model("ward"), make_model("blinn-phong")],
              spherical_to_cartesian(np.radians(40), 0.0), out=out, window_size=(400, 300),
              resolution=np.radians(3))
    image = imread(out)
    assert image.shape[:2] == (300, 400)
    assert image[..., :3].reshape(-1, 3).std(axis=0).max() > 0.05  # not all one colour
    assert [p.name for p in tmp_path.iterdir()] == ["lobe.png"]


def test_lobe_returns_a_plotter_a_notebook_shows(offscreen):
    wi = spherical_to_cartesian(np.radians(40), 0.0)
    plotter = plot_lobe(make_model("ward"), wi, window_size=(160, 120), resolution=np.radians(6))
    try:
        png = plotter._repr_png_()  # what IPython shows for the cell's value
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
    finally:
        plotter.close()


def test_lobe_image_arrays_differ_between_sources(offscreen, tmp_path):
    wi = spherical_to_cartesian(np.radians(40), 0.0)
    options = {"window_size": (160, 120), "resolution": np.radians(6), "image": True}
    out = tmp_path / "ward.png"
    ward = plot_lobe(make_model("ward"), wi, out=out, **options)
    lambert = plot_lobe(make_model("lambert"), wi, **options)
    assert ward.shape == lambert.shape == (120, 160, 3) and ward.dtype == np.uint8
    different = np.any(np.abs(ward.astype(int) - lambert) > 8, axis=-1)
    assert different.mean() > 0.02  # a glossy lobe against a half-sphere
    np.testing.assert_array_equal(np.round(imread(out)[..., :3] * 255), ward)  # out: the same


def test_lobe_bad_input(tmp_path):
    with pytest.raises(BRDFKitError, match="above the horizon"):
        plot_lobe(make_model("ward"), np.array([0.0, 0.0, -1.0]), out=tmp_path / "x.png")
    with pytest.raises(BRDFKitError, match="at most two"):
        plot_lobe([make_model("ward")] * 3, np.array([0.0, 0.0, 1.0]), out=tmp_path / "x.png")


def test_cli_lobe_with_a_measured_table(offscreen, ward_table, tmp_path, capsys):
    from brdfkit.measured import write_table

    table = tmp_path / "ward.binary"
    write_table(ward_table, table)
    out = tmp_path / "lobe.png"
    assert main(["lobe", str(table), "--wi", "30,0", "--compare", "ward", "--no-cosine",
                 "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    image = imread(out)
    assert image.shape[:2] == (720, 900) and image.std() > 0


def test_cli_lobe_errors(tmp_path, capsys, monkeypatch):
    assert main(["lobe", "ward", "--wi", "30,0"]) == 2
    assert "lobe needs --out" in capsys.readouterr().err
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["lobe", "ward", "--wi", "30,0", "--show"]) == 2
    assert "--show needs a display" in capsys.readouterr().err
    with pytest.raises(BRDFKitError, match=r"^show=True needs a display") as e:  # the library
        plot_lobe([make_model("ward")], np.array([0.0, 0.0, 1.0]), show=True)  # names no flag
    assert "--" not in str(e.value)


def small_table(path):
    """A CSV measured at θi = 0, 20, 40, 60° (φi = 0), 9 × 24 bins each: Blinn-Phong."""
    from brdfkit.measured import MeasuredBRDF, write_table

    theta_o, phi_o = np.meshgrid(np.arange(5, 90, 10), np.arange(0, 360, 15))
    wo = spherical_to_cartesian(np.radians(theta_o.ravel()), np.radians(phi_o.ravel()))
    wi = np.concatenate([np.broadcast_to(spherical_to_cartesian(np.radians(t), 0.0), wo.shape)
                         for t in (0, 20, 40, 60)])
    wo = np.tile(wo, (4, 1))
    model = make_model("blinn-phong", {"n": 40})
    write_table(MeasuredBRDF.from_samples(wi, wo, model.eval(wi, wo, Bands.rgb()), Bands.rgb()),
                path)
    return path


def test_cli_lobe_warns_when_a_table_lacks_the_incidence(offscreen, tmp_path, capsys,
                                                        monkeypatch):
    import json

    import brdfkit.plots.lobes as lobes

    calls = []

    def small_plot(*args, **kwargs):  # the CLI's call, drawn small and coarse
        calls.append(kwargs)
        return plot_lobe(*args, **{**kwargs, "window_size": (200, 160),
                                   "resolution": np.radians(6)})

    monkeypatch.setattr(lobes, "plot_lobe", small_plot)
    table, out = small_table(tmp_path / "t.csv"), tmp_path / "lobe.png"
    argv = ["lobe", "lambert", "-p", "albedo=0.5", "--compare", str(table), "--out", str(out),
            "--json"]
    assert main([*argv, "--wi", "45,0"]) == 0
    captured = capsys.readouterr()
    assert captured.err == (f"brdfkit: warning: {table} holds incidences θi = 0, 20, 40, 60° at "
                            f"φi = 0°; the nearest, θi = 40°, is drawn\n")
    summary = json.loads(captured.out)
    assert summary["out"] == str(out) and imread(out).std() > 0
    assert summary["wi_deg"] == [45.0, 0.0]
    lam, tab = summary["sources"]
    assert lam["source"] == "lambert" and lam["drawn_wi_deg"] == [45.0, 0.0]
    assert lam["peak"] == pytest.approx(0.5 / np.pi) and lam["peak_wo_deg"][0] == 0  # ρ/π cos θo
    assert tab["source"] == str(table) and tab["drawn_wi_deg"] == [40.0, 0.0]
    assert tab["peak_wo_deg"] == pytest.approx([40, 180], abs=10)  # the 40° mirror direction
    # the picture: the table drawn at 40°, and its label says so
    np.testing.assert_allclose(calls[0]["source_wi"][1], spherical_to_cartesian(np.radians(40), 0))
    assert calls[0]["labels"][1] == "t.csv: its nearest incidence, theta_i = 40 deg"
    # an incidence the table holds: no warning, the table drawn there
    assert main([*argv, "--wi", "40,0"]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and calls[1]["source_wi"] == [None, None]
    assert json.loads(captured.out)["sources"][1]["drawn_wi_deg"] == [40.0, 0.0]


@pytest.mark.parametrize("kind", ["slice", "polar"])
def test_cli_slices_warn_and_draw_a_table_at_its_nearest_incidences(tmp_path, capsys,
                                                                    monkeypatch, kind):
    import brdfkit.plots as plots
    from brdfkit.measured import read_table
    from brdfkit.plots.slices import slice_values

    calls = []
    name = "slice_plot" if kind == "slice" else "polar_plot"
    original = getattr(plots, name)

    def recorded(*args, **kwargs):
        calls.append(kwargs)
        return original(*args, **kwargs)

    monkeypatch.setattr(plots, name, recorded)
    table, out = small_table(tmp_path / "t.csv"), tmp_path / "s.png"
    argv = ["plot", kind, "lambert", "--compare", str(table), "--out", str(out)]
    assert main([*argv, "--theta-i", "20,45,70"]) == 0
    err = capsys.readouterr().err
    assert err == (f"brdfkit: warning: {table} holds incidences θi = 0, 20, 40, 60° at φi = 0°; "
                   f"the nearest are drawn: θi = 40° for θi = 45°; θi = 60° for θi = 70°\n")
    lam, tab = calls[0]["source_theta_i"]
    assert lam == [None, None, None]
    assert tab[0] is None and np.degrees(tab[1:]) == pytest.approx([40, 60])
    figure = original([make_model("lambert"), read_table(table)], np.radians([20, 45, 70]),
                      source_theta_i=[None, [None, np.radians(40), np.radians(60)]])
    lines = figure.axes[0].get_lines()
    assert [line.get_label() for line in lines][3:] == [
        "θi = 20°, t.csv", "θi = 45°, t.csv (drawn at its nearest, 40°)",
        "θi = 70°, t.csv (drawn at its nearest, 60°)"]
    # the 45° line is the table's 40° slice
    np.testing.assert_allclose(lines[4].get_ydata(),
                               slice_values(read_table(table), np.radians(40))[1])
    assert imread(out).std() > 0
    # incidences the table holds: no warning
    assert main([*argv, "--theta-i", "0,40"]) == 0
    assert capsys.readouterr().err == ""
