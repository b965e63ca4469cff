"""A run that would only repeat itself is kept, not simulated again.

The simulation is deterministic: the same scenario, dance and plans, run by the same code on the
same versions of Drake and the rest, give the same log to the bit. So `reproduce` into a folder
that already holds a complete reproduction keeps each run whose manifest records the same inputs
(`input_sha256`), the same code and shipped data (`code_sha256`) and the same versions, and whose
log and tables still have the hashes recorded when they were written; every other run is simulated.
A kept run's manifest says so (`kept_from`), and `--rerun` simulates everything.
"""

from __future__ import annotations

import hashlib
import pathlib
import shutil
from typing import Any

from adonis_drake.app.files import LOG_NAME, environment_versions, sha256_of
from adonis_drake.app.run_folder import RunFolderError, read_manifest, update_manifest
from adonis_drake.model import REPO_ROOT

# What shapes a run besides its own inputs: the package's code, the body model and the shipped plans.
CODE_ROOTS = ("adonis_drake", "models", "data/plans")
CODE_SUFFIXES = (".py", ".urdf", ".sdf", ".obj", ".yaml", ".npz", ".json")

# The files a run writes from its simulation, whose hashes its manifest keeps.
RUN_OUTPUTS = (LOG_NAME, "subtasks.csv", "evaluation.csv")


def code_hash(root: pathlib.Path = REPO_ROOT) -> str:
    """SHA-256 of every code, model and shipped-plan file (names and bytes, in sorted order)."""
    digest = hashlib.sha256()
    for top in CODE_ROOTS:
        for path in sorted((root / top).rglob("*")):
            if path.is_file() and path.suffix in CODE_SUFFIXES and "__pycache__" not in path.parts:
                digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def output_hashes(folder: pathlib.Path) -> dict[str, str]:
    """{file: sha256} of a run folder's log and tables."""
    return {name: sha256_of(folder / name) for name in RUN_OUTPUTS}


def why_not_kept(previous: pathlib.Path, input_sha256: str, code_sha256: str) -> str | None:
    """None if the run folder `previous` may stand for a run with these inputs and this code; else
    why not, in a few words (for the line `reproduce` prints)."""
    try:
        manifest = read_manifest(previous)
    except RunFolderError:
        return "no earlier run"
    if manifest.get("status") != "complete":
        return f"the earlier run did not complete (status: {manifest.get('status')})"
    checks: list[tuple[str, Any, Any]] = [
        ("inputs", manifest.get("input_sha256"), input_sha256),
        ("code", manifest.get("code_sha256"), code_sha256),
        ("versions", manifest.get("versions"), environment_versions()),
    ]
    for what, stored, now in checks:
        if stored != now:
            return f"its {what} changed" if stored is not None else f"its manifest records no {what}"
    recorded = manifest.get("outputs_sha256") or {}
    for name in RUN_OUTPUTS:
        if not (previous / name).is_file():
            return f"its {name} is missing"
        if recorded.get(name) != sha256_of(previous / name):
            return f"its {name} is not the file the run wrote"
    return None


def keep_run(previous: pathlib.Path, folder: pathlib.Path) -> None:
    """Copies the run folder `previous` (of a reproduction folder) to `folder`, which must not
    exist, and records in its manifest which reproduction it comes from."""
    shutil.copytree(previous, folder)
    reproduction = read_manifest(previous.parent)  # the reproduction it was part of
    update_manifest(folder, kept_from={"reproduction_finished_at": reproduction.get("finished_at"),
                                       "git_commit": read_manifest(previous).get("git_commit")})
