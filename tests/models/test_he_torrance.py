"""He, Torrance, Sillion & Greenberg 1991 (``he-torrance``) against the paper's formulas
written out here in plain Python/numpy: the directional-diffuse term with G from the s, p
vectors of Eq. 76, the effective roughness of Eqs. 80-83 by root bracketing, the shadowing of
Eqs. 24-25 (with the errata's exponential), D of Eqs. 78-79 summed term by term far past
convergence, and the exact Fresnel reflectance in complex arithmetic; the series against a
long plain-Python sum; the smooth (σ0 → 0) and rough (g → ∞, the Beckmann microfacet BRDF)
limits; reciprocity; the energy of the spike plus the lobe of a gently sloped conductor; and
the sampler (chi-square at 0/45/80°, Monte Carlo albedo against quadrature).
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from brdfkit import make_model
from brdfkit.checks.energy import albedo_mc, albedo_quadrature
from brdfkit.checks.sampling import chi2_test
from brdfkit.models import he_torrance as he
from brdfkit.spectral.bands import Bands
from brdfkit.spectral.optical import complex_ior_on

RGB_UM = (0.645, 0.526, 0.444)


def direction(theta, phi=0.0):
    return np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])


def pairs(n, seed, zmin=0.05, spread=None):
    """n random upper-hemisphere pairs; with ``spread``, wo near wi's mirror direction."""
    rng = np.random.default_rng(seed)

    def upper(m):
        z = rng.uniform(zmin, 1, m)
        phi = rng.uniform(0, 2 * np.pi, m)
        r = np.sqrt(1 - z * z)
        return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)

    wi = upper(n)
    if spread is None:
        return wi, upper(n)
    wo = wi * np.array([-1.0, -1.0, 1.0]) + rng.normal(scale=spread, size=wi.shape)
    wo[:, 2] = np.maximum(wo[:, 2], zmin)
    return wi, wo / np.linalg.norm(wo, axis=-1, keepdims=True)


# --- the paper's formulas, written out -----------------------------------------------------
def long_log_series(g, b):
    """ln Σ_{m≥1} g^m e^{-g}/(m! m) e^{-b/m} in plain Python: every term from the peak
    outward, each relative to the peak term by exact sums of logs (no large cancelling
    magnitudes), until the terms are e^-80 below the peak on both sides."""
    lg = math.log(g)
    m0 = 1
    while lg + math.log(m0) - 2 * math.log(m0 + 1) + b / (m0 * (m0 + 1)) >= 0:
        m0 += 1
    peak = m0 * lg - g - math.lgamma(m0 + 1) - math.log(m0) - b / m0
    rel, acc, m = [0.0], 0.0, m0
    while True:
        m += 1
        acc += lg - math.log(m)
        rel.append(acc - math.log(m / m0) - b / m + b / m0)
        if rel[-1] < -80 and m > m0 + 5:
            break
    acc, m = 0.0, m0
    while m > 1:
        acc += math.log(m) - lg
        m -= 1
        rel.append(acc - math.log(m / m0) - b / m + b / m0)
        if rel[-1] < -80:
            break
    return peak + math.log(math.fsum(math.exp(t) for t in rel))


def fresnel_exact(cos_t, n, k):
    """Unpolarized (|r_s|² + |r_p|²)/2 of N = n + ik from air, in complex arithmetic."""
    eta = complex(n, k)
    sin2 = 1 - cos_t * cos_t
    cos_tr = np.sqrt(1 - sin2 / eta**2 + 0j)
    rs = (cos_t - eta * cos_tr) / (cos_t + eta * cos_tr)
    rp = (eta * cos_t - cos_tr) / (eta * cos_t + cos_tr)
    return 0.5 * (abs(rs) ** 2 + abs(rp) ** 2)


def tan_of(c):
    return math.sqrt(1 - c * c) / c


