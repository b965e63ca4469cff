"""Configuration of the joint-torque controller."""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
from dataclasses import dataclass, field

from adonis_drake.controllers.servos import PdGains
from adonis_drake.planning.key_postures import DEFAULT_POSTURES_PATH, TIME_SCALINGS
from adonis_drake.tasks import TaskError

GRAVITY_COMPENSATION = ("planned", "planned_dynamics", "measured", "none")
PATHS = ("joint", "cartesian")


@dataclass
class JointTorqueConfig:
    """Configuration of the joint-torque controller (SI units). The defaults are the paper's
    controller on the paper's hand placements; scenarios/macarena_joint_torque.yaml sets the IK plan,
    the minimum-jerk time scaling and the inverse-dynamics feedforward."""

    gains: PdGains = field(default_factory=PdGains)  # per-joint PD gains, constant through the dance
    # A key-posture file (the format planning.key_postures reads); "": key postures planned by IK
    # from the dance (planning.ik_postures), as scenarios/macarena_joint_torque.yaml does.
    postures_path: str = str(DEFAULT_POSTURES_PATH)
    lead_in_s: float = 0.25  # rest at the neutral posture before subtask 1, s
    settle_s: float = 0.5  # rest after the last subtask, s
    # How q_d(t) runs through the knots (planning.key_postures): "spline", one cubic spline in time
    # per subtask; "minimum_jerk", the path through them at a minimum-jerk pace (what the IK plan
    # checks for collisions, and C2 across subtasks).
    time_scaling: str = "spline"
    # "planned": g(q_d(t)) from the plan; "planned_dynamics": the plan's whole inverse dynamics
    # (gravity, inertia, Coriolis, joint damping); "measured": g(q) from the state every step;
    # "none": the paper's plain PD.
    gravity_compensation: str = "planned"
    # "joint": q_d runs through the key and via postures in joint space; "cartesian": each subtask
    # re-planned so the palm moves on the minimum-jerk path through the same via palms
    # (planning.cartesian_paths; ~2.5 min the first time, then cached).
    path: str = "joint"

    def validate(self) -> None:
        """Raises TaskError naming the field on an unknown mode or a negative time."""
        if self.gravity_compensation not in GRAVITY_COMPENSATION:
            raise TaskError(None, "gravity_compensation", f"unknown mode {self.gravity_compensation!r}; "
                            f"expected one of {GRAVITY_COMPENSATION}")
        if self.path not in PATHS:
            raise TaskError(None, "path", f"unknown path {self.path!r}; expected one of {PATHS}")
        if self.time_scaling not in TIME_SCALINGS:
            raise TaskError(None, "time_scaling", f"unknown time scaling {self.time_scaling!r}; expected one of "
                            f"{TIME_SCALINGS}")
        if self.time_scaling != "minimum_jerk" and not self.postures_path:
            raise TaskError(None, "time_scaling", "the IK plan (postures_path: \"\") is checked for collisions "
                            "along the minimum-jerk time scaling; expected time_scaling: minimum_jerk")
        if self.time_scaling != "minimum_jerk" and self.gravity_compensation == "planned_dynamics":
            raise TaskError(None, "time_scaling", "planned_dynamics needs time_scaling: minimum_jerk (a spline's "
                            "acceleration steps where a subtask starts and ends: fed forward, a jerk impulse)")
        for name in ("lead_in_s", "settle_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value >= 0 and value < float("inf")):
                raise TaskError(None, name, f"expected a finite time >= 0 s, got {value!r}")
