"""Run folders as transactions: complete, or not there.

A run writes into `TARGET.partial/` beside its target while holding an OS lock on `TARGET.lock`;
only when everything is written is the staging folder renamed to `TARGET` (with `--force`, the old
folder is moved aside and deleted only then, so it survives any failure of the new run). A run that
ends early (divergence, Ctrl-C, SIGTERM, a full disk, a bug) stays in `TARGET.partial/`, whose
`manifest.json` says `status` (`diverged`, `interrupted`, `failed`), when, in which subtask and why.
A folder killed outright keeps `status: running` with the pid that is gone.
"""

from __future__ import annotations

import datetime
import errno
import fcntl
import glob
import json
import os
import pathlib
import shutil
import sys
import time
from typing import Any

from adonis_drake.app.files import write_text_atomic
from adonis_drake.errors import AdonisError, interrupt_message

PARTIAL_SUFFIX = ".partial"
LOCK_SUFFIX = ".lock"
MANIFEST = "manifest.json"


class RunFolderError(AdonisError):
    """A run folder cannot be used: busy, unwritable, already there, incomplete or malformed."""


def now_iso() -> str:
    """The wall-clock time, UTC, for manifests."""
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def partial_path(target: pathlib.Path) -> pathlib.Path:
    """Where a run into `target` stages its files, and where an early end leaves them."""
    return target.with_name(target.name + PARTIAL_SUFFIX)


def read_manifest(folder: pathlib.Path) -> dict[str, Any]:
    """The folder's manifest.json as a dict; RunFolderError if missing or not a JSON object."""
    path = pathlib.Path(folder) / MANIFEST
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RunFolderError(f"{folder}: not a run folder (no {MANIFEST})") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise RunFolderError(f"{path}: not a readable JSON manifest ({e})") from None
    if not isinstance(manifest, dict):
        raise RunFolderError(f"{path}: expected a JSON object, got {type(manifest).__name__}")
    return manifest


def update_manifest(folder: pathlib.Path, **fields: Any) -> None:
    """Merges `fields` into the folder's manifest.json (atomically); creates it if missing."""
    path = pathlib.Path(folder) / MANIFEST
    try:
        manifest = read_manifest(folder)
    except RunFolderError:
        manifest = {}
    manifest.update(fields)
    write_text_atomic(path, json.dumps(manifest, indent=2, sort_keys=True, default=str) + "\n")


def _describe_partial(partial: pathlib.Path) -> str:
    try:
        manifest = read_manifest(partial)
    except RunFolderError:
        return "no readable manifest"
    status = manifest.get("status", "unknown")
    if status == "running":
        return f"status running, but its process (pid {manifest.get('pid')}) is gone: it was killed"
    return f"status {status}: {manifest.get('message', '')}".rstrip(": ")


def _holder(fd: int) -> str:
    """The pid in a lock file another process holds; it writes it just after taking the lock, so
    an empty file is read again for up to 0.2 s before it is "unknown"."""
    for _ in range(20):
        holder = os.pread(fd, 64, 0).decode(errors="replace").strip()
        if holder:
            return holder
        time.sleep(0.01)
    return "unknown"


class FolderLock:
    """An exclusive `fcntl.flock` on `TARGET.lock`, held while a run or an evaluation uses TARGET;
    the lock file holds the holder's pid. `busy_advice`: what the refusal tells the user to do."""

    def __init__(self, target: pathlib.Path, busy_advice: str = "wait for it to finish or choose another --out"):
        self.target = target
        self.path = target.with_name(target.name + LOCK_SUFFIX)
        self.busy_advice = busy_advice
        self._fd: int | None = None

    def acquire(self) -> None:
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            raise RunFolderError(f"cannot create the lock file {self.path}: {e.strerror}; "
                                 f"choose a folder you can write to") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise RunFolderError(f"{self.target}: another run (pid {holder}) is using this folder (lock "
                                 f"{self.path}); {self.busy_advice}") from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
        except OSError as e:  # e.g. no space left for the pid: nothing is written, the lock is dropped
            os.close(fd)
            raise RunFolderError(f"cannot write the lock file {self.path}: {e.strerror}; free some space or "
                                 f"choose another folder") from None
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing drops the lock; the file stays (removing it would race)
            self._fd = None


REPLACED_PREFIX = "."  # `.DIR.replaced-PID`: the old folder of a --force run, hidden until it is deleted