def shadow_paper(c, sigma0, tau):
    """Eq. 24 with Eq. 25 as corrected in the errata (the exponential restored), for
    cos θ = c."""
    if c == 1:
        return 1.0
    a = tau / (2 * sigma0 * tan_of(c))
    lam = 0.5 * (2 * sigma0 * tan_of(c) / (math.sqrt(math.pi) * tau) * math.exp(-a * a)
                 - math.erfc(a))
    return (1 - 0.5 * math.erfc(a)) / (lam + 1)


def sigma_paper(ci, cr, sigma0, tau):
    """Eqs. 80-83: σ = σ0 (1 + z0²/σ0²)^-1/2, √(π/2) z0 = (σ0/4)(K_i + K_r) e^{-z0²/2σ0²},
    K = tan θ erfc(τ / (2σ0 tan θ)), z0 bracketed by brentq (cosines ci, cr)."""
    def k_of(c):
        return 0.0 if c == 1 else tan_of(c) * math.erfc(tau / (2 * sigma0 * tan_of(c)))

    ks = k_of(ci) + k_of(cr)
    if ks == 0:
        return sigma0
    z0 = brentq(lambda z: math.sqrt(math.pi / 2) * z
                - sigma0 / 4 * ks * math.exp(-z * z / (2 * sigma0**2)),
                0.0, 50 * sigma0, xtol=1e-16 * sigma0, rtol=1e-15)
    return sigma0 / math.sqrt(1 + (z0 / sigma0) ** 2)


def dd_paper(wi, wo, lam, n, k, sigma0, tau):
    """ρ_dd = F S G D / (π cos θi cos θr) of the appendix, pair by pair, band by band."""
    nrm = np.array([0.0, 0.0, 1.0])
    out = np.zeros((len(wi), len(lam)))
    for j, (a, b) in enumerate(zip(wi, wo, strict=True)):
        k_i, k_r = -a, b  # the incident wave travels toward the surface
        s_i = np.cross(k_i, nrm) / np.linalg.norm(np.cross(k_i, nrm))
        s_r = np.cross(k_r, nrm) / np.linalg.norm(np.cross(k_r, nrm))
        p_i, p_r = np.cross(s_i, k_i), np.cross(s_r, k_r)
        v = k_r - k_i
        geo = ((v @ v / v[2]) ** 2 * ((s_r @ k_i) ** 2 + (p_r @ k_i) ** 2)
               * ((s_i @ k_r) ** 2 + (p_i @ k_r) ** 2) / np.linalg.norm(np.cross(k_r, k_i)) ** 4)
        sigma = sigma_paper(a[2], b[2], sigma0, tau)
        shadow = shadow_paper(a[2], sigma0, tau) * shadow_paper(b[2], sigma0, tau)
        h = (a + b) / np.linalg.norm(a + b)
        for c, wl in enumerate(lam):
            vv = 2 * math.pi / wl * v  # the wave-vector difference (Eq. 84)
            g = (2 * math.pi * sigma / wl * (a[2] + b[2])) ** 2  # Eq. 79
            series = math.exp(long_log_series(g, (vv[0] ** 2 + vv[1] ** 2) * tau**2 / 4))
            d = math.pi**2 * tau**2 / (4 * wl**2) * series  # Eq. 78
            f = fresnel_exact(a @ h, n[c], k[c])
            out[j, c] = f * shadow * geo * d / (math.pi * a[2] * b[2])
    return out


@pytest.mark.parametrize("sigma0,tau,n,k", [(0.18, 3.0, (1.5, 1.5, 1.5), (0, 0, 0)),
                                           (0.05, 8.0, (0.2, 0.5, 1.1), (3.1, 2.5, 1.9)),
                                           (1.2, 10.0, (2.3, 2.4, 2.5), (0.1, 0, 0))])
