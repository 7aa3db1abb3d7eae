"""Which reader and writer a table file's suffix selects.

``read_table(path)`` / ``write_table(table, path)`` dispatch on the lower-case
suffix through ``FORMATS``; an unknown suffix, or a format that cannot hold a
table (an RGB MERL file from a scattered table), is a one-line BRDFKitError.
Every writer is atomic (brdfkit.files). RGL ``.bsdf`` materials are read
only; writing one to another format writes its ``sampled()`` MERL-grid table.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from brdfkit.errors import BRDFKitError
from brdfkit.measured.alta import read_alta, write_alta
from brdfkit.measured.astm import read_astm, write_astm
from brdfkit.measured.csv import read_csv, write_csv
from brdfkit.measured.merl import read_merl, write_merl
from brdfkit.measured.rgl import RGLMaterial, read_rgl
from brdfkit.measured.table import MeasuredBRDF


@dataclass(frozen=True)
class Format:
    name: str
    read: Callable[[Path], MeasuredBRDF | RGLMaterial]
    write: Callable[[MeasuredBRDF, Path], None] | None


FORMATS: dict[str, Format] = {
    ".alta": Format("alta", read_alta, write_alta),
    ".dat": Format("alta", read_alta, write_alta),  # ALTA's own suffix for data files
    ".binary": Format("merl", read_merl, write_merl),
    ".csv": Format("csv", read_csv, write_csv),
    ".astm": Format("astm", read_astm, write_astm),
    ".bsdf": Format("rgl", read_rgl, None),  # RGL materials are read, never written
}
"""Suffix (lower case, with the dot) -> format."""


def format_of(path) -> Format:
    path = Path(path)
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise BRDFKitError(f"{path}: unknown table format {path.suffix or '(no suffix)'!r}; "
                           f"known: {', '.join(sorted(FORMATS))}")
    return fmt


def read_table(path, param_out: str | None = None) -> MeasuredBRDF:
    """The table in ``path``, read by the format its suffix names; ``param_out`` is the
    output parametrization of an ALTA file whose header lacks #PARAM_OUT
    (:func:`~brdfkit.measured.alta.read_alta`), an error for any other format."""
    path = Path(path)
    fmt = format_of(path)
    if not path.is_file():
        raise BRDFKitError(f"{path}: no such file")
    if param_out is None:
        return fmt.read(path)
    if fmt.name != "alta":
        raise BRDFKitError(f"{path}: an output parametrization (--param-out) is given for "
                           f"ALTA files only, not {fmt.name}")
    return read_alta(path, param_out=param_out)


def writable_format(path) -> Format:
    """The format ``path``'s suffix names, refused where brdfkit cannot write it."""
    fmt = format_of(path)
    if fmt.write is None:
        raise BRDFKitError(f"{path}: brdfkit reads {fmt.name} tables but cannot write them")
    return fmt


def write_table(table: MeasuredBRDF, path) -> None:
    """Write ``table`` in the format the suffix of ``path`` names (atomically)."""
    fmt = writable_format(path)
    if not isinstance(table, MeasuredBRDF):  # a table without samples (RGL): its grid sampling
        table = table.sampled()
    fmt.write(table, Path(path))
