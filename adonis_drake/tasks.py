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
import re
from dataclasses import dataclass, field
from typing import Any

import yaml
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


def _scalar_locations(node, prefix: str = "") -> list[tuple[str, str, int]]:
    """(field path, scalar value, line) of every scalar in a composed YAML node tree."""
    out = []
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            out += _scalar_locations(value, f"{prefix}.{key.value}" if prefix else str(key.value))
    elif isinstance(node, yaml.SequenceNode):
        for i, value in enumerate(node.value):
            out += _scalar_locations(value, f"{prefix}[{i}]")
    elif isinstance(node, yaml.ScalarNode):
        out.append((prefix, str(node.value), node.start_mark.line + 1))
    return out


def _locate_error(text: str, message: str) -> str:
    """The field (and line) a typed-loading error is about, found from the value it quotes."""
    quoted = re.findall(r"'([^']*)'", message)
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return "<yaml>"
    if root is None:
        return "<yaml>"
    locations = _scalar_locations(root)
    for value in quoted:
        for field_path, scalar, line in locations:
            if scalar == value or field_path.endswith("." + value) or field_path == value:
                return f"{field_path} (line {line})"
    return "<yaml>"


def load_yaml_typed(path: pathlib.Path | str, schema: type) -> Any:
    """Loads a YAML file (safe loader only) into `schema` with Drake's typed loader.

    Raises TaskError naming the file, the field (with its line where YAML gives it) and what
    was expected, for a missing file, a YAML syntax error, an unknown key or a wrong type.
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise TaskError(path, "<file>", "no such file")
    text = path.read_text(encoding="utf-8", errors="replace")
    try:
        yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "<yaml>"
        raise TaskError(path, where, f"YAML syntax error: {getattr(e, 'problem', e)}") from e
    try:
        return yaml_load_typed(schema=schema, data=text)
    except (RuntimeError, ValueError, TypeError, KeyError, AssertionError, AttributeError, yaml.YAMLError) as e:
        raise TaskError(path, _locate_error(text, str(e)),
                        f"does not match the {schema.__name__} schema (unknown key or wrong type): {e}") from e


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


def check_reachability(task: Task, adonis, path=None) -> None:
    """Every Cartesian target must lie within the arm's reach from its shoulder (TaskError if not)."""
    import numpy as np

    plant = adonis.plant
    context = plant.CreateDefaultContext()
    torso = adonis.torso_frame()
    for k, s in enumerate(task.subtasks):
        if s.goal.kind != "cartesian":
            continue
        shoulder = plant.GetBodyByName(f"{s.hand}_upper_arm").body_frame().CalcPose(context, torso).translation()
        palm = adonis.palm_frame(s.hand).CalcPose(context, torso).translation()
        reach = float(np.linalg.norm(palm - shoulder))  # the straight arm, shoulder to palm centre
        target = adonis.landmark_frame(s.goal.landmark).CalcPose(context, torso).translation() + np.asarray(
            s.goal.offset_T_m, dtype=float)
        distance = float(np.linalg.norm(target - shoulder))
        if distance > reach:
            raise TaskError(path, f"subtasks[{k}].goal",
                            f"the {s.hand} hand cannot reach its target: {distance:.3f} m from the shoulder, "
                            f"the arm reaches {reach:.3f} m")


def check_gains(gains, adonis, path=None, field_name: str = "gains") -> None:
    """PD gains must be finite, >= 0, and inside the explicit-PD stability bound at the plant's step."""
    import numpy as np

    from adonis_drake.servos import pd_stability_number

    try:
        _, kd = gains.vectors()
    except ValueError as e:
        raise TaskError(path, field_name, str(e)) from e
    number = pd_stability_number(adonis, kd, np.zeros(len(kd)), adonis.plant.time_step())
    if number > 1.0:
        raise TaskError(path, f"{field_name}.kd",
                        f"outside the stability bound of explicit PD at dt = {adonis.plant.time_step():g} s: "
                        f"dt * lambda_max(M^-1 Kd) = {number:.2f} at the neutral posture, expected < 1")