def test_lobe_is_the_paper_formula(sigma0, tau, n, k):
    """The exact series to 2e-8, the tabulated one (the default) to its 1e-6 (and 0 where S
    < e^-200), in float64 and (the tabulated one) float32 directions."""
    wi, wo = pairs(12, 1)
    wm, wn = pairs(12, 2, spread=0.05)
    wi, wo = np.concatenate([wi, wm]), np.concatenate([wo, wn])
    expected = dd_paper(wi, wo, RGB_UM, n, k, sigma0, tau)
    assert np.count_nonzero(expected > 1e-3) > 5
    for series, rtol, atol in (("exact", 2e-8, 1e-300), ("table", 1.2e-6, 1e-50)):
        model = make_model("he-torrance", {"sigma0": sigma0, "tau": tau, "eta": list(n),
                                           "k": list(k), "ks": 1.0, "kd": 0.0,
                                           "series": series})
        np.testing.assert_allclose(model.eval(wi, wo), expected, rtol=rtol, atol=atol)
    single = model.eval(wi.astype(np.float32), wo.astype(np.float32))
    assert single.dtype == np.float32
    expected = dd_paper(wi.astype(np.float32).astype(float), wo.astype(np.float32).astype(float),
                        RGB_UM, n, k, sigma0, tau)
    np.testing.assert_allclose(single, expected, rtol=2e-6, atol=1e-30)


def test_uniform_diffuse_and_scale():
    wi, wo = pairs(20, 3)
    base = make_model("he-torrance", {"kd": 0.0, "ks": 1.0}).eval(wi, wo)
    model = make_model("he-torrance", {"kd": [0.1, 0.2, 0.3], "ks": [2.0, 0.5, 1.0]})
    np.testing.assert_allclose(model.eval(wi, wo), np.array([0.1, 0.2, 0.3]) / np.pi
                               + base * [2.0, 0.5, 1.0], rtol=1e-13)


def test_rgb_channels_are_taken_at_the_stated_wavelengths():
    wi, wo = pairs(30, 4, spread=0.2)
    for series in ("table", "exact", "westin"):
        model = make_model("he-torrance", {"kd": 0.1, "sigma0": 0.3, "tau": 6.0,
                                           "eta": 1.6, "series": series})
        rgb = model.eval(wi, wo, "rgb")
        grid = model.eval(wi, wo, Bands.wavelengths([444.0, 526.0, 645.0]))
        np.testing.assert_allclose(rgb, grid[:, ::-1], rtol=1e-12)


def test_material_index():
    wi, wo = pairs(20, 5, spread=0.2)
    nk = complex_ior_on("Au", Bands.rgb())
    named = make_model("he-torrance", {"eta": "Au"})
    explicit = make_model("he-torrance", {"eta": list(nk.real), "k": list(nk.imag)})
    np.testing.assert_allclose(named.eval(wi, wo), explicit.eval(wi, wo), rtol=1e-13)
    assert named.unused_parameters(dict(named.params.items())) == ("k",)
    assert named.meaningful_fresnel(dict(named.params.items())) == ({}, "")
    plain = make_model("he-torrance")
    assert plain.meaningful_fresnel(dict(plain.params.items()), "Cu")[0] == {"eta": "Cu",
                                                                            "k": 0.0}
    assert plain.meaningful_fresnel(dict(plain.params.items()))[0] == {"k": 0.0}


# --- the series ---------------------------------------------------------------------------
def series_grid():
    rng = np.random.default_rng(9)
    g = np.concatenate([10 ** rng.uniform(-6, 5, 700), [1e-6, 0.5, 17.9, 30.0, 44.0, 2e3]])
    b = np.concatenate([np.where(rng.random(700) < 0.2, 0.0, 10 ** rng.uniform(-3, 7, 700)),
                        [0.0, 3.0, 0.0, 900.0, 5.0, 4e6]])
    return g, b


def test_series_against_the_long_sum():
    g, b = series_grid()
    want = np.array([long_log_series(x, y) for x, y in zip(g, b, strict=True)])
    live = want > he.LOG_ZERO + 20
    assert live.sum() > 500
    for compiled in (True, False):
        got = he.log_series(g, b, compiled=compiled)
        assert np.all(np.isfinite(got[live]))
        assert np.max(np.abs(got[live] - want[live])) < 2e-9  # relative error of the sum
        assert np.all((got[~live] == -np.inf) | (np.abs(got[~live] - want[~live]) < 1e-6))


