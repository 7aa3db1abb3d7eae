"""Write a file so that it is either complete or not there: temp file, then os.replace;
check output paths before the work that fills them; and where brdfkit keeps the tables
it computes once (:func:`tables_dir`).

The temporary file lives in the target's directory (same file system, so the
rename is atomic); on any failure or interrupt (SIGINT, SIGTERM: brdfkit.interrupts)
it is removed and an existing target is left as it was (DESIGN.md: nothing a user
already had is overwritten by a failed run). Errors name the user's path, never the
temporary file.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

from brdfkit import interrupts
from brdfkit.errors import BRDFKitError


def check_output(path, what: str = "the output", suffixes=None) -> Path:
    """``path`` as a Path, once a file can be written there: it is not a directory, its
    directory exists and is writable, and its suffix (lower case) is one of ``suffixes``
    where given; else a BRDFKitError naming ``path``. Commands call it before the work
    whose result goes there."""
    path = Path(path)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise BRDFKitError(f"{path}: {what} must end in "
                           f"{', '.join(sorted(s for s in suffixes if s))}")
    if path.is_dir():
        raise BRDFKitError(f"{path}: a directory is there; {what} must be a file")
    _check_writable_dir(path, path.parent)
    return path


def check_directory(path, what: str = "the output directory") -> Path:
    """``path`` as a Path, once it is a writable directory or can be made one (its first
    existing ancestor is a writable directory); else a BRDFKitError naming ``path``."""
    path = Path(path)
    existing = next(p for p in (path, *path.parents) if p.exists() or p == Path(p.anchor))
    if existing == path and not path.is_dir():
        raise BRDFKitError(f"{path}: a file is there; {what} must be a directory")
    _check_writable_dir(path, existing)
    return path


def _check_writable_dir(path: Path, directory: Path) -> None:
    if not directory.is_dir():
        raise BRDFKitError(f"{path}: {directory} is not a directory" if directory.exists()
                           else f"{path}: the directory {directory} does not exist")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise BRDFKitError(f"{path}: the directory {directory} is not writable")


@contextmanager
def atomic_write(path, mode: str = "wb"):
    """Yield a file object open on a temporary sibling of ``path``; rename on success
    (not after an interrupt: brdfkit.interrupts). Errors name ``path``."""
    path = check_output(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
        text = {} if "b" in mode else {"encoding": "utf-8", "newline": ""}
        with os.fdopen(fd, mode, **text) as f:
            yield f
        os.chmod(tmp, _default_mode(path))
        interrupts.check()
        os.replace(tmp, path)
    except OSError as e:
        _remove(tmp)
        if tmp is not None and e.filename not in (None, tmp):
            raise  # about another file (one read while writing this)
        raise BRDFKitError(f"{path}: cannot write it ({e.strerror or e})") from None
    except BaseException:
        _remove(tmp)
        raise


def _remove(tmp) -> None:
    if tmp is not None:
        Path(tmp).unlink(missing_ok=True)


def _default_mode(path: Path) -> int:
    """The mode of the file being replaced, or 0o666 less the umask for a new one."""
    if path.exists():
        return path.stat().st_mode & 0o7777
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def cache_root(cache=None) -> Path:
    """``cache`` or $BRDFKIT_CACHE_DIR or platformdirs' user cache of brdfkit: where
    brdfkit keeps what it computes or fetches once (never inside the installed package)."""
    if cache is None:
        cache = os.environ.get("BRDFKIT_CACHE_DIR")
    if cache is None:
        import platformdirs

        cache = platformdirs.user_cache_dir("brdfkit")
    return Path(cache)


def tables_dir(cache=None) -> Path:
    """:func:`cache_root` + tables/: where tables computed at first use are kept
    (Kulla-Conty albedos, He's series)."""
    return cache_root(cache) / "tables"
