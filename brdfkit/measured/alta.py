"""The ALTA text data format (Belcour, Pacanowski et al., the ALTA library, alta.gforge.inria.fr).

::

    #ALTA HEADER BEGIN                 (optional in older files)
    #DIM 3 1                           input dimension, output dimension
    #PARAM_IN ISOTROPIC_TL_TV_PROJ_DPHI
    #PARAM_OUT INV_STERADIAN_COSINE_FACTOR
    #VS 0                              one per output: 0, 1 (± dt) or 2 (min, max)
    #ALTA HEADER END
    # a comment ('#' then a space)
    x1 x2 x3  y1  [vertical segments]  (whitespace separated, radians)

As ALTA's reader (vertical_segment.cpp) does, every ``#KEY value`` line is a
header entry and a ``# `` line a comment; a row holds the DIM inputs, then
the outputs, then each output's vertical segment (1 or 2 numbers where its
``#VS`` says so). brdfkit keeps the values and drops the segments.

Input parametrizations (ALTA's params.cpp ``to_cartesian``; ALTA packs the
view vector V = wo first, the light L = wi second; θ polar, φ azimuth):

=========================  ==  ============================================
COS_TH                      1  cos θh, with θd = φd = 0 (wi = wo = h)
COS_TH_TD                   2  cos θh, cos θd, with φh = φd = 0
RUSIN_TH_TD                 2  θh, θd, with φh = 0, φd = π/2 (ALTA's choice)
RUSIN_TH_TD_PD              3  θh, θd, φd, with φh = 0
RUSIN_TH_PH_TD_PD           4  θh, φh, θd, φd
ISOTROPIC_TV_TL_DPHI        3  θv, θl, Δφ: V at φ = 0, L at φ = Δφ
ISOTROPIC_TL_TV_PROJ_DPHI   3  θl, θv cos Δφ, θv sin Δφ: L at φ = 0, V at
                               φ = Δφ; θv may be signed (the CEA data)
SPHERICAL_TL_PL_TV_PV       4  θl, φl, θv, φv
CARTESIAN                   6  Vx, Vy, Vz, Lx, Ly, Lz
=========================  ==  ============================================

The half/difference angles are Rusinkiewicz's, with ALTA's difference
vector taken from V (brdfkit.geometry.from_half_diff(θh, φh, θd, φd) gives
(V, L)); swapping the roles turns φd into φd + π. The writer inverts these
maps exactly; ALTA's own ``from_cartesian`` differs in two places that a
reader does not meet (the sign of Δφ in the PROJ_DPHI map, and
atan2(hx, hy) for φh), and brdfkit follows ``to_cartesian``.

Reduced parametrizations fix the missing angles as the table above says; such
a table is scattered in its own coordinates (measured.spaces): COS_TH is
interpolated linearly in cos θh and so is taken to depend on θh alone (at any
θd, φd); COS_TH_TD and RUSIN_TH_TD evaluate to the nearest sample in
(cos θh, cos θd) or (θh, θd) and so are taken to be isotropic and independent
of φd; the 3-D ones are isotropic (nearest sample after rotating wi to φ = 0);
the 4-D and 6-D ones use nearest in (wi, wo).

Outputs: INV_STERADIAN (the BRDF in 1/sr), INV_STERADIAN_COSINE_FACTOR (the
BRDF times the cosine of the *output* direction, cos θv = wo·n, as ALTA's
params.h documents it; divided out on reading, so samples with cos θv <= 1e-6
are kept as unmeasured), RGB_COLOR (three channels in 1/sr, linear RGB).
A file without #PARAM_OUT is read as INV_STERADIAN (ALTA's standard BRDF)
unless ``param_out`` is given. One output channel is read as a grey RGB
table; brdfkit writes ``#BRDFKIT_BANDS 450 550 650`` (a key ALTA ignores) for
a spectral table, so that its wavelengths survive a round trip.
"""

from __future__ import annotations

import io
import json
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write
from brdfkit.geometry.halfdiff import from_half_diff, to_half_diff
from brdfkit.geometry.vectors import cartesian_to_spherical, half_vector, spherical_to_cartesian
from brdfkit.measured.table import MeasuredBRDF
from brdfkit.measured.text import read_text
from brdfkit.spectral.bands import Bands

COSINE_FLOOR = 1e-6
"""Below this cos θv an INV_STERADIAN_COSINE_FACTOR value is not divided out (unmeasured)."""


def _wrap(phi):
    """Angles into (-π, π], ALTA's atan2 range."""
    return np.arctan2(np.sin(phi), np.cos(phi))


