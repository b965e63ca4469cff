"""The force-field plan: the control points resolved in the world.

Points are resolved to the world frame at the neutral posture (the waist and neck are servoed
there), so the plan is a list of fixed world points per subtask, with the palm orientations they
name (orientation mode) and the rhythm of any oscillating subtask.
"""

import dataclasses
import math
import pathlib
from dataclasses import dataclass, field

import numpy as np

from adonis_drake.model import (
    ARM_JOINTS,
    HANDS,
    JOINT_NAMES,
    NUM_DOF,
    Adonis,
    make_adonis_diagram,
    positions_from_mapping,
)
from adonis_drake.planning.field_control_points import (
    THUMB_MIN_ANGLE_DEG,
    ControlPoint,
    ForceFieldControlPoints,
    SubtaskControlPoints,
)
from adonis_drake.planning.field_rhythm import Rhythm, make_rhythm
from adonis_drake.planning.key_postures import PosturePlan
from adonis_drake.planning.plan_geometry import TOUCH_PRESS_M
from adonis_drake.planning.targets import PalmTarget
from adonis_drake.tasks import Task, TaskError


@dataclass
class FieldSubtask:
    """One applicable subtask of the force-field plan."""

    id: int
    hand: str
    points_W: list[np.ndarray]  # control points in the world frame, the last is the goal
    notes: list[str]
    # Per point: the servo set-points in force from it on, {joint index: rad}: the moving arm's and,
    # where a gaze turns the head, the neck's (the latest set at this point or an earlier one).
    servo_targets: list[dict[int, float]] = field(default_factory=list)
    # Per point: the elbow's EP in the world frame, or None (no field at the elbow).
    elbow_points_W: list[np.ndarray | None] = field(default_factory=list)
    # Per point: the palm orientation it names (world frame), or None (the one in force stays).
    palm_targets_W: list[PalmTarget | None] = field(default_factory=list)
    # A two-hand subtask: the other hand's points (a FieldSubtask of that hand), in lock-step.
    other: "FieldSubtask | None" = None
    # An oscillating subtask: the EPs and servo set-points follow the plan's rhythm (points_W is
    # then where each palm ends).
    rhythm: Rhythm | None = None
    # The plan's intermediate points for this hand (world frame; None for an oscillation): the
    # via-point bound's vias, whether the EPs pass them as points or follow the path through them.
    via_points_W: list[np.ndarray] | None = None
    # The dance's sequencing of this subtask (schema.Subtask): move on by "goal" or by "time"
    # (after duration_s), a point's timeout (0: the controller's).
    move_on: str = "goal"
    duration_s: float = 0.0
    timeout_s: float = 0.0
    # A touch: how far its goal (the plan's palm) is pressed into the body, m (0: no touch). The
    # palm is on the body only within about this distance of its goal.
    touch_press_m: float = 0.0

    def tracks(self) -> list["FieldSubtask"]:
        """This hand's points and, in a two-hand subtask, the other's."""
        return [self] if self.other is None else [self, self.other]

@dataclass
class ForceFieldPlan:
    """What the controller executes: the applicable subtasks and their control points."""

    subtasks: list[FieldSubtask]
    not_applicable: list[int]
    hold_W: dict[str, np.ndarray]  # where each palm is held before it first moves (the start pose)
    # How each palm is turned before it first moves (the start pose): its normal and thumb.
    hold_turn_W: dict[str, PalmTarget] = field(default_factory=dict)


# The bodies "toward_body" may face: the trunk, head and pelvis (with the legs), not an arm.
TRUNK_BODIES = ("pelvis", "torso", "head")


def inward_trunk_normal_W(points_W: list[np.ndarray]) -> list[np.ndarray]:
    """Per point, the unit vector into the trunk's surface nearest it (the negative signed-distance
    gradient, by SceneGraph, at the neutral posture): "toward_body"."""
    diagram, adonis = make_adonis_diagram()
    context = diagram.CreateDefaultContext()
    plant = adonis.plant
    ids = {g for name in TRUNK_BODIES for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name))}
    query = adonis.scene_graph.get_query_output_port().Eval(adonis.scene_graph.GetMyContextFromRoot(context))
    out = []
    for p_W in points_W:
        nearest = min((d for d in query.ComputeSignedDistanceToPoint(p_W, np.inf) if d.id_G in ids),
                      key=lambda d: d.distance)
        grad = np.asarray(nearest.grad_W).ravel()
        out.append(-grad / np.linalg.norm(grad))
    return out



