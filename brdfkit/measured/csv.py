"""The long CSV format: one row per direction pair, one column per band.

::

    # metadata: {"source": "...", "license": "...", ...}      (optional comment lines)
    theta_i,phi_i,theta_o,phi_o,R,G,B[,weight]
    30,0,30,180,0.0123,0.0456,0.0789
    ...

- ``theta_i, phi_i, theta_o, phi_o``: polar angle and azimuth of wi (toward
  the light) and wo (toward the viewer) in degrees, z = normal, φ from x.
- band columns, in order: ``R,G,B`` (linear sRGB) or wavelengths ``550nm``
  (strictly increasing); values are the BRDF in 1/sr (no cosine).
- ``weight`` (optional): each sample's weight (solid angle measure) for fitting.
- Comment lines start with ``#`` and come before the header; one of the form
  ``# metadata: {JSON}`` carries the table's metadata through a round trip.
  Column names are case-insensitive and may be padded with spaces.

Every value must be a finite number; an error names the file, line and column.
The writer prints 17 significant digits, so values read back exactly.
:func:`read_pairs` reads only the four angle columns of such a file: the
direction pairs at which ``brdfkit eval --pairs`` evaluates a BRDF.
"""

from __future__ import annotations

import io
import json
import warnings
from pathlib import Path

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write
from brdfkit.geometry.vectors import cartesian_to_spherical, spherical_to_cartesian
from brdfkit.measured.columns import bands_from_labels, check_finite
from brdfkit.measured.table import MeasuredBRDF
from brdfkit.measured.text import read_text
from brdfkit.spectral.bands import RGB_LABELS, Bands

ANGLES = ("theta_i", "phi_i", "theta_o", "phi_o")
WEIGHT = "weight"


def read_csv(path) -> MeasuredBRDF:
    """The scattered-sample table of a long CSV file (see the module doc)."""
    path, text, lines, head, names = _read_header(path, f"{','.join(ANGLES)},bands...")
    metadata = _metadata(path, lines[:head])
    bands, band_columns = _bands(path, names, head)
    data = _numbers(path, text, head, len(names))
    check_finite(data, path, names, lambda row: _line_of(lines, head, row))
    a = np.radians(data[:, [names.index(c) for c in ANGLES]])
    _check_angles(path, lines, head, a)
    wi = spherical_to_cartesian(a[:, 0], a[:, 1])
    wo = spherical_to_cartesian(a[:, 2], a[:, 3])
    weights = data[:, names.index(WEIGHT)] if WEIGHT in names else None
    metadata.update(source=str(path), format="csv")
    metadata.setdefault("units", "1/sr")
    return MeasuredBRDF.from_samples(wi, wo, data[:, band_columns], bands, weights=weights,
                                     metadata=metadata)


def read_pairs(path) -> np.ndarray:
    """The (n, 4) angles theta_i, phi_i, theta_o, phi_o in degrees of a CSV file whose
    header names those columns (in any order, among others that are not read; comment
    lines as in the long CSV): direction pairs to evaluate a BRDF at."""
    path, text, lines, head, names = _read_header(path, ", ".join(ANGLES))
    missing = [c for c in ANGLES if c not in names]
    if missing:
        raise BRDFKitError(f"{path}: missing column(s) {', '.join(missing)}; the header must "
                           f"name {', '.join(ANGLES)}")
    data = _numbers(path, text, head, len(ANGLES), [names.index(c) for c in ANGLES])
    check_finite(data, path, ANGLES, lambda row: _line_of(lines, head, row))
    return data


def _read_header(path, expected: str):
    """(path, text, lines, index of the header line, lower-case column names)."""
    path = Path(path)
    text = read_text(path)
    lines = text.splitlines()
    head = next((i for i, line in enumerate(lines) if not line.lstrip().startswith("#")
                 and line.strip()), None)
    if head is None:
        raise BRDFKitError(f"{path}: no header line (expected {expected})")
    return path, text, lines, head, [c.strip().lower() for c in lines[head].split(",")]


def write_csv(table: MeasuredBRDF, path) -> None:
    """Write ``table`` as long CSV (grids as their measured sample points)."""
    wi, wo, values, weights = table.to_samples()
    theta_i, phi_i = cartesian_to_spherical(wi)
    theta_o, phi_o = cartesian_to_spherical(wo)
    columns = [np.degrees(x) for x in (theta_i, phi_i, theta_o, phi_o)]
    names = list(ANGLES) + _band_names(table.bands)
    has_weight = table.weights is not None or table.is_grid
    if has_weight:
        names.append(WEIGHT)
    data = np.column_stack(columns + [values] + ([weights] if has_weight else []))
    metadata = {k: v for k, v in table.metadata.items() if k not in ("source", "format")}
    with atomic_write(path, "w") as f:
        f.write(f"# metadata: {json.dumps(metadata)}\n")
        np.savetxt(f, data, delimiter=",", fmt="%.17g", header=",".join(names), comments="")


def _band_names(bands: Bands) -> list[str]:
    return list(RGB_LABELS) if bands.is_rgb else [f"{w:g}nm" for w in bands.nm]


def _metadata(path: Path, comments: list[str]) -> dict:
    for line in comments:
        key, sep, value = line.lstrip("# ").partition(":")
        if sep and key.strip().lower() == "metadata":
            try:
                metadata = json.loads(value)
            except json.JSONDecodeError as e:
                raise BRDFKitError(f"{path}: the metadata comment is not JSON ({e})") from None
            return metadata if isinstance(metadata, dict) else {"metadata": metadata}
    return {}


def _bands(path: Path, names: list[str], head: int) -> tuple[Bands, list[int]]:
    missing = [c for c in ANGLES if c not in names]
    if missing:
        raise BRDFKitError(f"{path}: line {head + 1}: missing column(s) "
                           f"{', '.join(missing)}; the header must start with "
                           f"{','.join(ANGLES)}")
    columns = [i for i, n in enumerate(names) if n not in ANGLES and n != WEIGHT]
    return bands_from_labels([names[i] for i in columns], str(path)), columns


def _numbers(path: Path, text: str, head: int, count: int, columns=None) -> np.ndarray:
    """The rows after the header (only ``columns`` where given); at least one."""
    try:
        with warnings.catch_warnings():  # an empty table is reported below
            warnings.simplefilter("ignore", UserWarning)
            data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=head + 1, ndmin=2,
                              comments="#", usecols=columns)
    except ValueError as e:
        raise BRDFKitError(f"{path}: {e} (rows counted after the header; every row needs "
                           f"{count} numbers)") from None
    if data.shape[0] == 0:
        raise BRDFKitError(f"{path}: no rows after the header")
    if data.shape[1] != count:  # one row, which loadtxt does not compare with the header
        raise BRDFKitError(f"{path}: {data.shape[1]} numbers in the row after the header, "
                           f"which names {count} columns")
    return data


def _line_of(lines: list[str], head: int, row: int) -> int:
    """The 1-based file line of data row ``row`` (blank and comment lines skipped)."""
    data_lines = [i for i in range(head + 1, len(lines))
                  if lines[i].strip() and not lines[i].lstrip().startswith("#")]
    return data_lines[row] + 1


def _check_angles(path: Path, lines: list[str], head: int, a: np.ndarray) -> None:
    bad = (a[:, [0, 2]] < 0) | (a[:, [0, 2]] > np.pi)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise BRDFKitError(f"{path}: line {_line_of(lines, head, row)}: "
                           f"{ANGLES[2 * col]} must be in [0, 180] degrees, got "
                           f"{np.degrees(a[row, 2 * col]):g}")
