"""The force field's control points: derived from the key postures, or read from a file; the plan
resolved in the world.

Each subtask's control points are the EPs its moving hand's basis fields pass through, in order;
the last is the subtask's goal. By default they come from the same key and via postures the
joint-torque controller tracks (`control_points_from_postures`): the palm of every via posture,
then the goal, each with the moving arm's humeral rotation and wrist set-points of that posture, so
both controllers share one source of geometry. Points are resolved to the world frame at the
neutral posture (the waist and neck are servoed there), so the plan is a list of fixed world points
per subtask.
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
import math
import pathlib
from dataclasses import dataclass, field

import numpy as np

from adonis_drake.controllers.servos import JOINT_TYPES
from adonis_drake.model import HANDS, JOINT_NAMES, NUM_DOF, Adonis, positions_from_mapping
from adonis_drake.planning.key_postures import JointTorquePostures
from adonis_drake.tasks import Task, TaskError, load_yaml_typed
from adonis_drake.tasks.yaml_loading import required


@dataclass
class ControlPoint:
    """One control point (basis field EP) of a subtask."""

    # "goal": the subtask's goal (landmark + offset, or the palm of the goal posture by forward
    # kinematics); "torso": the point p_T_m given here, in the torso frame (m).
    kind: str = "goal"
    p_T_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    note: str = ""
    # Set-points (degrees, by joint type, e.g. shoulder_rotation) of the moving arm's servoed
    # joints from this point on; the arm keeps them until they are set again.
    arm_servo_deg: dict[str, float] = field(default_factory=dict)
    # The EP of a field at the moving arm's elbow, torso frame (m), toward which the elbow is pulled
    # by the same law while the palm goes to this point; empty: no field at the elbow.
    elbow_p_T_m: list[float] = field(default_factory=list)


@dataclass
class SubtaskControlPoints:
    """The control points of one subtask, in order; the last is the subtask's goal."""

    subtask: int = required(0)
    points: list[ControlPoint] = required(default_factory=list)


@dataclass
class ForceFieldControlPoints:
    """The control-point file of the force-field controller."""

    source: str = ""
    not_applicable: list[int] = field(default_factory=list)  # subtasks the field cannot do
    not_applicable_reason: str = ""
    subtasks: list[SubtaskControlPoints] = field(default_factory=list)


@dataclass
class FieldSubtask:
    """One applicable subtask of the force-field plan."""

    id: int
    hand: str
    points_W: list[np.ndarray]  # control points in the world frame, the last is the goal
    notes: list[str]
    # Per point: the moving arm's servo set-points in force from it on, {joint index: rad} (the
    # latest set at this point or an earlier one of the subtask).
    servo_targets: list[dict[int, float]] = field(default_factory=list)
    # Per point: the elbow's EP in the world frame, or None (no field at the elbow).
    elbow_points_W: list[np.ndarray | None] = field(default_factory=list)


@dataclass
class ForceFieldPlan:
    """What the controller executes: the applicable subtasks and their control points."""

    subtasks: list[FieldSubtask]
    not_applicable: list[int]
    hold_W: dict[str, np.ndarray]  # where each palm is held before it first moves (the start pose)


# The arm joints the field's servos hold at the plan's angles on the way (the humeral rotation sets
# the elbow's swivel, which the hand force cannot; the wrists set the hand's orientation).
SERVOED_ARM_JOINTS = ("shoulder_rotation", "wrist_pronation", "wrist_flexion", "wrist_deviation")
# A joint-space subtask whose wrist moves less than this only turns the hand: nothing for a field
# on the palm's position to do (the paper's '*' for the force-driven controller in 3-4). The wrist,
# not the palm: the palm centre sits on the skin, off the forearm's axis, and moves as the hand turns.
ORIENTATION_ONLY_M = 0.02


def control_points_from_postures(task: Task, postures: JointTorquePostures, adonis: Adonis) -> ForceFieldControlPoints:
    """Control points from key postures: per subtask, the palm of each via posture (torso frame),
    then the goal; each point carries the moving arm's servo set-points of its posture (joint-space
    subtasks only the humeral rotation: their wrist angles are an orientation goal, which this
    field does not control)."""
    plant, torso = adonis.plant, adonis.torso_frame()
    context = plant.CreateDefaultContext()

    def palm_T(q: np.ndarray, hand: str) -> np.ndarray:
        plant.SetPositions(context, q)
        return adonis.palm_frame(hand).CalcPose(context, torso).translation()

    def elbow_T(q: np.ndarray, hand: str) -> list[float]:
        plant.SetPositions(context, q)
        p_T = plant.GetBodyByName(f"{hand}_forearm").body_frame().CalcPose(context, torso).translation()
        return [round(float(x), 4) for x in p_T]

    def wrist_T(q: np.ndarray, hand: str) -> np.ndarray:
        plant.SetPositions(context, q)
        return plant.GetBodyByName(f"{hand}_hand").body_frame().CalcPose(context, torso).translation()

    def servo_deg(q: np.ndarray, hand: str, joint_goal: bool) -> dict[str, float]:
        names = SERVOED_ARM_JOINTS[:1] if joint_goal else SERVOED_ARM_JOINTS
        return {n: round(math.degrees(q[JOINT_NAMES.index(f"{hand}_{n}")]), 1) for n in names}

    out, not_applicable, q_prev = [], [], np.zeros(NUM_DOF)
    for s in task.subtasks:
        key = postures.key_posture(s.id)
        q_goal = positions_from_mapping(key.joints_deg, degrees=True)
        joint_goal = s.goal.kind == "joint_posture"
        if joint_goal and np.linalg.norm(wrist_T(q_goal, s.hand) - wrist_T(q_prev, s.hand)) < ORIENTATION_ONLY_M:
            not_applicable.append(s.id)
        else:
            points = []
            for via in key.vias:
                q_via = positions_from_mapping(via.joints_deg, degrees=True)
                points.append(ControlPoint(kind="torso", p_T_m=[round(float(x), 4) for x in palm_T(q_via, s.hand)],
                                           note=f"palm of the via posture at {via.fraction:g} of the subtask",
                                           arm_servo_deg=servo_deg(q_via, s.hand, joint_goal),
                                           elbow_p_T_m=elbow_T(q_via, s.hand)))
            points.append(ControlPoint(kind="goal", note="the dance's goal",
                                       arm_servo_deg=servo_deg(q_goal, s.hand, joint_goal),
                                       elbow_p_T_m=elbow_T(q_goal, s.hand)))
            out.append(SubtaskControlPoints(subtask=s.id, points=points))
        q_prev = q_goal
    return ForceFieldControlPoints(
        source=f"derived from the key postures ({postures.source})", not_applicable=not_applicable,
        not_applicable_reason="the subtask only turns the palm: a field on the palm's position cannot express it "
        "(the paper marks these subtasks '*' for the force-driven controller)", subtasks=out)


