"""Write a file so that it is either complete or not there: temp file, then os.replace;
and where brdfkit keeps the tables it computes once (:func:`tables_dir`).

The temporary file lives in the target's directory (same file system, so the
rename is atomic); on any failure it is removed and an existing target is left
as it was (DESIGN.md: nothing a user already had is overwritten by a failed run).
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_write(path, mode: str = "wb"):
    """Yield a file object open on a temporary sibling of ``path``; rename on success."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    try:
        text = {} if "b" in mode else {"encoding": "utf-8", "newline": ""}
        with os.fdopen(fd, mode, **text) as f:
            yield f
        os.chmod(tmp, _default_mode(path))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _default_mode(path: Path) -> int:
    """The mode of the file being replaced, or 0o666 less the umask for a new one."""
    if path.exists():
        return path.stat().st_mode & 0o7777
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def tables_dir(cache=None) -> Path:
    """``cache`` or $BRDFKIT_CACHE_DIR or platformdirs' user cache of brdfkit, + tables/:
    where tables computed at first use are kept (Kulla-Conty albedos, He's series)."""
    if cache is None:
        cache = os.environ.get("BRDFKIT_CACHE_DIR")
    if cache is None:
        import platformdirs

        cache = platformdirs.user_cache_dir("brdfkit")
    return Path(cache) / "tables"
