"""Long CSV round trips and errors; the CLI (info, convert, eval, check) with tables.

Expected values: a Lambert/Blinn-Phong model evaluated directly (the table was
written from it), and the Lambert albedo ρ (closed form).
"""

import json

import numpy as np
import pytest

from brdfkit.cli import main
from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write
from brdfkit.geometry import uniform_hemisphere
from brdfkit.measured import MeasuredBRDF, formats, read_table, write_table
from brdfkit.models import make_model
from brdfkit.spectral.bands import Bands

HEADER = "theta_i,phi_i,theta_o,phi_o,R,G,B\n"


def samples(n=300, seed=5):
    """n (wi, wo) pairs uniform on the hemisphere."""
    u = np.random.default_rng(seed).random((2, n, 2))
    return uniform_hemisphere(u[0])[0], uniform_hemisphere(u[1])[0]


@pytest.mark.parametrize("bands", ["rgb", "450,550,650"])
def test_csv_round_trip(tmp_path, bands):
    wi, wo = samples()
    bands = Bands.parse(bands)
    model = make_model("blinn-phong")
    table = MeasuredBRDF.from_samples(wi, wo, model.eval(wi, wo, bands), bands,
                                      metadata={"license": "CC0", "provenance": {"by": "test"}})
    write_table(table, tmp_path / "t.csv")
    back = read_table(tmp_path / "t.csv")
    assert back.bands == bands and back.metadata["license"] == "CC0"
    assert np.array_equal(back.values, table.values)  # 17 digits: exact
    np.testing.assert_allclose(back.wi, wi, atol=1e-13)
    np.testing.assert_allclose(back.eval(wi, wo, bands), table.values, rtol=1e-15)


@pytest.mark.parametrize("text, message", [
    ("theta_i,phi_i,theta_o,R,G,B\n1,2,3,4,5,6\n", r"line 1: missing column\(s\) phi_o"),
    (HEADER + "10,0,10,180,0.1,0.2,0.3\n10,0,20,180,0.1,nan,0.3\n",
     "line 3: column g is not a finite number"),
    ("# comment\n" + HEADER + "10,0,10,180,0.1,0.2,0.3\n", None),
])
def test_csv_errors(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    if message is None:
        assert read_table(path).values.shape == (1, 3)
        return
    with pytest.raises(BRDFKitError, match=message) as e:
        read_table(path)
    assert str(e.value).startswith(f"{path}: ") and "\n" not in str(e.value)


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_info_convert_eval(tmp_path, capsys):
    table = MeasuredBRDF.sampled(make_model("lambert", {"albedo": 0.5}))
    src = tmp_path / "lambert.binary"
    write_table(table, src)
    code, out, err = run(capsys, "info", src, "--json")
    info = json.loads(out)
    assert code == 0 and info["format"] == "merl" and info["coverage"] == 1.0
    for a in info["albedo"]:
        # ρ (closed form); bins straddling the horizon were sampled below it (0): 1e-5
        np.testing.assert_allclose(a["values"], 0.5, rtol=1e-5)
    assert run(capsys, "convert", src, tmp_path / "copy.binary")[0] == 0
    for path in (src, tmp_path / "copy.binary"):
        code, out, err = run(capsys, "eval", path, "--wi", "30,0", "--wo", "40,90", "--json")
        assert code == 0
        np.testing.assert_allclose(json.loads(out)["values"], [[0.5 / np.pi] * 3], rtol=1e-12)
    code, _, err = run(capsys, "eval", src, "-p", "kd=1", "--wi", "0,0", "--wo", "0,0")
    assert code == 2 and "takes no parameters" in err


def test_failed_convert_leaves_existing_file_intact(tmp_path, capsys, monkeypatch):
    src = tmp_path / "in.csv"
    src.write_text(HEADER + "10,0,10,180,0.1,0.2,0.3\n")
    out = tmp_path / "old.binary"
    out.write_bytes(b"precious")
    code, _, err = run(capsys, "convert", src, out)  # scattered -> MERL grid: refused
    assert code == 2 and "MERL .binary holds an RGB merl-halfdiff grid" in err
    assert out.read_bytes() == b"precious"

    write_table(MeasuredBRDF.sampled(make_model("lambert")), tmp_path / "g.binary")

    def fail_midway(table, path):  # the writer dies after the header
        with atomic_write(path) as f:
            f.write(b"\x5a\0\0\0")
            raise OSError(28, "No space left on device", str(path))

    monkeypatch.setitem(formats.FORMATS, ".binary",
                        formats.Format("merl", formats.read_merl, fail_midway))
    code, _, err = run(capsys, "convert", tmp_path / "g.binary", out)
    assert code == 2 and "No space left" in err
    assert out.read_bytes() == b"precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.binary", "in.csv", "old.binary"]


@pytest.mark.heavy  # 21 s: CI time; pytest -m heavy runs it
def test_cli_check_with_table(tmp_path, capsys):
    wi, wo = samples(500)
    path = tmp_path / "t.csv"
    write_table(MeasuredBRDF.from_samples(wi, wo, np.full((500, 3), 0.2), Bands.rgb()), path)
    code, out, _ = run(capsys, "check", path, "--json", "--samples", "4096")
    assert code == 0 and json.loads(out)["contradictions"] == []


def test_read_pairs_reads_the_angle_columns(tmp_path):
    """Columns by name in any order, other columns and comment lines passed over; the errors
    name the file and line."""
    from brdfkit.measured.csv import read_pairs

    path = tmp_path / "pairs.csv"
    path.write_text("# made by hand\nphi_o, Theta_I,note,theta_o,phi_i\n180,30,x,45,0\n"
                    "# a comment\n90,0,y,10,270\n")
    np.testing.assert_array_equal(read_pairs(path), [[30, 0, 45, 180], [0, 270, 10, 90]])
    path.write_text("theta_i,phi_i,theta_o,phi_o\n0,0,0,0\n# c\n0,0,inf,0\n")
    with pytest.raises(BRDFKitError, match=r"pairs.csv: line 4: column theta_o is not a finite"):
        read_pairs(path)
    path.write_text("# only a comment\n")
    with pytest.raises(BRDFKitError, match="no header line"):
        read_pairs(path)
