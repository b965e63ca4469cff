"""The plan every controller reads: key postures planned by IK from the dance and the body alone
(reach, joint limits, clearance), so the same dance gives every controller the same geometry."""

import pathlib

import numpy as np

from adonis_drake.model import Adonis
from adonis_drake.planning.ik_postures import plan_postures
from adonis_drake.planning.key_postures import (
    JointTorquePlan,
    PosturePlan,
    check_postures_reach_goals,
    load_joint_torque_postures,
)
from adonis_drake.planning.plan_geometry import Settings
from adonis_drake.tasks import Task, model_limits_deg


def plan_settings() -> Settings:
    """The planner's settings: the body's, the same for every controller."""
    return Settings()


def shared_postures(task: Task, dance_path: pathlib.Path | str | None = None) -> PosturePlan:
    """The dance's key postures (cached by their inputs); `dance_path` names the dance in errors."""
    return plan_postures(task, dance_path=dance_path, settings=plan_settings())


def key_postures(postures_path: str, adonis: Adonis, task: Task) -> PosturePlan:
    """The key postures a controller reads: the IK plan when `postures_path` is empty, else that
    file, checked to reach every goal of the dance."""
    if not postures_path:
        return shared_postures(task)
    postures = load_joint_torque_postures(postures_path, limits_deg=model_limits_deg(adonis))
    check_postures_reach_goals(task, postures, adonis, postures_path)
    return postures


def planned_via_points_W(adonis: Adonis, task: Task, plan: JointTorquePlan) -> dict[int, np.ndarray]:
    """Each subtask's moving palm at the joint-space plan's via postures (forward kinematics, world
    frame), which a Cartesian path passes too; an oscillation's samples are not via points."""
    context = adonis.plant.CreateDefaultContext()
    out = {}
    for s, knots, timed in zip(task.subtasks, plan.segment_knots, plan.segment_timed or [False] * len(task.subtasks),
                               strict=True):
        if timed:
            continue
        palms = []
        for q in knots[:, 1:-1].T:
            adonis.plant.SetPositions(context, q)
            palms.append(adonis.palm_frame(s.hand).CalcPoseInWorld(context).translation())
        out[s.id] = np.array(palms).reshape(-1, 3)
    return out