def test_series_truncation_honours_its_tolerance():
    """Summed directly (the summand's peak below m = 30) with a loose tolerance, the
    neglected terms are at most that fraction of the sum, and not far less."""
    rng = np.random.default_rng(12)
    g, b = 10 ** rng.uniform(-3, 1.3, 300), 10 ** rng.uniform(-2, 3, 300)
    direct = np.log(g) - he._PSI_SWITCH - 1 / 30 + b / 900 < 0
    g, b = g[direct], b[direct]
    want = np.array([long_log_series(x, y) for x, y in zip(g, b, strict=True)])
    for compiled in (True, False):
        err = want - he.log_series(g, b, tol=1e-6, compiled=compiled)
        assert np.all(err >= -1e-13) and np.all(err <= 1e-6) and np.max(err) > 1e-8


def test_compiled_and_numpy_forms_agree():
    rng = np.random.default_rng(13)
    g, b = 10 ** rng.uniform(-5, 5, 20000), 10 ** rng.uniform(-3, 7, 20000)
    a, c = he.log_series(g, b, compiled=True), he.log_series(g, b, compiled=False)
    assert np.array_equal(np.isfinite(a), np.isfinite(c))
    np.testing.assert_allclose(a[np.isfinite(a)], c[np.isfinite(c)], rtol=0, atol=1e-11)
    g3, b3 = g[:6000].reshape(-1, 3) / 1e3, b[:6000].reshape(-1, 3)
    a, c = he.log_westin_series(g3, b3, True), he.log_westin_series(g3, b3, False)
    np.testing.assert_allclose(np.exp(a), np.exp(c), rtol=1e-11, atol=0)
    a = he.log_series_table(g, b, compiled=True)
    c = he.log_series_table(g, b, compiled=False)
    assert np.array_equal(np.isfinite(a), np.isfinite(c)) and np.isfinite(a).mean() > 0.3
    np.testing.assert_allclose(a[np.isfinite(a)], c[np.isfinite(c)], rtol=0, atol=1e-11)
    for params in ({}, {"sigma0": 0.06, "tau": 28.0}, {"sigma0": 3.0, "tau": 20.0},
                   {"series": "exact"}, {"series": "exact", "sigma0": 3.0, "tau": 20.0},
                   {"series": "westin", "sigma0": 0.4, "tau": 20.0}):
        wi, wo = pairs(3000, 14)
        wm, wn = pairs(3000, 15, spread=0.03)
        wi, wo = np.concatenate([wi, wm]), np.concatenate([wo, wn])
        p = make_model("he-torrance", params)._resolve(
            dict(make_model("he-torrance", params).params.items()), Bands.rgb())
        args = (wi, wo, np.array(RGB_UM), p["eta"], p["k"], p["sigma0"], p["tau"],
                p["series"])
        fast, readable = he.lobe(*args, compiled=True), he.lobe(*args, compiled=False)
        np.testing.assert_allclose(fast, readable, rtol=1e-11, atol=0)


