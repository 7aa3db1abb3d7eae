"""Every reader fuzzed: the only exception that may escape is BRDFKitError, in one line that
names the file.

Each reader gets valid files of its format mutated (truncated, bytes flipped, random bytes
inserted, header values replaced by random ones: huge, negative, NaN, text) and fully random
bytes. Readers: MERL .binary, ALTA, ASTM, long CSV, RGL tensor files, fit JSON
(FitResult.load), the pairs CSV of ``eval --pairs`` (read_pairs); environment maps are in
tests/render/test_fuzz_environment.py. A table read is also summarized (``table_info``, what
``brdfkit info`` does) and a fit evaluated, so a reader cannot hand on something that breaks
at first use. The crafted headers of issue 17 (a shape product that overflows, sizes past the
file) are tests of their own, with tracemalloc's peak showing that no reader allocates much
more than the file it reads.
"""

import json
import math
import re
import struct
import tracemalloc

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from brdfkit.cli import main
from brdfkit.errors import BRDFKitError
from brdfkit.fitting import FitResult, fit
from brdfkit.fitting.batch import run_batch
from brdfkit.measured import MeasuredBRDF, read_table, table_info, write_table
from brdfkit.measured.alta import OUTPUTS, PARAMS
from brdfkit.measured.csv import read_pairs
from brdfkit.measured.merl import DIMS
from brdfkit.measured.tensor import MAGIC
from brdfkit.models import make_model
from brdfkit.spectral.bands import Bands
from tests.measured.test_rgl import material, write_tensor

FUZZ = settings(max_examples=40, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
WI = np.array([[0.3, 0.0, math.sqrt(0.91)]])
WO = np.array([[-0.3, 0.1, math.sqrt(0.9)]])

# strategies -----------------------------------------------------------------------------
BIG = [0, 1, 2, 3, 255, 2**15, 2**16 - 1, 2**31 - 1, 2**31, 2**32 - 1, 2**32, 2**62,
       2**63 - 1, 2**63, 2**64 - 1]
"""Integers a crafted binary header uses: overflows of every width, zero, one."""

VALUES = st.one_of(
    st.integers(-2**70, 2**70).map(str),
    st.sampled_from(BIG).map(str),
    st.floats().map(repr),
    st.sampled_from(["", "nan", "-inf", "inf", "-1", "0", "1e308", "-1e400", "R,G,B", ",",
                     "nm", "550nm", "theta_i", "#", "{", "[]", "null", "degrees", "radians",
                     "VARS", "NUM_POINTS", "#DIM", "#VS", "#BRDFKIT_BANDS", *PARAMS, *OUTPUTS]),
    st.text(max_size=8),
).map(str.encode) | st.binary(max_size=8)
"""A random header or table value: numbers of every size, text, raw bytes, the formats' own
keywords (ALTA parametrizations among them)."""


def truncated(base: bytes):
    return st.integers(0, len(base)).map(lambda n: base[:n])


@st.composite
def flipped(draw, base: bytes):
    """Up to 8 bytes xor-ed with a random non-zero byte (invalid UTF-8 among them)."""
    out = bytearray(base)
    for _ in range(draw(st.integers(1, 8))):
        i = draw(st.integers(0, len(out) - 1))
        out[i] ^= draw(st.integers(1, 255))
    return bytes(out)


@st.composite
def inserted(draw, base: bytes):
    i = draw(st.integers(0, len(base)))
    return base[:i] + draw(st.binary(min_size=1, max_size=32)) + base[i:]


@st.composite
def text_value(draw, base: bytes, header_lines: int):
    """One value (a token between separators) of a line replaced, a header line most often."""
    lines = base.split(b"\n")
    top = min(header_lines, len(lines)) - 1
    i = draw(st.integers(0, top) | st.integers(0, len(lines) - 1))
    tokens = re.split(rb"([,\s]+)", lines[i])
    j = draw(st.integers(0, len(tokens) - 1))
    tokens[j] = draw(VALUES)
    lines[i] = b"".join(tokens)
    return b"\n".join(lines)


@st.composite
def binary_value(draw, base: bytes, header: int):
    """An integer of 1, 2, 4 or 8 bytes written over the first ``header`` bytes."""
    width = draw(st.sampled_from([1, 2, 4, 8]))
    i = draw(st.integers(0, max(0, min(header, len(base)) - width)))
    value = draw(st.sampled_from(BIG) | st.integers(0, 2**64 - 1)) % 2 ** (8 * width)
    return base[:i] + value.to_bytes(width, "little") + base[i + width:]


def mutations(base: bytes, *header):
    return st.one_of(st.binary(max_size=600), truncated(base), flipped(base), inserted(base),
                     *header)


def check_reader(path, data: bytes, read):
    """Write ``data`` to ``path`` and read it: a result, or one BRDFKitError line naming it."""
    path.write_bytes(data)
    try:
        read(path)
    except BRDFKitError as e:
        message = str(e)
        assert "\n" not in message, message
        assert str(path) in message, message
        event("refused")
    else:
        event("read")


def read_and_summarize(path):
    table = read_table(path)
    table_info(table)


# valid files ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def scattered():
    rng = np.random.default_rng(3)
    t = np.arccos(rng.uniform(0.1, 1, (2, 12)))
    p = rng.uniform(0, 2 * np.pi, (2, 12))
    w = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)
    model = make_model("blinn-phong")
    return MeasuredBRDF.from_samples(w[0], w[1], model.eval(w[0], w[1], "rgb"), Bands.rgb(),
                                     weights=rng.uniform(0.5, 1, 12),
                                     metadata={"license": "CC0"})


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def written(table, path) -> bytes:
    write_table(table, path)
    return path.read_bytes()