def _half(th, ph, td, pd):
    v, l = from_half_diff(*np.broadcast_arrays(th, ph, td, pd))
    return l, v


def _half_angles(wi, wo):
    return to_half_diff(wo, wi)  # ALTA's difference vector is V's


def _proj_to(x):
    theta = np.hypot(x[:, 1], x[:, 2])
    phi = np.arctan2(x[:, 2], x[:, 1])
    return spherical_to_cartesian(x[:, 0], 0.0), spherical_to_cartesian(theta, phi)


def _proj_from(wi, wo):
    theta_l, phi_l = cartesian_to_spherical(wi)
    theta_v, phi_v = cartesian_to_spherical(wo)
    d = phi_v - phi_l
    return np.stack([theta_l, theta_v * np.cos(d), theta_v * np.sin(d)], -1)


def _rusin3_from(wi, wo):
    th, _, td, pd = _half_angles(wi, wo)
    return np.stack([th, td, _wrap(pd)], -1)


def _rusin4_from(wi, wo):
    th, ph, td, pd = _half_angles(wi, wo)
    return np.stack([th, _wrap(ph), td, _wrap(pd)], -1)


def _iso_to(x):
    return spherical_to_cartesian(x[:, 1], x[:, 2]), spherical_to_cartesian(x[:, 0], 0.0)


def _iso_from(wi, wo):
    theta_l, phi_l = cartesian_to_spherical(wi)
    theta_v, phi_v = cartesian_to_spherical(wo)
    return np.stack([theta_v, theta_l, _wrap(phi_l - phi_v)], -1)


def _spherical_from(wi, wo):
    theta_l, phi_l = cartesian_to_spherical(wi)
    theta_v, phi_v = cartesian_to_spherical(wo)
    return np.stack([theta_l, _wrap(phi_l), theta_v, _wrap(phi_v)], -1)


def _cos_h_d(wi, wo):
    h = half_vector(wi, wo)
    return h[:, 2], np.sum(wo * h, -1)


@dataclass(frozen=True)
class Parametrization:
    """An ALTA input parametrization: its dimension, both maps, and the lookup space."""

    dim: int
    to_directions: object    # (n, dim) -> (wi, wo)
    from_directions: object  # (wi, wo) -> (n, dim)
    space: str


PARAMS: dict[str, Parametrization] = {
    "COS_TH": Parametrization(
        1, lambda x: _half(np.arccos(x[:, 0]), 0.0, 0.0, 0.0),
        lambda wi, wo: _cos_h_d(wi, wo)[0][:, None], "cos-theta-h"),
    "COS_TH_TD": Parametrization(
        2, lambda x: _half(np.arccos(x[:, 0]), 0.0, np.arccos(x[:, 1]), 0.0),
        lambda wi, wo: np.stack(_cos_h_d(wi, wo), -1), "cos-theta-h-d"),
    "RUSIN_TH_TD": Parametrization(
        2, lambda x: _half(x[:, 0], 0.0, x[:, 1], np.pi / 2),
        lambda wi, wo: np.arccos(np.clip(np.stack(_cos_h_d(wi, wo), -1), -1, 1)), "theta-h-d"),
    "RUSIN_TH_TD_PD": Parametrization(
        3, lambda x: _half(x[:, 0], 0.0, x[:, 1], x[:, 2]), _rusin3_from, "isotropic"),
    "RUSIN_TH_PH_TD_PD": Parametrization(
        4, lambda x: _half(x[:, 0], x[:, 1], x[:, 2], x[:, 3]), _rusin4_from, "directions"),
    "ISOTROPIC_TV_TL_DPHI": Parametrization(3, _iso_to, _iso_from, "isotropic"),
    "ISOTROPIC_TL_TV_PROJ_DPHI": Parametrization(3, _proj_to, _proj_from, "isotropic"),
    "SPHERICAL_TL_PL_TV_PV": Parametrization(
        4, lambda x: (spherical_to_cartesian(x[:, 0], x[:, 1]),
                      spherical_to_cartesian(x[:, 2], x[:, 3])), _spherical_from, "directions"),
    "CARTESIAN": Parametrization(
        6, lambda x: (x[:, 3:6], x[:, 0:3]), lambda wi, wo: np.concatenate([wo, wi], -1),
        "directions"),
}
"""ALTA PARAM_IN name -> parametrization (see the module doc)."""