def test_table_is_the_series_to_1e_6():
    """The tabulated series (the default) against the exact one: within 1e-6 of ln S where
    ln S >= -200 on the grid (x = ln g in [-12, 12.5], y = √(b/(1 + g)) up to 48, both
    pieces of y and their joint, and nodes); 0 beyond y = 48, where the exact S is below
    the table's bound (at most e^-200); the exact series off the grid's x."""
    rng = np.random.default_rng(23)
    x = np.concatenate([rng.uniform(-12, 12.5, 40000), rng.uniform(-12, 12.5, 2000),
                        np.round(rng.uniform(-12, 12.5, 2000) / 0.05) * 0.05])
    y = np.concatenate([rng.uniform(0, 48, 20000), rng.uniform(0, 10, 20000),
                        rng.uniform(9.9, 10.1, 2000), np.round(rng.uniform(0, 48, 2000) / 0.05)
                        * 0.05])
    g = np.exp(x)
    b = y * y * (1 + g)
    exact = he.log_series(g, b)
    got = he.log_series_table(g, b)
    live = exact >= -200
    assert live.mean() > 0.5
    assert np.max(np.abs(got[live] - exact[live])) < 1e-6
    assert np.all(got[~live] < -190)
    _, meta = he.series_table()
    assert meta[11] < -200
    far = rng.uniform(48.01, 200, 500)
    gx = np.exp(rng.uniform(-12, 12.5, 500))
    assert np.all(he.log_series_table(gx, far**2 * (1 + gx)) == -np.inf)
    assert np.all(he.log_series(gx, far**2 * (1 + gx)) < meta[11])
    off = np.exp(np.concatenate([rng.uniform(-16, -12.01, 200), rng.uniform(12.51, 14, 50)]))
    bo = rng.uniform(0, 30, 250) ** 2 * (1 + off)
    for compiled in (True, False):
        np.testing.assert_array_equal(he.log_series_table(off, bo, compiled),
                                      he.log_series(off, bo, compiled=compiled))


def test_westin_series_is_its_definition():
    """64 terms while the least g of the pair's bands is at most 19, Beckmann's rough limit
    e^{-b/g}/g beyond 18, blended linearly in between (bbm he.h, he_eq78::Westin)."""
    g = np.array([[0.5, 0.8, 1.1], [12.0, 17.0, 25.0], [18.4, 24.0, 33.0], [19.5, 26.0, 40.0],
                  [40.0, 55.0, 80.0]])
    b = np.array([[0.0, 2.0, 40.0], [5.0, 0.0, 300.0], [1.0, 20.0, 0.0], [3.0, 0.0, 9.0],
                  [0.0, 50.0, 7.0]])
    want = np.zeros_like(g)
    for i, row in enumerate(g):
        g_min = row.min()
        for c, (x, y) in enumerate(zip(row, b[i], strict=True)):
            taylor = math.fsum(math.exp(m * math.log(x) - x - math.lgamma(m + 1) - math.log(m)
                                        - y / m) for m in range(1, 65)) if g_min <= 19 else 0.0
            w = min(max(g_min - 18, 0.0), 1.0)
            want[i, c] = taylor + w * (math.exp(-y / x) / x - taylor)
    for compiled in (True, False):
        np.testing.assert_allclose(np.exp(he.log_westin_series(g, b, compiled)), want,
                                   rtol=2e-10)
    # the rough limit is Westin's: 5 % from the series at g = 18, and the first row exact
    exact = np.exp(he.log_series(g, b))
    assert 0.01 < abs(want[2, 0] / exact[2, 0] - 1) < 0.1
    np.testing.assert_allclose(want[0], exact[0], rtol=1e-9)


def test_effective_roughness_solves_its_equation():
    rng = np.random.default_rng(16)
    ci, co = rng.uniform(1e-6, 1, 400), rng.uniform(1e-6, 1, 400)
    ci[:3], co[:3] = 1.0, [1.0, 0.3, 1e-9]
    for sigma0, tau in ((0.18, 3.0), (2.0, 5.0), (0.01, 30.0)):
        got = he.effective_roughness(ci, co, sigma0, tau)
        want = [sigma_paper(a, c, sigma0, tau) for a, c in zip(ci, co, strict=True)]
        np.testing.assert_allclose(got, want, rtol=1e-12)