@pytest.fixture(scope="module")
def fit_json(work, scattered) -> bytes:
    result = fit(make_model("lambert"), scattered, loss="l2", seed=0, global_evals=20)
    return result.save(work / "valid-fit.json").read_bytes()


def test_csv(work, scattered):
    base = written(scattered, work / "valid.csv")

    @FUZZ
    @given(mutations(base, text_value(base, 2)))
    def fuzz(data):
        check_reader(work / "t.csv", data, read_and_summarize)

    fuzz()


def test_pairs(work):
    base = (b"# pairs\ntheta_i,phi_i,theta_o,phi_o,note\n30,0,30,180,1\n0,0,45,90,2\n"
            b"60,10,20,200,3\n")
    (work / "valid-pairs.csv").write_bytes(base)
    assert read_pairs(work / "valid-pairs.csv").shape == (3, 4)

    @FUZZ
    @given(mutations(base, text_value(base, 2)))
    def fuzz(data):
        check_reader(work / "p.csv", data, read_pairs)

    fuzz()


def test_alta(work, scattered):
    base = written(scattered, work / "valid.alta")

    @FUZZ
    @given(mutations(base, text_value(base, 6)))
    def fuzz(data):
        check_reader(work / "t.alta", data, read_and_summarize)

    fuzz()


def test_astm(work, scattered):
    base = written(scattered, work / "valid.astm")

    @FUZZ
    @given(mutations(base, text_value(base, 4)))
    def fuzz(data):
        check_reader(work / "t.astm", data, read_and_summarize)

    fuzz()


def test_merl(work):
    rng = np.random.default_rng(4)
    values = rng.uniform(-0.1, 1, 3 * int(np.prod(DIMS)))
    base = np.asarray(DIMS, "<i4").tobytes() + values.astype("<f8").tobytes()
    header = binary_value(base, 12)

    @settings(FUZZ, max_examples=30)
    @given(st.one_of(st.binary(max_size=600), truncated(base), header, header,
                     flipped(base[:64]).map(lambda b: b + base[64:])))
    def fuzz(data):
        check_reader(work / "t.binary", data, read_table)

    fuzz()