def remove_replaced(target: pathlib.Path) -> None:
    """Deletes the old folders that --force runs replaced by `target` (`.DIR.replaced-PID`, kept
    while the new one was put in place). One whose deletion was cut short (the process killed) goes
    the next time; one that cannot be deleted is named on stderr, never silently left for ever. The
    caller holds the target's lock, so no other run is using them."""
    for old in sorted(target.parent.glob(f"{REPLACED_PREFIX}{glob.escape(target.name)}.replaced-*")):
        try:
            shutil.rmtree(old)
        except OSError as e:
            print(f"adonis-drake: warning: {old}, the folder {target} replaced, cannot be deleted "
                  f"({e.strerror}: {e.filename}); delete it by hand", file=sys.stderr)


class StagedRunFolder:
    """`with StagedRunFolder(target, force) as staging:` write into `staging.path`; on a clean exit
    it becomes `target`, on an exception it stays `target.partial` with its status recorded."""

    def __init__(self, target: pathlib.Path | str, *, force: bool = False):
        self.target = pathlib.Path(target)
        self.path = partial_path(self.target)
        self.force = force
        self._lock = FolderLock(self.target)

    def __enter__(self) -> StagedRunFolder:
        self.open()
        return self

    def open(self) -> None:
        """Checks the target, takes the lock and creates an empty staging folder."""
        target = self.target
        if target.exists() and not target.is_dir():
            raise RunFolderError(f"{target}: exists and is not a folder; choose another --out")
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise RunFolderError(f"cannot create {target.parent}: {e.strerror}; choose another --out") from None
        self._lock.acquire()
        try:
            remove_replaced(target)
            if target.is_dir() and any(target.iterdir()) and not self.force:
                raise RunFolderError(f"{target}: run folder exists and is not empty; use --force to replace it "
                                     f"(the old folder is kept until the new run is complete)")
            if self.path.exists():
                if not self.force:
                    raise RunFolderError(f"{self.path}: holds an earlier run that ended early "
                                         f"({_describe_partial(self.path)}); look at it, remove it, or use --force")
                shutil.rmtree(self.path)
            self.path.mkdir()
            update_manifest(self.path, status="running", pid=os.getpid(), started_at=now_iso(),
                            target=str(self.target))
        except OSError as e:
            self._lock.release()
            raise RunFolderError(f"cannot create {self.path}: {e.strerror}; choose a folder you can write to") from None
        except BaseException:
            self._lock.release()
            raise

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc is None:
                try:
                    self.commit()
                except OSError as e:
                    raise RunFolderError(f"{self.target}: the complete run could not be put in place ({e.strerror}); "
                                         f"it is in {self.path}") from e
            else:
                self.record_early_end(exc)
                if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EACCES,
                                                              errno.EROFS, errno.EIO):
                    raise RunFolderError(f"{exc.filename or self.path}: {exc.strerror}; what was written is in "
                                         f"{self.path}") from exc
        finally:
            self._lock.release()
        return False

    def commit(self) -> None:
        """Marks the staging folder complete and renames it to the target, replacing an old one only now."""
        update_manifest(self.path, status="complete", finished_at=now_iso())
        old = None
        if self.target.exists():
            old = self.target.with_name(f"{REPLACED_PREFIX}{self.target.name}.replaced-{os.getpid()}")
            os.rename(self.target, old)
        os.rename(self.path, self.target)
        if old is not None:
            remove_replaced(self.target)

    def record_early_end(self, exc: BaseException) -> None:
        """Writes the status of a run that ended early into the staging folder's manifest, and adds
        where it is to the exception's message."""
        status, message = early_end_status(exc)
        try:
            update_manifest(self.path, status=status, message=message, ended_at=now_iso(),
                            **getattr(exc, "manifest_fields", {}))
        except OSError:  # e.g. the disk is full: the exception itself says what happened
            pass
        if isinstance(exc, (AdonisError, KeyboardInterrupt)):  # the messages the command line prints
            note = f"what was computed is in {self.path} (status: {status})"
            exc.args = (f"{exc.args[0]}; {note}",) if exc.args else (note,)


def early_end_status(exc: BaseException) -> tuple[str, str]:
    """(status, message) for the manifest of a run that ended with `exc`."""
    from adonis_drake.sim.simulate import SimulationDivergedError

    message = str(exc.args[0]) if exc.args else type(exc).__name__
    if isinstance(exc, SimulationDivergedError):
        return "diverged", message
    if isinstance(exc, KeyboardInterrupt):  # a bare one is Python's own, from Ctrl-C
        return "interrupted", interrupt_message(exc)
    if isinstance(exc, OSError) and exc.strerror:  # its args[0] is the bare errno ("OSError: 28")
        return "failed", f"{type(exc).__name__}: {exc.strerror}" + (f": {exc.filename}" if exc.filename else "")
    return "failed", f"{type(exc).__name__}: {message}"