# --- limits and symmetries ----------------------------------------------------------------
def test_smooth_surface_has_no_directional_diffuse_lobe():
    """σ0 → 0: g ∝ σ0² and the m-th term of D ∝ g^m, so the lobe vanishes at least as σ0²
    (exactly so near the mirror direction, where the m = 1 term leads), and the light goes
    into the specular spike, whose fraction tends to F(θi)."""
    wi, wo = pairs(400, 17, spread=0.05)
    wm, wn = pairs(400, 18, spread=0.002)
    wi, wo = np.concatenate([wi, wm]), np.concatenate([wo, wn])
    lobes = []
    for sigma0 in (1e-3, 2e-3):
        model = make_model("he-torrance", {"sigma0": sigma0, "tau": 3.0, "eta": 1.5,
                                           "kd": 0.0})
        lobes.append(model.eval(wi, wo))
    ratio = lobes[1] / lobes[0]
    assert np.max(lobes[0]) < 1e-2 and np.all(ratio > 3.98)
    np.testing.assert_allclose(ratio[400:], 4.0, rtol=2e-3)
    spike = model.specular_reflectance(wi[:50])
    want = np.array([[fresnel_exact(c, 1.5, 0.0) * shadow_paper(c, 2e-3, 3.0) ** 2
                      * math.exp(-(4 * math.pi * sigma_paper(c, c, 2e-3, 3.0) * c / wl) ** 2)
                      for wl in RGB_UM] for c in wi[:50, 2]])  # Eq. 74's reflected fraction
    np.testing.assert_allclose(spike, want, rtol=1e-12)
    f = np.array([fresnel_exact(c, 1.5, 0.0) for c in wi[:50, 2]])
    assert np.all((spike <= f[:, None]) & (spike > 0.99 * f[:, None]))


def test_rough_limit_is_the_beckmann_microfacet_brdf():
    """g → ∞: the series tends to e^{-b/g}/g and the lobe to F S D_B / (4 cos θi cos θo),
    D_B the Beckmann distribution of slope 2σ/τ, to O(1/g) (derivation: with v_xy/v_z =
    tan θh, b/g = tan²θh τ²/(4σ²); π²τ²/(4λ²g) = 1/(4α²(ci + co)²); G = 4 cos²θd/cos²θh)."""
    wi, wo = pairs(300, 18, zmin=0.2, spread=0.15)
    lam, n, k = np.array([0.5]), np.array([1.5]), np.array([0.0])
    for sigma0, tau in ((200.0, 2000.0), (100.0, 600.0)):
        got = he.lobe(wi, wo, lam, n, k, sigma0, tau)[:, 0]
        ci, co = wi[:, 2], wo[:, 2]
        h = (wi + wo) / np.linalg.norm(wi + wo, axis=-1, keepdims=True)
        sigma = he.effective_roughness(ci, co, sigma0, tau)
        alpha = 2 * sigma / tau
        tan2 = (1 - h[:, 2] ** 2) / h[:, 2] ** 2
        d_b = np.exp(-tan2 / alpha**2) / (np.pi * alpha**2 * h[:, 2] ** 4)
        f = np.array([fresnel_exact(c, 1.5, 0.0) for c in np.sum(wi * h, -1)])
        shadow = np.array([shadow_paper(a, sigma0, tau) * shadow_paper(c, sigma0, tau)
                           for a, c in zip(ci, co, strict=True)])
        want = f * shadow * d_b / (4 * ci * co)
        g = (2 * np.pi * sigma * (ci + co) / 0.5) ** 2
        keep = want > 1e-3 * want.max()
        assert keep.sum() > 100 and g.min() > 1e5
        assert np.all(np.abs(got[keep] / want[keep] - 1) < 30 / g[keep])


@pytest.mark.parametrize("params", [{}, {"sigma0": 0.06, "tau": 28.0, "kd": 0.1},
                                    {"sigma0": 3.0, "tau": 10.0, "eta": "Cu"},
                                    {"series": "westin", "sigma0": 0.5, "tau": 24.0}])
def test_reciprocity(params):
    wi, wo = pairs(2000, 19, zmin=1e-4)
    wm, wn = pairs(2000, 20, spread=0.02)
    wi, wo = np.concatenate([wi, wm]), np.concatenate([wo, wn])
    model = make_model("he-torrance", params)
    np.testing.assert_allclose(model.eval(wi, wo), model.eval(wo, wi), rtol=1e-12, atol=0)


