"""Loading a dance file and checking it against the model (names, sizes, limits, reach)."""

import math
import pathlib

import numpy as np
import yaml

from adonis_drake.model import (
    HANDS,
    JOINT_NAMES,
    LANDMARK_NAMES,
    REPO_ROOT,
    TOUCHABLE_BODY_NAMES,
    TRUNK_BODY_NAMES,
)
from adonis_drake.tasks.primitives import PrimitiveDance, compile_dance, validate_primitive
from adonis_drake.tasks.schema import GOAL_KINDS, PALM_NORMALS, Goal, Task
from adonis_drake.tasks.yaml_loading import (
    compose_checked,
    field_error,
    is_finite_number,
    load_yaml_typed,
    read_yaml_text,
)

DEFAULT_TASK_PATH = REPO_ROOT / "tasks" / "macarena.yaml"


def load_task(path: pathlib.Path | str = DEFAULT_TASK_PATH, *, limits_deg: dict[str, tuple[float, float]] | None
              = None) -> Task:
    """Loads and validates a dance file, in subtasks or in motor primitives (a file with `steps`,
    see tasks.primitives); `limits_deg` (joint -> (lo, hi)) also checks joint limits."""
    if is_primitive_dance(path):
        task = compile_dance(load_yaml_typed(path, PrimitiveDance), path, limits_deg=limits_deg)
    else:
        task = load_yaml_typed(path, Task)
    validate_task(task, path, limits_deg=limits_deg)
    return task


def is_primitive_dance(path: pathlib.Path | str) -> bool:
    """Whether a dance file is written in primitives (`steps`, the form the docs teach): every file
    but one with the older `subtasks` key at the top, so an empty or half-written dance is told
    about `steps`."""
    root = compose_checked(path, read_yaml_text(path))
    return not (isinstance(root, yaml.MappingNode) and any(key.value == "subtasks" for key, _ in root.value))


def validate_task(task: Task, path: "pathlib.Path | str | None" = None, *,
                  limits_deg: dict[str, tuple[float, float]] | None = None) -> None:
    """Checks names, sizes, numbers and ranges; raises TaskError at the first problem."""
    if not task.subtasks:
        raise field_error(path, "subtasks", "the dance is empty; expected at least one subtask")
    seen: set[int] = set()
    for k, s in enumerate(task.subtasks):
        where = task.field_path(k)
        if not isinstance(s.id, int) or isinstance(s.id, bool) or s.id < 1:
            raise field_error(path, f"{where}.id", f"expected a positive integer, got {s.id!r}")
        if s.id in seen:
            raise field_error(path, f"{where}.id", f"duplicate subtask id {s.id}")
        if seen and s.id < max(seen):  # plans and reports go by id: the dance must read in order
            raise field_error(path, f"{where}.id", f"subtask ids must ascend; {s.id} comes after {max(seen)}")
        seen.add(s.id)
        if s.hand not in HANDS:
            raise field_error(path, f"{where}.hand", f"unknown hand {s.hand!r}; expected one of {list(HANDS)}")
        if not is_finite_number(s.duration_s) or s.duration_s <= 0:
            raise field_error(path, f"{where}.duration_s", f"expected a finite duration > 0 s, got {s.duration_s!r}")
        for i, (hand, goal) in enumerate(s.hand_goals()):
            _validate_goal(goal, hand, path, task.where_goal(k, i), limits_deg,
                           holds_start=s.oscillation is not None)
        if s.oscillation is not None:
            validate_primitive(s.oscillation, path, f"{where}.oscillation", limits_deg)


def _validate_goal(goal: Goal, hand: str, path, where: str, limits_deg, *, holds_start: bool = False) -> None:
    """`holds_start`: an oscillating step, whose joint goal may name no joint (the posture it begins in)."""
    if goal.kind not in GOAL_KINDS:
        raise field_error(path, f"{where}.kind", f"unknown goal kind {goal.kind!r}; expected one of {list(GOAL_KINDS)}")
    if goal.kind == "joint_posture":
        if not goal.joints_deg and not holds_start:
            raise field_error(path, f"{where}.joints_deg", "expected at least one joint angle for a joint_posture goal")
        validate_joint_angles(goal.joints_deg, path, f"{where}.joints_deg", limits_deg)
        if goal.palm_normal not in PALM_NORMALS:
            raise field_error(path, f"{where}.palm_normal",
                            f"unknown palm normal {goal.palm_normal!r}; expected one of {list(PALM_NORMALS)}")
        if goal.touch:
            raise field_error(path, f"{where}.touch", "a touch is a palm's place on a body: it needs a cartesian "
                              "goal (a !Reach), not a joint posture")
    else:
        if not goal.landmark:
            raise field_error(path, f"{where}.landmark",
                              f"missing; a cartesian goal names one of {list(LANDMARK_NAMES)}")
        if goal.landmark not in LANDMARK_NAMES:
            raise field_error(path, f"{where}.landmark",
                            f"unknown landmark {goal.landmark!r}; valid landmarks are {list(LANDMARK_NAMES)}")
        if len(goal.offset_T_m) != 3 or not all(is_finite_number(x) for x in goal.offset_T_m):
            raise field_error(path, f"{where}.offset_T_m",
                            f"expected 3 finite numbers (m, torso frame), got {goal.offset_T_m!r}")
        n = goal.palm_normal_T
        if n and (len(n) != 3 or not all(is_finite_number(x) for x in n) or float(np.linalg.norm(n)) < 1e-6):
            raise field_error(path, f"{where}.palm_normal_T",
                              f"expected empty (facing the body) or a non-zero torso-frame vector of 3 finite "
                              f"numbers, got {n!r}")
        touchable = [b for b in TOUCHABLE_BODY_NAMES if not b.startswith(f"{hand}_")]
        if goal.touch and goal.touch not in touchable:
            raise field_error(path, f"{where}.touch", f"the {hand} palm cannot touch {goal.touch!r}; expected one of "
                              f"{touchable}")
        if goal.touch.endswith("_hand") and not goal.palm_normal_T:
            raise field_error(path, f"{where}.palm_normal_T", f"a palm touching {goal.touch} faces it: name the way "
                              "(e.g. [0, 1, 0] for the right palm toward the left hand)")


