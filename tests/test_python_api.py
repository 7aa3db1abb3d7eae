"""The library the way Python users reach for it (issue 18): bands from sequences, arrays
and colour's SpectralShape; spectra on colour's default range in RGB; aliases as keys."""

import colour
import numpy as np
import pytest

from brdfkit import Bands, BRDFKitError, make_model

N = np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize("given", [[450, 550, 650], (450.0, 550.0, 650.0),
                                   np.array([450, 550, 650])])
def test_bands_from_sequences_and_arrays(given):
    bands = Bands.parse(given)
    np.testing.assert_array_equal(bands.wavelengths_nm, [450, 550, 650])
    f = make_model("lambert", {"albedo": 0.6}).eval(N, N, given)
    np.testing.assert_allclose(f, np.full(3, 0.6 / np.pi))


def test_bands_from_a_spectral_shape():
    bands = Bands.parse(colour.SpectralShape(380, 780, 10))
    assert len(bands) == 41 and bands.wavelengths_nm[[0, -1]].tolist() == [380, 780]


@pytest.mark.parametrize("given", [[[450, 550]], ["a", "b"], np.zeros(20_000)])
def test_bad_band_sequences_are_refused(given):
    with pytest.raises(BRDFKitError):
        Bands.parse(given)


def test_a_spectrum_on_colours_default_range_has_an_rgb_colour():
    """A flat reflectance of 0.5 on 360-780 nm is a grey of 0.5 under D65 (linear sRGB,
    white-balanced to D65): the RGB projection integrates over the part of its grid the
    spectrum covers, which holds the visible 380-780 nm."""
    flat = colour.SpectralDistribution(dict(zip(range(360, 781, 5), np.full(85, 0.5),
                                                strict=True)))
    f = make_model("lambert", {"albedo": flat}).eval(N, N, "rgb") * np.pi
    np.testing.assert_allclose(f, 0.5, atol=2e-4)
    short = colour.SpectralDistribution(dict(zip(range(400, 701, 5), np.full(61, 0.5),
                                                 strict=True)))
    with pytest.raises(BRDFKitError, match="does not cover the visible"):
        make_model("lambert", {"albedo": short}).eval(N, N, "rgb")


def test_an_alias_is_a_key_of_the_parameters():
    m = make_model("ggx", {"alpha": 0.2})
    m.params["alpha"] = 0.3
    assert (m.params["alpha_u"], m.params["alpha_v"], m.params["alpha"]) == (0.3, 0.3, 0.3)
    assert m.params.copy()["alpha"] == 0.3
    s = make_model("lambert+ggx")
    s.params["ggx.alpha"] = 0.4
    assert s.params["ggx.alpha_u"] == s.params["ggx.alpha_v"] == 0.4
    with pytest.raises(BRDFKitError, match="unknown parameter 'nope'"):
        m.params["nope"] = 1