OUTPUTS = ("INV_STERADIAN", "INV_STERADIAN_COSINE_FACTOR", "RGB_COLOR")
SPACE_PARAM = {"cos-theta-h": "COS_TH", "cos-theta-h-d": "COS_TH_TD", "theta-h-d": "RUSIN_TH_TD",
               "isotropic": "ISOTROPIC_TV_TL_DPHI", "directions": "SPHERICAL_TL_PL_TV_PV"}
"""The parametrization the writer uses by default for a table of each lookup space."""


@dataclass
class _Header:
    dims: tuple[int, int] | None = None
    param_in: str | None = None
    param_out: str | None = None
    vs: list[int] | None = None
    bands: list[float] | None = None
    entries: dict | None = None
    metadata: dict | None = None


META = "# brdfkit metadata:"


def read_alta(path, param_out: str | None = None) -> MeasuredBRDF:
    """The scattered table of an ALTA text data file (see the module doc).

    ``param_out`` names the output parametrization of a file whose header
    lacks #PARAM_OUT (it overrides the header's where both are given).
    """
    path = Path(path)
    text = read_text(path)
    lines = text.splitlines()
    head = _parse_header(path, lines)
    n_in, n_out = head.dims
    out = param_out or head.param_out or "INV_STERADIAN"
    if out not in OUTPUTS:
        raise BRDFKitError(f"{path}: unsupported ALTA PARAM_OUT {out!r}; brdfkit reads "
                           f"{', '.join(OUTPUTS)}")
    bands = _bands(path, head, n_out, out)
    vs = (head.vs or []) + [0] * (n_out - len(head.vs or []))
    columns = n_in + n_out + sum(vs)
    data = _numbers(path, text, lines, columns)
    x, values = data[:, :n_in], data[:, n_in:n_in + n_out]
    with np.errstate(all="ignore"):
        wi, wo = PARAMS[head.param_in].to_directions(x)
    if out == "INV_STERADIAN_COSINE_FACTOR":
        cos_v = wo[:, 2:3]
        values = np.where(cos_v > COSINE_FLOOR, values / np.where(cos_v > 0, cos_v, 1), np.nan)
    if n_out == 1 and bands.is_rgb:
        values = np.repeat(values, 3, axis=1)
    metadata = dict(head.metadata or {})
    metadata.update({"source": str(path), "format": "alta", "units": "1/sr",
                "alta": {"param_in": head.param_in, "param_out": out,
                         "param_out_in_file": head.param_out, "channels": n_out,
                         "header": head.entries}})
    try:
        return MeasuredBRDF.from_samples(wi, wo, values, bands, metadata=metadata,
                                         space=PARAMS[head.param_in].space)
    except BRDFKitError as e:
        raise BRDFKitError(f"{path}: {head.param_in} inputs: {e}") from None


def write_alta(table: MeasuredBRDF, path, param_in: str | None = None,
               param_out: str | None = None) -> None:
    """Write ``table``'s measured samples above the horizon as ALTA text (17 digits).

    ``param_in`` defaults to the table's own ALTA parametrization, else the
    one of its lookup space (``SPACE_PARAM``; grids: SPHERICAL_TL_PL_TV_PV);
    ``param_out`` to the table's own, else INV_STERADIAN (RGB_COLOR for RGB).
    """
    own = table.metadata.get("alta", {}) if table.metadata.get("format") == "alta" else {}
    param_in = param_in or own.get("param_in") or SPACE_PARAM[table.space]
    if param_in not in PARAMS:
        raise BRDFKitError(f"{path}: unknown ALTA PARAM_IN {param_in!r}; known: "
                           f"{', '.join(PARAMS)}")
    grey = own.get("channels") == 1 and table.bands.is_rgb
    param_out = param_out or own.get("param_out") or (
        "RGB_COLOR" if table.bands.is_rgb and not grey else "INV_STERADIAN")
    wi, wo, values, _ = table.to_samples()
    if grey:
        values = values[:, :1]
    if param_out == "INV_STERADIAN_COSINE_FACTOR":
        values = values * wo[:, 2:3]
    x = PARAMS[param_in].from_directions(wi, wo)
    header = [f"#DIM {x.shape[1]} {values.shape[1]}", f"#PARAM_IN {param_in}",
              f"#PARAM_OUT {param_out}"]
    if not table.bands.is_rgb:
        header.append("#BRDFKIT_BANDS " + " ".join(f"{w:.17g}" for w in table.bands.nm))
    meta = {k: v for k, v in table.metadata.items() if k not in ("source", "format", "alta")}
    with atomic_write(path, "w") as f:
        f.write("#ALTA HEADER BEGIN\n" + "\n".join(header) + "\n#ALTA HEADER END\n")
        f.write(f"{META} {json.dumps(meta)}\n")
        np.savetxt(f, np.column_stack([x, values]), fmt="%.17g", delimiter=" ")


