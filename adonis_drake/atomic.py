"""Atomic writes: a file is written beside its target and renamed over it, so a reader (or a run
killed mid-write) sees the old file or the new one, never a part of one."""

import os
import pathlib
import tempfile
from collections.abc import Callable


def write_atomic(path: pathlib.Path | str, write: Callable[[pathlib.Path], None]) -> pathlib.Path:
    """Calls `write(tmp)` on a temporary file in `path`'s folder, then renames it to `path`; the
    temporary file is removed if anything fails; an OSError that does not name its file (pyarrow's)
    is raised again naming `path`. The file is readable by all (mkstemp creates 0600; run folders
    and plans are meant to be shared)."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(pathlib.Path(tmp))
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as e:
        pathlib.Path(tmp).unlink(missing_ok=True)
        if e.filename is None:
            raise type(e)(e.errno, e.strerror or str(e), str(path)) from e
        raise
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise
    return path
