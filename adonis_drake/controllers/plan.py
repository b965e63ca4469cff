"""The plan both controllers read: key postures planned by IK from the dance, with every spline
inside the stability bound of the joint-torque servos' default gains (the stiffest in the project),
so the same dance gives both controllers the same geometry."""

import pathlib

from adonis_drake.controllers.servos import PdGains
from adonis_drake.planning.ik_postures import Settings, plan_postures
from adonis_drake.planning.key_postures import JointTorquePostures
from adonis_drake.tasks import Task


def plan_settings() -> Settings:
    """The planner's settings for this project's servos."""
    return Settings(stability_kd=tuple(float(x) for x in PdGains().vectors()[1]))


def shared_postures(task: Task, dance_path: pathlib.Path | str | None = None) -> JointTorquePostures:
    """The dance's key postures (cached by their inputs); `dance_path` names the dance in errors."""
    return plan_postures(task, dance_path=dance_path, settings=plan_settings())
