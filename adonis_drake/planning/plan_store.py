"""Plans as data: the planners' key postures stored as NumPy `.npz` files, keyed by every input.

A plan is looked up, in order, in this process's memory, in `data/plans/` (the plans of every
committed scenario, shipped with the code and written by `make plans`), and in the user's cache
`.cache/plans/`; else it is planned (with progress) and written to the cache. A file's name is its
key: the SHA-256 of everything that shapes the plan, the planner's own inputs (the dance, the model,
the settings, the planner's source) and the versions of what solves it (Drake, whose wheel carries
SNOPT and IPOPT, NumPy and SciPy). Changed inputs give a new key, so a stale file is never read.

A file holds the postures as arrays and a small JSON header (format, kind, key, notes); it is read
with `allow_pickle=False` and has no size limit. A file that cannot be read (truncated, corrupt, of
another format) is replanned with one warning line.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import pathlib
import sys
import zipfile
from collections.abc import Callable, Iterator
from importlib.metadata import PackageNotFoundError, version

import numpy as np

from adonis_drake.atomic import write_atomic
from adonis_drake.errors import AdonisError
from adonis_drake.model import JOINT_NAMES, NUM_DOF, REPO_ROOT
from adonis_drake.planning.key_postures import KeyPosture, PosturePlan, ViaPosture

PLAN_FORMAT = 1  # of the .npz layout below; part of every key
SHIPPED_DIR = REPO_ROOT / "data" / "plans"
CACHE_DIR = REPO_ROOT / ".cache" / "plans"
REFRESH_COMMAND = "make plans"

# This process's plans, by (kind, key), with the file each came from (None: planned, not cached).
_memo: dict[tuple[str, str], tuple[PosturePlan, pathlib.Path | None]] = {}
used: set[tuple[str, str]] = set()  # every plan asked for, by (kind, key); its file is in `_memo`
_planning_allowed = True


class PlanNotShippedError(AdonisError):
    """A plan that `shipped_only` asked for is not in data/plans/ (stale, or never written)."""


@functools.cache
def solver_versions() -> dict[str, str]:
    """Versions of what computes a plan: Drake (with its bundled SNOPT and IPOPT), NumPy, SciPy."""
    out = {}
    for package in ("drake", "numpy", "scipy"):
        try:
            out[package] = version(package)
        except PackageNotFoundError:  # e.g. a source build of Drake
            out[package] = "unknown"
    return out


def plan_key(kind: str, inputs: dict) -> str:
    """SHA-256 of a plan's kind, its planner's `inputs` (JSON-able), the file format and the solvers'
    versions."""
    payload = json.dumps({"kind": kind, "format": PLAN_FORMAT, "versions": solver_versions(), "inputs": inputs},
                         sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()


def sources_sha256(*paths: str | pathlib.Path) -> list[str]:
    """SHA-256 of each source file (a planner's modules: a changed planner never reuses an older plan)."""
    return [hashlib.sha256(pathlib.Path(p).read_bytes()).hexdigest() for p in paths]


def postures_digest(postures: PosturePlan) -> str:
    """SHA-256 of the postures' numbers and flags (a plan planned from another plan is keyed by it;
    the notes only describe, and are left out)."""
    digest = hashlib.sha256()
    for array in _arrays(postures).values():
        digest.update(np.ascontiguousarray(array).tobytes())
    return digest.hexdigest()


def plan_path(directory: pathlib.Path, kind: str, key: str) -> pathlib.Path:
    """Where the plan of `kind` with `key` is stored under `directory`."""
    return directory / kind / f"{key}.npz"


def stored_postures(kind: str, key: str, plan: Callable[[], PosturePlan], *,
                    cache_dir: pathlib.Path | None = CACHE_DIR) -> PosturePlan:
    """The plan of `kind` under `key`: from memory, the shipped plans or the cache (module docstring),
    else `plan()`, then written to `cache_dir` (None: not cached)."""
    shipped = plan_path(SHIPPED_DIR, kind, key)
    if not _planning_allowed and not shipped.is_file():
        raise PlanNotShippedError(f"{shipped}: no shipped {kind.replace('_', ' ')} plan with this key (the plan's "
                                  f"inputs changed, or it was never written); run `{REFRESH_COMMAND}` and commit "
                                  f"{SHIPPED_DIR.relative_to(REPO_ROOT)}/")
    if (kind, key) in _memo:
        used.add((kind, key))
        return _memo[(kind, key)][0]
    candidates = [shipped] + ([plan_path(cache_dir, kind, key)] if cache_dir is not None else [])
    for path in candidates:
        if path.is_file():
            try:
                postures = load_postures(path)
            except PlanFileError as e:
                print(f"warning: {e}; planning again", file=sys.stderr, flush=True)
                continue
            _memo[(kind, key)] = postures, path
            used.add((kind, key))
            return postures
    postures = plan()
    path = None
    if cache_dir is not None:
        try:
            path = save_postures(plan_path(cache_dir, kind, key), postures, kind=kind, key=key)
        except OSError as e:  # a read-only or full disk costs the cache, not the plan just made
            print(f"warning: the plan could not be cached in {cache_dir} ({e}); it will be planned again next time",
                  file=sys.stderr, flush=True)
    _memo[(kind, key)] = postures, path
    used.add((kind, key))
    return postures


def source_file(kind: str, key: str) -> pathlib.Path | None:
    """The file this process read (or wrote) the plan of `kind` with `key` from; None if it was
    planned without a cache."""
    return _memo[(kind, key)][1]


@contextlib.contextmanager
def shipped_only() -> Iterator[None]:
    """Within: a plan that is not in data/plans/ raises PlanNotShippedError instead of being planned."""
    global _planning_allowed
    before, _planning_allowed = _planning_allowed, False
    try:
        yield
    finally:
        _planning_allowed = before


class PlanFileError(AdonisError):
    """A plan file that cannot be read as one (truncated, corrupt, of another format)."""


def _arrays(postures: PosturePlan) -> dict[str, np.ndarray]:
    """The postures' numbers: one row of 20 joint angles (deg, JOINT_NAMES order) per key posture and
    per via, with the vias' owners and fractions."""
    keys, vias = postures.postures, [(k, v) for k, p in enumerate(postures.postures) for v in p.vias]
    return {
        "subtask": np.array([p.subtask for p in keys], dtype=np.int64),
        "timed": np.array([p.timed for p in keys], dtype=bool),
        "joints_deg": np.array([[p.joints_deg[n] for n in JOINT_NAMES] for p in keys],
                               dtype=float).reshape(-1, NUM_DOF),
        "via_owner": np.array([k for k, _ in vias], dtype=np.int64),
        "via_fraction": np.array([v.fraction for _, v in vias], dtype=float),
        "via_joints_deg": np.array([[v.joints_deg[n] for n in JOINT_NAMES] for _, v in vias],
                                   dtype=float).reshape(-1, NUM_DOF),
    }


def save_postures(path: pathlib.Path, postures: PosturePlan, *, kind: str, key: str) -> pathlib.Path:
    """Writes `postures` to `path` (.npz) atomically: a temporary file in the same folder, renamed."""
    header = {"format": PLAN_FORMAT, "kind": kind, "key": key, "source": postures.source,
              "joints": list(JOINT_NAMES), "versions": solver_versions(),
              "notes": [p.note for p in postures.postures],
              "via_notes": [v.note for p in postures.postures for v in p.vias]}
    arrays = _arrays(postures)

    def write(tmp: pathlib.Path) -> None:
        with tmp.open("wb") as f:  # a file object: given a path, numpy would add ".npz" to the temporary name
            np.savez_compressed(f, header=np.array(json.dumps(header, sort_keys=True)), **arrays)
    return write_atomic(path, write)


def load_postures(path: pathlib.Path) -> PosturePlan:
    """The postures in a plan file; PlanFileError naming the file if it cannot be read as one."""
    try:
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            arrays = {name: data[name] for name in ("subtask", "timed", "joints_deg", "via_owner", "via_fraction",
                                                    "via_joints_deg")}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        raise PlanFileError(f"{path}: not a readable plan file ({type(e).__name__}: {e})") from None
    if not isinstance(header, dict) or header.get("format") != PLAN_FORMAT or header.get("joints") != list(JOINT_NAMES):
        raise PlanFileError(f"{path}: a plan file of another format or model")
    n, m = len(arrays["subtask"]), len(arrays["via_owner"])
    shapes = {"timed": (n,), "joints_deg": (n, NUM_DOF), "via_fraction": (m,), "via_joints_deg": (m, NUM_DOF)}
    wrong = [name for name, shape in shapes.items() if arrays[name].shape != shape]
    if m and not wrong and not (0 <= arrays["via_owner"].min() and arrays["via_owner"].max() < n):
        wrong = ["via_owner"]
    if wrong or len(header.get("notes", ())) != n or len(header.get("via_notes", ())) != m:
        raise PlanFileError(f"{path}: inconsistent plan arrays {wrong or ['notes']}")
    via_notes = iter(header["via_notes"])
    postures = [KeyPosture(subtask=int(arrays["subtask"][k]), note=header["notes"][k], timed=bool(arrays["timed"][k]),
                           joints_deg=_by_name(arrays["joints_deg"][k]), vias=[]) for k in range(n)]
    for owner, fraction, joints in zip(arrays["via_owner"], arrays["via_fraction"], arrays["via_joints_deg"],
                                       strict=True):
        postures[int(owner)].vias.append(ViaPosture(fraction=float(fraction), note=next(via_notes),
                                                    joints_deg=_by_name(joints)))
    return PosturePlan(source=header.get("source", ""), postures=postures)


def _by_name(row: np.ndarray) -> dict[str, float]:
    return {name: float(x) for name, x in zip(JOINT_NAMES, row, strict=True)}