def test_positive_and_zero_below_the_horizon():
    rng = np.random.default_rng(21)
    v = rng.normal(size=(2, 5000, 3))
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    v[0, :10, 2], v[0, :10, :2] = 1e-12, np.sqrt(0.5 - 0.5e-24)  # grazing
    up = np.flatnonzero(v[0, :, 2] > 0.1)[:20]
    v[1, up] = v[0, up] * [-1, -1, 1]  # mirror pairs: the lobe of σ0 = 1e-3, τ = 500 is there
    for params in ({}, {"sigma0": 20.0, "tau": 0.1}, {"sigma0": 1e-3, "tau": 500.0}):
        f = make_model("he-torrance", dict(params, kd=0.0)).eval(v[0], v[1], "380:780:100")
        below = (v[0, :, 2] <= 0) | (v[1, :, 2] <= 0)
        assert np.all(np.isfinite(f)) and np.all(f >= 0) and np.all(f[below] == 0)
        assert np.any(f[~below] > 0)


# --- energy -------------------------------------------------------------------------------
def test_gently_sloped_conductor_reflects_its_fresnel_reflectance():
    """Kirchhoff theory conserves energy for small slopes: at normal incidence the spike's
    fraction F e^{-g} plus the directional-diffuse albedo is F(0) (the lobe carries
    F (1 - e^{-g}))."""
    n, k = 1.0, 50.0
    f0 = fresnel_exact(1.0, n, k)
    for sigma0 in (0.02, 0.08):  # g at normal incidence from 0.1 to 8 over the channels
        model = make_model("he-torrance", {"sigma0": sigma0, "tau": 10.0, "eta": n, "k": k,
                                           "kd": 0.0})
        a, _, _, converged = albedo_quadrature(model, direction(0.0)[None], "rgb",
                                               rtol=1e-4, start=(16, 64), levels=2)
        spike = model.specular_reflectance(direction(0.0))
        assert converged and np.all(spike < 0.99 * f0) and np.all(a[0] > 0.01)
        np.testing.assert_allclose(a[0] + spike, f0, rtol=2e-3)


def test_sampler_gives_the_quadrature_albedo():
    model = make_model("he-torrance", {"sigma0": 0.3, "tau": 4.0, "eta": 1.0, "k": 20.0,
                                       "kd": 0.2})
    dirs = np.stack([direction(np.radians(t), 0.4) for t in (0.0, 50.0, 75.0)])
    quad, _, _, converged = albedo_quadrature(model, dirs, "rgb", rtol=1e-4, levels=1)
    mean, err = albedo_mc(model, dirs, "rgb", n=2**15, seed=3)
    assert converged and np.all(err < 0.01)
    assert np.all(np.abs(mean - quad) < 5 * err)


# --- sampling -----------------------------------------------------------------------------
@pytest.mark.parametrize("params", [{}, {"sigma0": 0.3, "tau": 2.0, "kd": 0.3},
                                    {"sigma0": 0.02, "tau": 1.0, "eta": 1.0, "k": 20.0}])
def test_chi_square_sampler(params):
    model = make_model("he-torrance", params)
    for theta in (0.0, 45.0, 80.0):
        r = chi2_test(model, direction(np.radians(theta), 0.3), sample_count=2**16,
                      seed=int(theta), test_count=9)
        assert r.passed, (params, theta, r.messages)


def test_export_is_the_rough_limit():
    model = make_model("he-torrance", {"kd": 0.2, "sigma0": 0.5, "tau": 10.0, "eta": 1.4})
    diffuse, lobe = model.export_pieces()
    assert diffuse["kind"] == "diffuse" and diffuse["exact"] and diffuse["albedo"] == [0.2] * 3
    assert lobe["distribution"] == "beckmann" and not lobe["exact"]
    assert lobe["alpha_u"] == pytest.approx(0.1) and lobe["eta"] == [1.4] * 3
