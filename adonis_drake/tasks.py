"""The dance as data: typed dataclasses loaded from YAML and validated against the model.

A task is a sequence of subtasks, each moving one hand toward a goal in the frame that suits it
(paper Section 4): a joint-space posture (optionally with the palm normal pointing down or up in
the world), or a Cartesian palm target at a body landmark plus an offset in the torso frame.
Every problem raises `TaskError`, naming the file, the field and what was expected, before any
simulation starts.
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
import math
import pathlib
from dataclasses import dataclass, field
from typing import Any

from pydrake.common.yaml import yaml_load_typed

from adonis_drake.model import HANDS, JOINT_NAMES, LANDMARK_NAMES

REPO_ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_TASK_PATH = REPO_ROOT / "tasks" / "macarena.yaml"

GOAL_KINDS = ("joint_posture", "cartesian")
PALM_NORMALS = ("", "down", "up")


class TaskError(ValueError):
    """A dance, plan or config file is invalid; the message names the file, field and expectation."""

    def __init__(self, path: "pathlib.Path | str | None", field_name: str, message: str):
        self.path = str(path) if path is not None else "<data>"
        self.field = field_name
        super().__init__(f"{self.path}: {field_name}: {message}")


@dataclass
class Goal:
    """Where the moving hand must get to by the end of the subtask."""

    # "joint_posture" (subtasks 1-4) or "cartesian" (5-12).
    kind: str = ""
    # joint_posture: goal angles of the joints that matter, degrees, by joint name.
    joints_deg: dict[str, float] = field(default_factory=dict)
    # joint_posture: "down" or "up" if the palm normal must point that way in the world, else "".
    palm_normal: str = ""
    # cartesian: the landmark the palm centre goes to (see model.LANDMARK_NAMES).
    landmark: str = ""
    # cartesian: offset of the target from the landmark, m, in the torso frame.
    offset_T_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclass
class Subtask:
    """One step of the dance."""

    id: int = 0  # 1-based position in the dance, as the paper numbers them
    description: str = ""  # the paper's wording
    hand: str = ""  # the moving hand: "right" or "left"
    duration_s: float = 0.0  # nominal duration, s
    goal: Goal = field(default_factory=Goal)


@dataclass
class Task:
    """A dance: an ordered list of subtasks."""

    name: str = ""
    source: str = ""  # where the wording and timing come from
    subtasks: list[Subtask] = field(default_factory=list)

    def subtask(self, subtask_id: int) -> Subtask:
        """The subtask with this id."""
        for s in self.subtasks:
            if s.id == subtask_id:
                return s
        raise KeyError(subtask_id)

    @property
    def duration_s(self) -> float:
        """Sum of the nominal durations, s."""
        return sum(s.duration_s for s in self.subtasks)


def _finite(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def load_yaml_typed(path: pathlib.Path | str, schema: type) -> Any:
    """Loads a YAML file into `schema` with Drake's typed loader, raising TaskError on any problem."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise TaskError(path, "<file>", "no such file")
    try:
        return yaml_load_typed(schema=schema, filename=str(path))
    except (RuntimeError, ValueError, TypeError, KeyError, AssertionError) as e:
        raise TaskError(path, "<yaml>", f"does not match the {schema.__name__} schema: {e}") from e


def load_task(path: pathlib.Path | str = DEFAULT_TASK_PATH, *, limits_deg: dict[str, tuple[float, float]] | None
              = None) -> Task:
    """Loads and validates a dance file; `limits_deg` (joint -> (lo, hi)) also checks joint limits."""
    task = load_yaml_typed(path, Task)
    validate_task(task, path, limits_deg=limits_deg)
    return task


def validate_task(task: Task, path: "pathlib.Path | str | None" = None, *,
                  limits_deg: dict[str, tuple[float, float]] | None = None) -> None:
    """Checks names, sizes, numbers and ranges; raises TaskError at the first problem."""
    if not task.subtasks:
        raise TaskError(path, "subtasks", "the dance is empty; expected at least one subtask")
    seen: set[int] = set()
    for k, s in enumerate(task.subtasks):
        where = f"subtasks[{k}]"
        if not isinstance(s.id, int) or isinstance(s.id, bool) or s.id < 1:
            raise TaskError(path, f"{where}.id", f"expected a positive integer, got {s.id!r}")
        if s.id in seen:
            raise TaskError(path, f"{where}.id", f"duplicate subtask id {s.id}")
        seen.add(s.id)
        if s.hand not in HANDS:
            raise TaskError(path, f"{where}.hand", f"unknown hand {s.hand!r}; expected one of {list(HANDS)}")
        if not _finite(s.duration_s) or s.duration_s <= 0:
            raise TaskError(path, f"{where}.duration_s", f"expected a finite duration > 0 s, got {s.duration_s!r}")
        _validate_goal(s.goal, s.hand, path, f"{where}.goal", limits_deg)


def _validate_goal(goal: Goal, hand: str, path, where: str, limits_deg) -> None:
    if goal.kind not in GOAL_KINDS:
        raise TaskError(path, f"{where}.kind", f"unknown goal kind {goal.kind!r}; expected one of {list(GOAL_KINDS)}")
    if goal.kind == "joint_posture":
        if not goal.joints_deg:
            raise TaskError(path, f"{where}.joints_deg", "expected at least one joint angle for a joint_posture goal")
        validate_joint_angles(goal.joints_deg, path, f"{where}.joints_deg", limits_deg)
        if goal.palm_normal not in PALM_NORMALS:
            raise TaskError(path, f"{where}.palm_normal",
                            f"unknown palm normal {goal.palm_normal!r}; expected one of {list(PALM_NORMALS)}")
    else:
        if goal.landmark not in LANDMARK_NAMES:
            raise TaskError(path, f"{where}.landmark",
                            f"unknown landmark {goal.landmark!r}; valid landmarks are {list(LANDMARK_NAMES)}")
        if len(goal.offset_T_m) != 3 or not all(_finite(x) for x in goal.offset_T_m):
            raise TaskError(path, f"{where}.offset_T_m",
                            f"expected 3 finite numbers (m, torso frame), got {goal.offset_T_m!r}")


def validate_joint_angles(angles: dict[str, float], path, where: str,
                          limits_deg: dict[str, tuple[float, float]] | None) -> None:
    """Joint names must exist, angles be finite and (if limits are given) inside the limits."""
    for name, angle in angles.items():
        if name not in JOINT_NAMES:
            raise TaskError(path, f"{where}.{name}", f"unknown joint; valid joints are {list(JOINT_NAMES)}")
        if not _finite(angle):
            raise TaskError(path, f"{where}.{name}", f"expected a finite angle in degrees, got {angle!r}")
        if limits_deg is not None:
            lo, hi = limits_deg[name]
            if not lo - 1e-9 <= angle <= hi + 1e-9:
                raise TaskError(path, f"{where}.{name}",
                                f"{angle:g} deg is outside the joint's limits [{lo:g}, {hi:g}] deg")


def model_limits_deg(adonis) -> dict[str, tuple[float, float]]:
    """Joint limits of the model, degrees, by joint name."""
    lo, hi = adonis.position_lower_limits(), adonis.position_upper_limits()
    return {n: (math.degrees(lo[i]), math.degrees(hi[i])) for i, n in enumerate(JOINT_NAMES)}