def load_control_points(path: pathlib.Path | str) -> ForceFieldControlPoints:
    """Loads and checks the control-point file (kinds, sizes, finite numbers)."""
    points = load_yaml_typed(path, ForceFieldControlPoints)
    for k, sub in enumerate(points.subtasks):
        if not sub.points:
            raise TaskError(path, f"subtasks[{k}].points", "expected at least one control point")
        for j, cp in enumerate(sub.points):
            where = f"subtasks[{k}].points[{j}]"
            if cp.kind not in ("goal", "torso"):
                raise TaskError(path, f"{where}.kind", f"unknown kind {cp.kind!r}; expected 'goal' or 'torso'")
            if len(cp.p_T_m) != 3 or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in cp.p_T_m):
                raise TaskError(path, f"{where}.p_T_m", f"expected 3 finite numbers (m), got {cp.p_T_m!r}")
            if cp.elbow_p_T_m and (len(cp.elbow_p_T_m) != 3 or not all(
                    isinstance(x, (int, float)) and math.isfinite(x) for x in cp.elbow_p_T_m)):
                raise TaskError(path, f"{where}.elbow_p_T_m",
                                f"expected 3 finite numbers (m) or nothing, got {cp.elbow_p_T_m!r}")
        if sub.points[-1].kind != "goal":
            raise TaskError(path, f"subtasks[{k}].points", "the last control point must be the goal (kind: goal)")
    return points


def make_force_field_plan(task: Task, points: ForceFieldControlPoints, adonis: Adonis,
                          path: pathlib.Path | str | None = None) -> ForceFieldPlan:
    """Resolves every control point to the world frame at the neutral posture (waist and neck servoed there)."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    X_WT = adonis.torso_frame().CalcPoseInWorld(context)
    by_id = {s.subtask: s for s in points.subtasks}
    out = []
    for s in task.subtasks:
        if s.id in points.not_applicable:
            continue
        if s.id not in by_id:
            raise TaskError(path, "subtasks", f"no control points for subtask {s.id} (and it is not in not_applicable)")
        points_W, notes = [], []
        for cp in by_id[s.id].points:
            if cp.kind == "torso":
                points_W.append(X_WT.multiply(np.array(cp.p_T_m, dtype=float)))
            elif s.goal.kind == "joint_posture":
                plant.SetPositions(context, positions_from_mapping(s.goal.joints_deg, degrees=True))
                points_W.append(adonis.palm_frame(s.hand).CalcPoseInWorld(context).translation().copy())
                plant.SetPositions(context, np.zeros(NUM_DOF))
            else:
                p_TL = adonis.landmark_frame(s.goal.landmark).CalcPose(context, adonis.torso_frame()).translation()
                points_W.append(X_WT.multiply(p_TL + np.asarray(s.goal.offset_T_m, dtype=float)))
            notes.append(cp.note)
        targets, in_force = [], {}
        for j, cp in enumerate(by_id[s.id].points):
            for name, angle in cp.arm_servo_deg.items():
                full = f"{s.hand}_{name}"
                if full not in JOINT_NAMES or not math.isfinite(angle):
                    raise TaskError(path, f"subtask {s.id} points[{j}].arm_servo_deg.{name}",
                                    f"expected an arm joint type with a finite angle, valid: {list(JOINT_TYPES[6:])}")
                in_force[JOINT_NAMES.index(full)] = math.radians(angle)
            targets.append(dict(in_force))
        elbows = [X_WT.multiply(np.array(cp.elbow_p_T_m, dtype=float)) if cp.elbow_p_T_m else None
                  for cp in by_id[s.id].points]
        out.append(FieldSubtask(id=s.id, hand=s.hand, points_W=points_W, notes=notes, servo_targets=targets,
                                elbow_points_W=elbows))
    plant.SetPositions(context, np.zeros(NUM_DOF))
    hold = {h: adonis.palm_frame(h).CalcPoseInWorld(context).translation().copy() for h in HANDS}
    return ForceFieldPlan(subtasks=out, not_applicable=sorted(points.not_applicable), hold_W=hold)