def resolve_palm_targets(sub: SubtaskControlPoints, points_W: list[np.ndarray], R_WT: np.ndarray, path,
                         where: str) -> list[PalmTarget | None]:
    """The palm orientations a subtask's points name, in the world frame (None where a point names
    none); TaskError where a thumb is within THUMB_MIN_ANGLE_DEG of the normal's line."""
    words = {"down": np.array([0.0, 0.0, -1.0]), "up": np.array([0.0, 0.0, 1.0])}
    toward = [j for j, cp in enumerate(sub.points) if cp.palm_normal == "toward_body"]
    inward = dict(zip(toward, inward_trunk_normal_W([points_W[j] for j in toward]), strict=True)) if toward else {}
    out = []
    for j, cp in enumerate(sub.points):
        if not cp.has_palm_target():
            out.append(None)
            continue
        if cp.palm_normal_T:
            normal = R_WT @ np.asarray(cp.palm_normal_T, dtype=float)
        else:
            normal = inward[j] if cp.palm_normal == "toward_body" else words[cp.palm_normal]
        normal = normal / np.linalg.norm(normal)
        thumb = None
        if cp.thumb_T:
            thumb = R_WT @ np.asarray(cp.thumb_T, dtype=float)
            thumb = thumb / np.linalg.norm(thumb)
            if abs(float(thumb @ normal)) > math.cos(math.radians(THUMB_MIN_ANGLE_DEG)):
                raise TaskError(path, f"{where}.points[{j}].thumb_T",
                                f"the thumb {cp.thumb_T} is within {THUMB_MIN_ANGLE_DEG:g} deg of the palm normal's "
                                "line: it names no orientation about it; expected a direction across the normal")
        out.append(PalmTarget(normal_W=normal, thumb_W=thumb))
    return out