def tensor_entries(raw: bytes):
    """The header entries [name, dtype code, offset, shape] of a tensor file, and its end."""
    (count,) = struct.unpack_from("<I", raw, len(MAGIC) + 2)
    pos, entries = len(MAGIC) + 6, []
    for _ in range(count):
        (n,) = struct.unpack_from("<H", raw, pos)
        name = raw[pos + 2:pos + 2 + n]
        ndim, code, offset = struct.unpack_from("<HBQ", raw, pos + 2 + n)
        pos += 2 + n + 11
        entries.append([name, code, offset, list(struct.unpack_from("<" + "Q" * ndim, raw, pos))])
        pos += 8 * ndim
    return entries, pos


def pack_tensor(entries, body: bytes) -> bytes:
    head = MAGIC + struct.pack("<BBI", 1, 0, len(entries))
    for name, code, offset, shape in entries:
        head += (struct.pack("<H", len(name)) + name + struct.pack("<HBQ", len(shape), code,
                                                                   offset)
                 + struct.pack("<" + "Q" * len(shape), *shape))
    return head + body


@st.composite
def tensor_field(draw, base: bytes):
    """One field's dtype code, offset or a shape entry replaced by a random integer."""
    entries, end = tensor_entries(base)
    entry = draw(st.sampled_from(entries))
    value = draw(st.sampled_from(BIG) | st.integers(0, 2**64 - 1))
    what = draw(st.sampled_from(["code", "offset", "shape"]))
    if what == "code":
        entry[1] = value % 256
    elif what == "offset":
        entry[2] = value
    else:
        entry[3][draw(st.integers(0, len(entry[3]) - 1))] = value
    return pack_tensor(entries, base[end:])


def test_rgl(work):
    base = write_tensor(work / "valid.bsdf", **material()).read_bytes()
    entries, end = tensor_entries(base)
    assert pack_tensor(entries, base[end:]) == base

    @FUZZ
    @given(mutations(base, binary_value(base, end), tensor_field(base), tensor_field(base)))
    def fuzz(data):
        check_reader(work / "t.bsdf", data, read_and_summarize)

    fuzz()


JSON = st.recursive(st.none() | st.booleans() | st.integers(-2**70, 2**70) | st.floats()
                    | st.text(max_size=8),
                    lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=6), inner, max_size=4), max_leaves=8)


@st.composite
def fit_field(draw, base: bytes):
    """A field of the fit result, or of one of its parameters, replaced by random JSON."""
    d = json.loads(base)
    target = d
    if draw(st.booleans()):
        target = d["parameters"][draw(st.sampled_from(sorted(d["parameters"])))]
        if not isinstance(target, dict):
            target = d["parameters"]
    key = draw(st.sampled_from(sorted(target)) | st.text(max_size=6))
    if draw(st.integers(0, 4)) == 0:
        target.pop(key, None)
    else:
        target[key] = draw(JSON)
    return json.dumps(d).encode()


def load_and_eval(path):
    FitResult.load(path).eval(WI, WO, "rgb")


def test_fit_json(work, fit_json):
    @FUZZ
    @given(mutations(fit_json, fit_field(fit_json), fit_field(fit_json)))
    def fuzz(data):
        check_reader(work / "fit.json", data, load_and_eval)

    fuzz()


# the crafted inputs of issue 17 -----------------------------------------------------------
def peak_bytes(read, path) -> int:
    """tracemalloc's peak (numpy's buffers included) while ``read(path)`` fails."""
    tracemalloc.start()
    try:
        with pytest.raises(BRDFKitError, match=re.escape(str(path))):
            read(path)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("shape", [[2**62, 4, 1, 1, 1], [2**32, 2**32, 1, 1, 1],
                                   [2**63 - 1, 1, 1, 1, 1], [1, 5, 3, 8, 2**40]])
