"""Configuration of the joint-torque controller."""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
from dataclasses import dataclass, field

from adonis_drake.controllers.servos import PdGains
from adonis_drake.planning.key_postures import DEFAULT_POSTURES_PATH
from adonis_drake.tasks import TaskError

GRAVITY_COMPENSATION = ("planned", "measured", "none")


@dataclass
class JointTorqueConfig:
    """Configuration of the joint-torque controller (SI units)."""

    gains: PdGains = field(default_factory=PdGains)  # per-joint PD gains, constant through the dance
    # A key-posture file (the format planning.key_postures reads); "": key postures planned by IK
    # from the dance (planning.ik_postures), as scenarios/macarena_joint_torque_ik.yaml does.
    postures_path: str = str(DEFAULT_POSTURES_PATH)
    lead_in_s: float = 0.25  # rest at the neutral posture before subtask 1, s
    settle_s: float = 0.5  # rest after the last subtask, s
    # "planned": g(q_d(t)) from the plan; "measured": g(q) from the state every step; "none": the
    # paper's plain PD.
    gravity_compensation: str = "planned"

    def validate(self) -> None:
        """Raises TaskError naming the field on an unknown mode or a negative time."""
        if self.gravity_compensation not in GRAVITY_COMPENSATION:
            raise TaskError(None, "gravity_compensation", f"unknown mode {self.gravity_compensation!r}; "
                            f"expected one of {GRAVITY_COMPENSATION}")
        for name in ("lead_in_s", "settle_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value >= 0 and value < float("inf")):
                raise TaskError(None, name, f"expected a finite time >= 0 s, got {value!r}")