def make_force_field_plan(task: Task, points: ForceFieldControlPoints, adonis: Adonis,
                          path: pathlib.Path | str | None = None, *, orientation: bool = False,
                          postures: PosturePlan | None = None, trajectory: bool = False,
                          palm_pace: bool = False) -> ForceFieldPlan:
    """Resolves every control point to the world frame at the neutral posture (waist and neck
    servoed there); palm orientations only in orientation mode (`orientation`), refused otherwise.
    An oscillating subtask takes its rhythm from `postures` (the plan the points came from); with
    `trajectory` every subtask does: its EPs follow the plan's path in time (an EP trajectory), with
    `palm_pace` at the moving palm's minimum-jerk pace."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    X_WT = adonis.torso_frame().CalcPoseInWorld(context)
    by_id = {s.subtask: s for s in points.subtasks}
    out, q_prev = [], np.zeros(NUM_DOF)
    for k, s in enumerate(task.subtasks):
        if s.id in points.not_applicable:
            continue  # the arm stays where the last subtask the field danced left it
        q_start = q_prev
        if postures is not None:
            q_prev = postures.goal_posture(s.id)
        if s.id not in by_id:
            raise TaskError(path, "subtasks", f"no control points for subtask {s.id} (and it is not in not_applicable)")
        sub = by_id[s.id]
        goals = s.hand_goals()
        if len(goals) > 1 and len(sub.other_points) != len(sub.points):
            raise TaskError(path, f"subtask {s.id} other_points", f"subtask {s.id} moves both hands: expected the "
                            f"other hand's points, as many as points ({len(sub.points)}), got {len(sub.other_points)}")
        # A touch's goal is where the plan put the palm, pressed into what it touches (the dance's
        # target may lie up to planning.plan_geometry.TOUCH_REACH_M off that surface).
        touched_at = q_prev if postures is not None else None
        tracks = [_resolve_track(adonis, context, X_WT, s.id, hand, goal, cps, path, orientation,
                                 touched_at if goal.touch else None)
                  for (hand, goal), cps in zip(goals, [sub.points, sub.other_points], strict=False)]
        if s.oscillation is not None or trajectory:
            if postures is None:
                raise TaskError(path, task.where(k, goal=True), f"subtask {s.id} oscillates: the field follows the "
                                "plan's rhythm, which a control-point file does not hold (use the IK plan or a "
                                "posture file)")
            rhythm = make_rhythm(adonis, q_start, postures.key_posture(s.id), s.duration_s,
                                 pace_hand=s.hand if palm_pace else None)
            end, _ = rhythm.at(rhythm.duration_s)
            for track in tracks:
                if s.oscillation is not None:
                    track.via_points_W = None
                track.points_W = [end[HANDS.index(track.hand)].copy()]
                track.elbow_points_W = [end[2 + HANDS.index(track.hand)].copy()]
                track.rhythm = rhythm
        main = dataclasses.replace(tracks[0], move_on=s.move_on, duration_s=s.duration_s, timeout_s=s.timeout_s,
                                   other=tracks[1] if len(tracks) > 1 else None)
        out.append(main)
    plant.SetPositions(context, np.zeros(NUM_DOF))
    hold = {h: adonis.palm_frame(h).CalcPoseInWorld(context).translation().copy() for h in HANDS}
    hold_turn = {}
    for h in HANDS:
        R_WP = adonis.palm_frame(h).CalcPoseInWorld(context).rotation().matrix()
        hold_turn[h] = PalmTarget(normal_W=R_WP[:, 2].copy(), thumb_W=R_WP[:, 0].copy())
    return ForceFieldPlan(subtasks=out, not_applicable=sorted(points.not_applicable), hold_W=hold,
                          hold_turn_W=hold_turn)


def _resolve_track(adonis: Adonis, context, X_WT, subtask_id: int, hand: str, goal, cps: list[ControlPoint], path,
                   orientation: bool, q_touch: np.ndarray | None = None) -> FieldSubtask:
    """One hand's control points of a subtask, in the world frame (`make_force_field_plan`); the
    goal of a touch planned at posture `q_touch` is that posture's palm."""
    plant = adonis.plant
    points_W, notes = [], []
    for cp in cps:
        if cp.kind == "torso":
            points_W.append(X_WT.multiply(np.array(cp.p_T_m, dtype=float)))
        elif goal.kind == "joint_posture" or q_touch is not None:
            q = q_touch if q_touch is not None else positions_from_mapping(goal.joints_deg, degrees=True)
            plant.SetPositions(context, q)
            points_W.append(adonis.palm_frame(hand).CalcPoseInWorld(context).translation().copy())
            plant.SetPositions(context, np.zeros(NUM_DOF))
        else:
            p_TL = adonis.landmark_frame(goal.landmark).CalcPose(context, adonis.torso_frame()).translation()
            points_W.append(X_WT.multiply(p_TL + np.asarray(goal.offset_T_m, dtype=float)))
        notes.append(cp.note)
    targets, in_force = [], {}
    arm_types = [n.removeprefix(f"{hand}_") for n in ARM_JOINTS[hand]]
    for j, cp in enumerate(cps):
        for name, angle in cp.arm_servo_deg.items():
            full = f"{hand}_{name}"
            if name not in arm_types or not math.isfinite(angle):
                raise TaskError(path, f"subtask {subtask_id} points[{j}].arm_servo_deg.{name}",
                                f"expected an arm joint type with a finite angle, valid: {arm_types}")
            in_force[JOINT_NAMES.index(full)] = math.radians(angle)
        in_force.update({JOINT_NAMES.index(name): math.radians(angle) for name, angle in cp.neck_deg.items()})
        targets.append(dict(in_force))
    elbows = [X_WT.multiply(np.array(cp.elbow_p_T_m, dtype=float)) if cp.elbow_p_T_m else None for cp in cps]
    named = [j for j, cp in enumerate(cps) if cp.has_palm_target()]
    if named and not orientation:
        raise TaskError(path, f"subtask {subtask_id} points[{named[0]}].palm_normal",
                        "a palm orientation needs the controller's orientation_fields: true (paper mode has no "
                        "orientation fields)")
    sub = SubtaskControlPoints(subtask=subtask_id, points=cps)
    turns = resolve_palm_targets(sub, points_W, X_WT.rotation().matrix(), path, f"subtask {subtask_id}")
    return FieldSubtask(id=subtask_id, hand=hand, points_W=points_W, notes=notes, servo_targets=targets,
                        elbow_points_W=elbows, palm_targets_W=turns, via_points_W=points_W[:-1],
                        touch_press_m=TOUCH_PRESS_M if q_touch is not None else 0.0)