def test_rgl_shape_overflow(work, shape):
    """A shape whose element count overflows 64 bits (or only exceeds the file)."""
    base = write_tensor(work / "valid.bsdf", **material()).read_bytes()
    entries, end = tensor_entries(base)
    next(e for e in entries if e[0] == b"rgb")[3] = shape
    path = work / "overflow.bsdf"
    path.write_bytes(pack_tensor(entries, base[end:]))
    assert peak_bytes(read_table, path) < 4 * len(base) + 2**20


@pytest.mark.parametrize("header", [
    "#DIM 3 1000000000000", "#DIM 3 4294967297\n#BRDFKIT_BANDS 500 600",
    "#DIM 3 3\n" + "#VS 2\n" * 3 + "#BRDFKIT_BANDS 1e400 2 3", "#DIM 3 1\n#VS 3000000000",
    "#DIM 99999999999999999999 1", "#DIM 3 2\n#BRDFKIT_BANDS 500 x",
])
def test_alta_crafted_header(work, header):
    path = work / "crafted.alta"
    path.write_text(f"#ALTA HEADER BEGIN\n{header}\n#PARAM_IN ISOTROPIC_TV_TL_DPHI\n"
                    f"#ALTA HEADER END\n0.1 0.2 0.3 0.5\n")
    assert peak_bytes(read_table, path) < 2**20


def test_merl_dims_beyond_the_file(work):
    path = work / "dims.binary"
    path.write_bytes(np.array([2**31 - 1] * 3, "<i4").tobytes() + b"\0" * 64)
    assert peak_bytes(read_table, path) < 2**20


# non-UTF-8 text: one line at the command line, a failed pair in a batch ------------------
def not_utf8(data: bytes, at: int) -> bytes:
    return data[:at] + b"\xff" + data[at:]


@pytest.mark.parametrize("suffix", [".csv", ".alta", ".astm"])
def test_non_utf8_table(work, scattered, suffix):
    path = work / f"latin{suffix}"
    path.write_bytes(not_utf8(written(scattered, work / f"valid{suffix}"), 12))
    with pytest.raises(BRDFKitError, match=re.escape(f"{path}: not UTF-8 text (byte 0xff at "
                                                     f"offset 12)")):
        read_table(path)


def test_non_utf8_cli(work, scattered, fit_json, capsys):
    table = work / "latin.csv"
    table.write_bytes(not_utf8(written(scattered, work / "valid.csv"), 5))
    pairs = work / "latin-pairs.csv"
    pairs.write_bytes(b"theta_i,phi_i,theta_o,phi_o\n30,0,30,\xff180\n")
    fit_path = work / "latin-fit.json"
    fit_path.write_bytes(not_utf8(fit_json, 3))
    out = work / "converted.alta"
    runs = [(["info", str(table)], table, 5), (["convert", str(table), str(out)], table, 5),
            (["fit", str(table), "--model", "lambert"], table, 5),
            (["eval", "lambert", "--pairs", str(pairs)], pairs, 36),
            (["eval", str(fit_path), "--wi", "30,0", "--wo", "30,180"], fit_path, 3)]
    for argv, path, offset in runs:
        capsys.readouterr()
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err == (f"brdfkit: error: {path}: not UTF-8 text (byte 0xff at offset "
                       f"{offset})\n"), argv
    assert not out.exists()


def test_non_utf8_table_is_a_failed_pair_in_a_batch(work, scattered, tmp_path):
    good, bad = tmp_path / "good.csv", tmp_path / "bad.csv"
    bad.write_bytes(not_utf8(written(scattered, good), 0))
    counts = run_batch([good, bad], ["lambert"], tmp_path / "out", workers=1,
                       options={"loss": "l2", "global_evals": 20})
    assert (counts["fitted"], counts["failed"]) == (1, 1)