def validate_joint_angles(angles: dict[str, float], path, where: str,
                          limits_deg: dict[str, tuple[float, float]] | None) -> None:
    """Joint names must exist, angles be finite and (if limits are given) inside the limits."""
    for name, angle in angles.items():
        if name not in JOINT_NAMES:
            raise field_error(path, f"{where}.{name}", f"unknown joint; valid joints are {list(JOINT_NAMES)}")
        if not is_finite_number(angle):
            raise field_error(path, f"{where}.{name}", f"expected a finite angle in degrees, got {angle!r}")
        if limits_deg is not None:
            lo, hi = limits_deg[name]
            if not lo - 1e-9 <= angle <= hi + 1e-9:
                raise field_error(path, f"{where}.{name}",
                                f"{angle:g} deg is outside the joint's limits [{lo:g}, {hi:g}] deg")


def model_limits_deg(adonis) -> dict[str, tuple[float, float]]:
    """Joint limits of the model, degrees, by joint name."""
    lo, hi = adonis.position_lower_limits(), adonis.position_upper_limits()
    return {n: (math.degrees(lo[i]), math.degrees(hi[i])) for i, n in enumerate(JOINT_NAMES)}


# A target the refusal suggests is this far inside the straight arm's reach (m): a straight arm is
# at its elbow's limit, where the IK has no room.
REACH_MARGIN_M = 0.05


def check_reachability(task: Task, adonis, path=None) -> None:
    """Every Cartesian target must lie within the arm's reach from its shoulder (TaskError if not)."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    torso = adonis.torso_frame()
    for where, hand, goal in cartesian_goals(task):
        shoulder = plant.GetBodyByName(f"{hand}_upper_arm").body_frame().CalcPose(context, torso).translation()
        palm = adonis.palm_frame(hand).CalcPose(context, torso).translation()
        reach = float(np.linalg.norm(palm - shoulder))  # the straight arm, shoulder to palm centre
        landmark = adonis.landmark_frame(goal.landmark).CalcPose(context, torso).translation()
        target = landmark + np.asarray(goal.offset_T_m, dtype=float)
        distance = float(np.linalg.norm(target - shoulder))
        if distance > reach:
            # Where it could be: on the line to the shoulder, REACH_MARGIN_M inside the straight arm.
            move = distance - reach + REACH_MARGIN_M
            nearer = landmark + np.asarray(goal.offset_T_m, dtype=float) - (target - shoulder) / distance * move
            offset = ", ".join(f"{x:.2f}" for x in nearer - landmark)
            raise field_error(path, where, f"the {hand} hand cannot reach its target: {distance:.3f} m from the "
                            f"shoulder, the arm reaches {reach:.3f} m; move it {100 * move:.1f} cm toward the "
                            f"{hand} shoulder, e.g. offset_T_m: [{offset}] (torso frame, from {goal.landmark})")


def cartesian_goals(task: Task):
    """(file field, hand, goal) of every Cartesian goal of the dance, in order."""
    for k, s in enumerate(task.subtasks):
        for i, (hand, goal) in enumerate(s.hand_goals()):
            if goal.kind == "cartesian":
                yield task.where_goal(k, i), hand, goal


def check_goals_outside_body(task: Task, diagram, adonis, path=None) -> None:
    """Every Cartesian target must lie outside the body at the neutral posture (Drake's signed
    distance from the point to the collision shapes of the hips and thighs, the torso, the head and
    the other arm's upper arm >= 0): a goal inside the body would be "reached" by a hand pushing
    through it. The other forearm and hand move too much for a neutral-posture test."""
    context = diagram.CreateDefaultContext()
    query = adonis.scene_graph.get_query_output_port().Eval(adonis.scene_graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    plant = adonis.plant
    plant_context = plant.GetMyContextFromRoot(context)

    def geometries(hand: str) -> set:
        other = HANDS[1 - HANDS.index(hand)]
        names = ("pelvis", *TRUNK_BODY_NAMES, f"{other}_upper_arm")
        return {g for name in names for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name))}
    torso = adonis.torso_frame()
    X_WT = torso.CalcPoseInWorld(plant_context)
    for where, hand, goal in cartesian_goals(task):
        p_TL = adonis.landmark_frame(goal.landmark).CalcPose(plant_context, torso).translation()
        p_WG = X_WT.multiply(p_TL + np.asarray(goal.offset_T_m, dtype=float))
        for d in query.ComputeSignedDistanceToPoint(p_WG, threshold=0.05):
            if d.id_G in geometries(hand) and d.distance < 0:
                raise field_error(path, f"{where}.offset_T_m",
                                  f"the target is {-d.distance * 100:.1f} cm inside the {inspector.GetName(d.id_G)}; "
                                  f"a goal must be outside the body (offset it from the landmark, away from the skin)")
