"""Run-folder files: text, CSV and the Parquet log written atomically (`atomic`), the CSV export,
provenance and hashes."""

from __future__ import annotations

import os
import pathlib
import platform
import subprocess
import sys
from typing import TYPE_CHECKING, Any

from adonis_drake.atomic import write_atomic
from adonis_drake.errors import AdonisError

if TYPE_CHECKING:  # pandas takes ~0.25 s to import; only the writers' callers need it
    import pandas as pd


def output_folder(path: pathlib.Path | str, option: str = "--out") -> pathlib.Path:
    """`path` as a folder to write into, created if missing; AdonisError naming `option` if it is a
    file, cannot be created, or cannot be written (e.g. a read-only file system), before any work."""
    path = pathlib.Path(path)
    if path.exists() and not path.is_dir():
        raise AdonisError(f"{option} {path}: exists and is not a folder; choose another {option}")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise AdonisError(f"{option} {path}: cannot be created ({e.strerror}); "
                          f"choose a folder you can write to") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise AdonisError(f"{option} {path}: cannot be written to (a read-only file system or no permission); "
                          f"choose a folder you can write to")
    return path


def write_text_atomic(path: pathlib.Path, text: str) -> pathlib.Path:
    """Writes `text` (UTF-8) to `path` atomically (`atomic.write_atomic`)."""
    return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_csv_atomic(path: pathlib.Path, frame: pd.DataFrame) -> pathlib.Path:
    """Writes a DataFrame as CSV (no index) atomically. Floats are written as their shortest repr,
    which reads back to the same bits."""
    return write_text_atomic(path, frame.to_csv(index=False, lineterminator="\n"))


# A run's log: one row per plant step (up to ~80 k rows of ~60 float64 columns). Parquet through
# pyarrow: zstd, and the byte-stream-split encoding for floats (it groups the bytes of each float by
# significance, so the slowly changing exponents and high mantissa bytes compress); bit-exact.
LOG_NAME = "log.parquet"


def write_log_atomic(path: pathlib.Path, frame: pd.DataFrame) -> pathlib.Path:
    """Writes a run's log (every column a number) as Parquet, atomically (temporary file, rename)."""
    import pandas as pd

    kinds = {column: dtype for column, dtype in frame.dtypes.items()
             if not (pd.api.types.is_float_dtype(dtype) or pd.api.types.is_integer_dtype(dtype))}
    if kinds:
        raise TypeError(f"{path}: a log's columns must be numbers; not {kinds}")
    floats = [str(c) for c, dtype in frame.dtypes.items() if pd.api.types.is_float_dtype(dtype)]
    return write_atomic(path, lambda tmp: frame.to_parquet(tmp, engine="pyarrow", index=False, compression="zstd",
                                                           use_dictionary=False, use_byte_stream_split=floats))


def export_log_csv(folder: pathlib.Path | str) -> list[pathlib.Path]:
    """Writes `log.csv` beside the log of a run folder, or of every run folder in a reproduction
    folder (one level down), as pandas writes CSV: each float as its shortest repr (the same bits
    read back). AdonisError if there is no log."""
    import pandas as pd

    folder = pathlib.Path(folder)
    logs = [folder / LOG_NAME] if (folder / LOG_NAME).is_file() else sorted(folder.glob(f"*/{LOG_NAME}"))
    if not logs:
        raise AdonisError(f"{folder}: no {LOG_NAME} here or in a run folder inside it")
    return [write_text_atomic(log.with_name("log.csv"), pd.read_parquet(log).to_csv(index=False, lineterminator="\n"))
            for log in logs]


def _git_commit() -> str | None:
    root = pathlib.Path(__file__).resolve().parents[1]
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                             timeout=5, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def environment_versions() -> dict[str, str]:
    """Versions of python, drake, numpy, pandas and this package."""
    from importlib.metadata import PackageNotFoundError, version

    import numpy
    import pandas

    from adonis_drake import __version__

    try:
        drake_version = version("drake")  # pydrake itself has no __version__
    except PackageNotFoundError:  # a source build of Drake, not the wheel
        drake_version = "unknown"
    return {
        "python": platform.python_version(),
        "drake": drake_version,
        "numpy": numpy.__version__,
        "pandas": pandas.__version__,
        "adonis_drake": __version__,
        "platform": platform.platform(),
    }


def provenance() -> dict[str, Any]:
    """What a manifest records about where a result came from: versions, git commit, command line."""
    return {"versions": environment_versions(), "git_commit": _git_commit(), "command_line": sys.argv}


def sha256_of(path: pathlib.Path) -> str:
    """SHA-256 of a file's bytes, hex."""
    import hashlib

    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()
