"""atomic_write and the output checks: errors name the user's path, never the temporary
file, and a failed write leaves what was there (brdfkit/files.py; issue 17)."""

import errno

import pytest

from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write, check_directory, check_output


def test_a_missing_directory_is_named_not_the_temporary_file(tmp_path):
    target = tmp_path / "nodir" / "x.xml"
    with pytest.raises(BRDFKitError) as e, atomic_write(target, "w") as f:
        f.write("never")
    assert str(e.value) == f"{target}: the directory {target.parent} does not exist"
    assert list(tmp_path.iterdir()) == []


def test_a_directory_in_the_way(tmp_path):
    with pytest.raises(BRDFKitError, match="a directory is there"), atomic_write(tmp_path):
        pass
    (tmp_path / "file").write_text("mine")
    with pytest.raises(BRDFKitError, match="file is not a directory"):
        check_output(tmp_path / "file" / "x.png")
    assert (tmp_path / "file").read_text() == "mine"


def test_a_failed_write_names_the_path_and_keeps_the_old_file(tmp_path):
    target = tmp_path / "x.json"
    target.write_text("mine")
    with pytest.raises(BRDFKitError) as e, atomic_write(target, "w") as f:
        f.write("half")
        raise OSError(errno.ENOSPC, "No space left on device")
    assert str(e.value) == f"{target}: cannot write it (No space left on device)"
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"] and target.read_text() == "mine"


def test_an_error_about_another_file_stays_that_error(tmp_path):
    with pytest.raises(FileNotFoundError) as e, atomic_write(tmp_path / "x.csv", "w"):
        open(tmp_path / "input.csv")
    assert e.value.filename == str(tmp_path / "input.csv")
    assert list(tmp_path.iterdir()) == []


def test_suffixes_and_directories(tmp_path):
    assert check_output(tmp_path / "a.PNG", "--out", {".png"}) == tmp_path / "a.PNG"
    with pytest.raises(BRDFKitError, match=r"a.xyz: --out must end in \.exr, \.png$"):
        check_output(tmp_path / "a.xyz", "--out", {".png", ".exr"})
    assert check_directory(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert not (tmp_path / "new").exists()  # checked, not made
    (tmp_path / "f").write_text("")
    with pytest.raises(BRDFKitError, match="a file is there; --out must be a directory"):
        check_directory(tmp_path / "f", "--out")
    with pytest.raises(BRDFKitError, match="f is not a directory"):
        check_directory(tmp_path / "f" / "sub")
