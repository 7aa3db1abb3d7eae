"""ASTM E1392 scattering data (``.astm``), as written for the Cornell/RGL measurements.

ASTM E1392, "Standard Practice for Angle Resolved Optical Scatter Measurements
on Specular or Diffuse Surfaces"; the layout read here is the one of the
Cornell Program of Computer Graphics files and of libbsdf's ``AstmReader``::

    SOURCE      Cornell PCG gonioreflectometer     (optional keyword lines)
    SAMPLE_NAME blue paint
    NUM_POINTS  3
    VARS theta_i,phi_i,theta_s,phi_s,R,G,B         (the last header line)
    30,0,30,180,0.0123,0.0456,0.0789               (one row per sample)
    ...

Header: every line before ``VARS`` is ``KEYWORD value`` (whitespace between
them); keywords are kept, upper case, in ``metadata["astm_header"]``. Read
with a meaning: ``NUM_POINTS`` (must equal the number of rows),
``ANGLE_UNITS`` (``degrees`` or ``radians``; a brdfkit addition, see below).
Any other keyword (``SOURCE``, ``SAMPLE_NAME``, ``FORMAT``, ``DATE``,
``WAVELENGTH``, ...) is kept and otherwise ignored. Blank lines and lines
starting with ``#`` are skipped anywhere.

``VARS``: the column names, comma- or space-separated, case-insensitive:
``theta_i, phi_i, theta_s, phi_s`` (incidence toward the light, scatter toward
the viewer; z = normal, φ from x), each exactly once, in any position; the
other columns are the bands: ``R,G,B`` (linear sRGB), or one wavelength per
column (``550nm`` or ``550``), strictly increasing. Values are the BRDF in
1/sr, without cosine.

Rows: as many numbers as ``VARS`` names, separated by commas and/or spaces;
every value finite. A negative θ (in-plane scans) means the mirror azimuth:
(θ, φ) -> (-θ, φ + π). θ must lie in [-180°, 180°].

Angle units: E1392 states degrees; the Cornell files (and libbsdf) use
radians. ``ANGLE_UNITS`` decides where present; without it the file is read
in radians when every |θ| ≤ π/2 and every |φ| ≤ 2π (a degree file cannot hold
only angles below 1.6°), otherwise in degrees. ``metadata["angle_units"]``
says which. The writer prints degrees, says so with ``ANGLE_UNITS degrees``,
and 17 significant digits, so a table reads back to its values exactly (the
directions to 1e-15).

Every error is one line naming the file (and the line where there is one).
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write
from brdfkit.geometry.vectors import cartesian_to_spherical, spherical_to_cartesian
from brdfkit.measured.columns import bands_from_labels, check_finite
from brdfkit.measured.table import MeasuredBRDF
from brdfkit.measured.text import read_text
from brdfkit.spectral.bands import Bands

ANGLES = ("theta_i", "phi_i", "theta_s", "phi_s")
_SPLIT = re.compile(r"[,\s]+")


def read_astm(path) -> MeasuredBRDF:
    """The scattered table in an ASTM E1392 file (see the module doc)."""
    path = Path(path)
    lines = read_text(path).splitlines()
    header, names, head = _header(path, lines)
    bands, band_columns = _bands(path, names, head)
    rows = [i for i in range(head + 1, len(lines)) if _is_data(lines[i])]
    data = _numbers(path, lines, rows, len(names))
    if "NUM_POINTS" in header:
        _check_count(path, header["NUM_POINTS"], len(rows))
    if not rows:
        raise BRDFKitError(f"{path}: no data rows after the VARS line")
    check_finite(data, path, names, lambda row: rows[row] + 1)
    angles = data[:, [names.index(c) for c in ANGLES]]
    units = _angle_units(path, header, angles)
    if units == "degrees":
        angles = np.radians(angles)
    out = np.abs(angles[:, [0, 2]]) > np.pi
    if out.any():
        row, col = np.argwhere(out)[0]
        raise BRDFKitError(f"{path}: line {rows[row] + 1}: {ANGLES[2 * col]} must lie in "
                           f"[-180, 180] degrees")
    wi = _direction(angles[:, 0], angles[:, 1])
    wo = _direction(angles[:, 2], angles[:, 3])
    metadata = {"source": str(path), "format": "astm", "units": "1/sr",
                "angle_units": units, "astm_header": header}
    return MeasuredBRDF.from_samples(wi, wo, data[:, band_columns], bands, metadata=metadata)


def write_astm(table: MeasuredBRDF, path) -> None:
    """Write ``table`` as ASTM E1392 (grids as their measured sample points), atomically."""
    wi, wo, values, _ = table.to_samples()
    theta_i, phi_i = cartesian_to_spherical(wi)
    theta_o, phi_o = cartesian_to_spherical(wo)
    data = np.column_stack([np.degrees(x) for x in (theta_i, phi_i, theta_o, phi_o)]
                           + [values])
    bands = (["R", "G", "B"] if table.bands.is_rgb
             else [f"{w:g}nm" for w in table.bands.wavelengths_nm])
    header = {k: v for k, v in table.metadata.get("astm_header", {}).items()
              if k not in ("NUM_POINTS", "ANGLE_UNITS", "VARS")}
    header.setdefault("SOURCE", "brdfkit")
    header.update(NUM_POINTS=str(len(data)), ANGLE_UNITS="degrees")
    with atomic_write(path, "w") as f:
        for key, value in header.items():
            f.write(f"{key} {value}\n")
        f.write("VARS " + ",".join(list(ANGLES) + bands) + "\n")
        np.savetxt(f, data, delimiter=",", fmt="%.17g")


def _is_data(line: str) -> bool:
    s = line.strip()
    return bool(s) and not s.startswith("#")


def _header(path: Path, lines: list[str]) -> tuple[dict, list[str], int]:
    """(keywords, VARS names in lower case, index of the VARS line)."""
    header = {}
    for i, line in enumerate(lines):
        if not _is_data(line):
            continue
        key, _, value = line.strip().partition(" ")
        key, value = key.split("\t")[0].upper(), value.strip()
        if key == "VARS":
            names = [n.lower() for n in _SPLIT.split(value.strip(" ,")) if n]
            return header, names, i
        if key[0].isdigit() or key[0] in "+-.":
            break
        header[key] = value
    raise BRDFKitError(f"{path}: not an ASTM E1392 file: no VARS line before the data "
                       f"(expected e.g. VARS {','.join(ANGLES)},R,G,B)")


def _bands(path: Path, names: list[str], head: int) -> tuple[Bands, list[int]]:
    where = f"{path}: line {head + 1}: VARS"
    missing = [c for c in ANGLES if names.count(c) != 1]
    if missing:
        raise BRDFKitError(f"{where} must name each of {','.join(ANGLES)} once; "
                           f"missing or repeated: {','.join(missing)}")
    columns = [i for i, n in enumerate(names) if n not in ANGLES]
    return bands_from_labels([names[i] for i in columns], where, nm_required=False), columns


def _numbers(path: Path, lines: list[str], rows: list[int], count: int) -> np.ndarray:
    text = "\n".join(lines[i] for i in rows).replace(",", " ")
    try:
        data = np.loadtxt(io.StringIO(text), ndmin=2) if rows else np.zeros((0, count))
    except ValueError:
        data = None
    if data is not None and data.shape[1] == count:
        return data
    for i in rows:  # the error path only: find the first bad line
        tokens = _SPLIT.split(lines[i].strip(" ,\t"))
        if len(tokens) != count:
            raise BRDFKitError(f"{path}: line {i + 1}: {len(tokens)} values, VARS names "
                               f"{count} columns")
        for token in tokens:
            try:
                float(token)
            except ValueError:
                raise BRDFKitError(f"{path}: line {i + 1}: {token!r} is not a number") from None
    raise BRDFKitError(f"{path}: the data rows cannot be read as numbers")


def _check_count(path: Path, value: str, n: int) -> None:
    try:
        expected = int(value.split()[0])
    except (ValueError, IndexError):
        raise BRDFKitError(f"{path}: NUM_POINTS {value!r} is not an integer") from None
    if expected != n:
        raise BRDFKitError(f"{path}: NUM_POINTS says {expected} rows, the file has {n}")


def _angle_units(path: Path, header: dict, angles: np.ndarray) -> str:
    if "ANGLE_UNITS" in header:
        units = header["ANGLE_UNITS"].lower()
        units = {"degree": "degrees", "deg": "degrees", "radian": "radians",
                 "rad": "radians"}.get(units, units)
        if units not in ("degrees", "radians"):
            raise BRDFKitError(f"{path}: ANGLE_UNITS must be degrees or radians, got "
                               f"{header['ANGLE_UNITS']!r}")
        return units
    radians = (np.all(np.abs(angles[:, [0, 2]]) <= np.pi / 2 + 1e-6)
               and np.all(np.abs(angles[:, [1, 3]]) <= 2 * np.pi + 1e-6))
    return "radians" if radians else "degrees"


def _direction(theta, phi) -> np.ndarray:
    """Unit vector; a negative θ is the mirror azimuth (in-plane scans)."""
    return spherical_to_cartesian(np.abs(theta), np.where(theta < 0, phi + np.pi, phi))