def _parse_header(path: Path, lines: list[str]) -> _Header:
    head = _Header(vs=[], entries={})
    for line in lines:
        if line.startswith(META):
            try:
                head.metadata = json.loads(line[len(META):])
            except json.JSONDecodeError as e:
                raise BRDFKitError(f"{path}: the brdfkit metadata comment is not JSON ({e})"
                                   ) from None
        if not line.startswith("#") or line.startswith("# ") or len(line) < 2:
            continue
        key, _, value = line[1:].strip().partition(" ")
        value = value.strip()
        if key == "DIM":
            try:
                dims = tuple(int(v) for v in value.split())
            except ValueError:
                dims = ()
            if len(dims) != 2 or min(dims) < 1:
                raise BRDFKitError(f"{path}: bad ALTA #DIM line {line!r} (expected two positive "
                                   f"integers)")
            head.dims, head.vs = dims, []
        elif key == "VS":
            head.vs.append(_vs(path, value))
        elif key == "PARAM_IN":
            head.param_in = value.split()[0] if value else ""
        elif key == "PARAM_OUT":
            head.param_out = value.split()[0] if value else ""
        elif key == "BRDFKIT_BANDS":
            try:
                head.bands = [float(v) for v in value.split()]
            except ValueError:
                raise BRDFKitError(f"{path}: bad #BRDFKIT_BANDS line {line!r} (expected "
                                   f"wavelengths in nm)") from None
        elif key != "ALTA":
            head.entries[key] = value.strip('"')
    if head.dims is None:
        raise BRDFKitError(f"{path}: not an ALTA data file: no #DIM line in the header")
    if head.param_in is None:
        raise BRDFKitError(f"{path}: ALTA header has no #PARAM_IN line")
    if head.param_in not in PARAMS:
        raise BRDFKitError(f"{path}: unknown ALTA parametrization PARAM_IN {head.param_in!r}; "
                           f"brdfkit reads {', '.join(PARAMS)}")
    if PARAMS[head.param_in].dim != head.dims[0]:
        raise BRDFKitError(f"{path}: #DIM {head.dims[0]} {head.dims[1]} does not match "
                           f"{head.param_in}, which has {PARAMS[head.param_in].dim} inputs")
    return head


def _vs(path: Path, value: str) -> int:
    if value.strip() not in ("0", "1", "2"):
        raise BRDFKitError(f"{path}: #VS takes 0, 1 or 2, got {value!r}")
    return int(value)


def _bands(path: Path, head: _Header, n_out: int, out: str) -> Bands:
    if head.bands is not None:
        if len(head.bands) != n_out:
            raise BRDFKitError(f"{path}: #BRDFKIT_BANDS names {len(head.bands)} wavelengths "
                               f"for {n_out} outputs")
        try:
            return Bands.wavelengths(head.bands)
        except BRDFKitError as e:
            raise BRDFKitError(f"{path}: #BRDFKIT_BANDS: {e}") from None
    if n_out in (1, 3):
        return Bands.rgb()
    raise BRDFKitError(f"{path}: {n_out} outputs of {out} without wavelengths "
                       f"(#BRDFKIT_BANDS); brdfkit reads 1 (grey) or 3 (RGB) channels")


def _numbers(path: Path, text: str, lines: list[str], columns: int) -> np.ndarray:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            data = np.loadtxt(io.StringIO(text), comments="#", ndmin=2)
    except ValueError:
        data = None
    if data is None or data.shape[1:] != (columns,):
        for number, line in enumerate(lines, 1):  # only on the error path
            words = line.split()
            if not words or line.startswith("#"):
                continue
            if len(words) != columns:
                raise BRDFKitError(f"{path}: line {number}: {len(words)} numbers, expected "
                                   f"{columns} (inputs, outputs and vertical segments of the "
                                   f"#DIM/#VS header)")
            try:
                [float(w) for w in words]
            except ValueError:
                raise BRDFKitError(f"{path}: line {number}: not a number in {line.strip()!r}"
                                   ) from None
    if data is None or data.shape[0] == 0:
        raise BRDFKitError(f"{path}: no data rows after the ALTA header")
    bad = ~np.isfinite(data)
    if bad.any():
        row = int(np.argwhere(bad)[0, 0])
        rows = [i for i, line in enumerate(lines, 1) if line.split() and line[0] != "#"]
        raise BRDFKitError(f"{path}: line {rows[row]}: not a finite number")
    return data
