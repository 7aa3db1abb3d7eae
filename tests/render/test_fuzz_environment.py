"""Environment maps fuzzed: a corrupt .exr or .npy is one BRDFKitError line naming the file.

Valid lat-long images (an .npy written by numpy, an .exr by OpenEXR, ZIP-compressed) are
mutated as the table readers' files are (tests/measured/test_fuzz_readers.py: truncated,
bytes flipped, random bytes inserted, header values replaced) and fully random bytes are
read as environments (``load_environment``, what ``render --env`` does). A crafted header
that declares a huge image is refused before anything that size is allocated (tracemalloc's
peak; OpenEXR allocates its pixel buffer through numpy, which tracemalloc sees).
"""

import re
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from brdfkit.errors import BRDFKitError
from brdfkit.render.environment import load_environment
from tests.measured.test_fuzz_readers import (
    FUZZ,
    binary_value,
    check_reader,
    mutations,
    peak_bytes,
    text_value,
)

IMAGE = np.random.default_rng(5).random((8, 16, 3))


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz-env")


def npy_bytes(work, array) -> bytes:
    np.save(work / "valid.npy", array)
    return (work / "valid.npy").read_bytes()


def exr_bytes(work) -> bytes:
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"RGB": IMAGE.astype(np.float32)}) as f:
        f.write(str(work / "valid.exr"))
    return (work / "valid.exr").read_bytes()


def test_valid_files_read(work):
    for base, suffix in ((npy_bytes(work, IMAGE), ".npy"), (exr_bytes(work), ".exr")):
        (work / f"ok{suffix}").write_bytes(base)
        env = load_environment(str(work / f"ok{suffix}"))
        np.testing.assert_allclose(env.rgb, IMAGE, rtol=1e-6)
    (work / "ok.npy").write_bytes(npy_bytes(work, np.asfortranarray(IMAGE)))
    np.testing.assert_array_equal(load_environment(str(work / "ok.npy")).rgb, IMAGE)


def test_npy(work):
    base = npy_bytes(work, IMAGE)

    @FUZZ
    @given(mutations(base, text_value(base, 1), text_value(base, 1), binary_value(base, 10)))
    def fuzz(data):
        check_reader(work / "t.npy", data, lambda p: load_environment(str(p)))

    fuzz()


@st.composite
def exr_window(draw, base: bytes):
    """The data window's corners replaced by random int32 (a crafted image size)."""
    i = base.find(b"dataWindow\0box2i\0") + len(b"dataWindow\0box2i\0") + 4
    box = draw(st.lists(st.integers(-2**31, 2**31 - 1) | st.sampled_from([0, 7, 15, 2**20]),
                        min_size=4, max_size=4))
    return base[:i] + struct.pack("<4i", *box) + base[i + 16:]


def test_exr(work):
    base = exr_bytes(work)

    @settings(FUZZ, max_examples=50)
    @given(mutations(base, binary_value(base, 300), exr_window(base), exr_window(base)))
    def fuzz(data):
        check_reader(work / "t.exr", data, lambda p: load_environment(str(p)))

    fuzz()


@pytest.mark.parametrize("header", [
    "{'descr': '<f8', 'fortran_order': False, 'shape': (100000, 100000, 3), }",
    "{'descr': '<f8', 'fortran_order': False, 'shape': (4611686018427387904, 4, 3), }",
    "{'descr': '|O', 'fortran_order': False, 'shape': (8, 16, 3), }",
    "{'descr': '<U4', 'fortran_order': False, 'shape': (8, 16, 3), }",
    "{'descr': [('r', '<f8')], 'fortran_order': False, 'shape': (8, 16), }",
    "{'descr': '<f8', 'fortran_order': False, 'shape': (8, 16, 3, 1), }",
])
def test_npy_crafted_header(work, header):
    path = work / "crafted.npy"
    head = header.encode().ljust(118) + b"\n"
    path.write_bytes(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(head)) + head + b"\0" * 512)
    assert peak_bytes(lambda p: load_environment(str(p)), path) < 2**20


@pytest.mark.parametrize("size", [(30000, 30000), (15, 70_000_000), (2**31 - 2, 0)])
def test_exr_crafted_window(work, size):
    base = exr_bytes(work)
    i = base.find(b"dataWindow\0box2i\0") + len(b"dataWindow\0box2i\0") + 4
    path = work / "crafted.exr"
    path.write_bytes(base[:i] + struct.pack("<4i", 0, 0, *size) + base[i + 16:])
    assert peak_bytes(lambda p: load_environment(str(p)), path) < 2**20


def test_not_an_image(work):
    (work / "negative.npy").write_bytes(npy_bytes(work, -IMAGE))
    with pytest.raises(BRDFKitError, match=re.escape(f"{work / 'negative.npy'}: an environment "
                                                     f"image must be finite and non-negative")):
        load_environment(str(work / "negative.npy"))
    with pytest.raises(BRDFKitError, match="not a file"):
        load_environment(str(work))
