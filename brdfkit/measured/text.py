"""The text of the text formats (CSV, ALTA, ASTM, the pairs file, fit JSON): UTF-8 or an error.

A byte that is not UTF-8 is one BRDFKitError line naming the file, the byte and its offset in
the file, e.g. ``x.csv: not UTF-8 text (byte 0xff at offset 12)``. A leading byte order mark
is dropped (spreadsheets write one).
"""

from __future__ import annotations

from pathlib import Path

from brdfkit.errors import BRDFKitError

BOM = "\ufeff"


def read_text(path) -> str:
    """The UTF-8 text of ``path``, without a leading byte order mark (module doc)."""
    raw = Path(path).read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise BRDFKitError(f"{path}: not UTF-8 text (byte 0x{raw[e.start]:02x} at offset "
                           f"{e.start})") from None
    return text.removeprefix(BOM)
