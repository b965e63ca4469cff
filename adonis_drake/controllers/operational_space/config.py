"""Configuration of the operational-space controller: the palms' task gains, the null-space posture
servo, the rate, the trunk's servos."""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
import math
from dataclasses import dataclass, field

from adonis_drake.controllers.reflex import reflex_period_s
from adonis_drake.controllers.servos import JOINT_TYPES, PdGains, joint_type
from adonis_drake.tasks import TaskError
from adonis_drake.tasks.yaml_loading import check_numbers

PATHS = ("cartesian", "joint")
ARM_TYPES = tuple(n for n in JOINT_TYPES if n.startswith(("shoulder", "elbow", "wrist")))


def trunk_servo_gains() -> PdGains:
    """The shared servos' gains on the waist and neck (the joint-torque controller's); none on the
    arms, which the operational-space law drives alone (its damping is in the task and null space)."""
    base = PdGains()
    kp = {n: (0.0 if n in ARM_TYPES else v) for n, v in base.type_kp.items()}
    kd = {n: (0.0 if n in ARM_TYPES else v) for n, v in base.type_kd.items()}
    return PdGains(type_kp=kp, type_kd=kd)


@dataclass
class OperationalSpaceConfig:
    """Configuration of the operational-space controller (SI units)."""

    # "": the IK plan from the dance; a key-posture file otherwise (the plan's posture is the null
    # space's reference, its palms the task's).
    postures_path: str = ""
    # "cartesian": each palm follows the minimum-jerk path through the plan's via palms
    # (planning.cartesian_paths); "joint": the palms of the joint-space plan.
    path: str = "cartesian"
    # The palms' task: each error decays as a critically damped second-order system of this natural
    # frequency, Hz (the palm's position, and its orientation).
    task_frequency_hz: float = 6.0
    orientation_frequency_hz: float = 6.0
    damping_ratio: float = 1.0
    # The null-space posture servo toward the plan's posture: a critically damped pull at this
    # natural frequency in every joint direction (torque M (Kp e + Kd e')), Hz. It keeps the elbows'
    # swivel where the plan has it without fighting the palms.
    null_space_frequency_hz: float = 6.0
    # Damped least squares: added to J M^-1 J^T (1/kg, or 1/(kg m^2) for a turn) before Lambda is
    # inverted, so that a straight arm (J losing rank along it) gets a bounded task inertia.
    singular_damping: float = 0.001
    # Task directions whose singular value of the palms' Jacobian J (m, or 1 for a turn, per rad)
    # falls below this fade out of the task (weight smoothstep(sigma / floor)), left to the posture
    # servo: as an arm passes shoulder abduction 90 deg with the elbow bent (the shoulder's flexion
    # and rotation axes in line) the palm's pose keeps a direction that only a joint direction of
    # almost no inertia produces, so damping J M^-1 J^T does not bound the joint speeds it asks for.
    singular_value_floor: float = 0.1
    # A joint within this of a limit is pushed back (the joint-torque controller's kp times how far
    # inside it is), deg.
    limit_zone_deg: float = 3.0
    # How often the law is computed, Hz (a whole number of plant steps); its torques move linearly
    # between computations (controllers.reflex).
    control_rate_hz: float = 250.0
    lead_in_s: float = 0.25
    settle_s: float = 0.5
    servo_gains: PdGains = field(default_factory=trunk_servo_gains)

    def validate(self) -> None:
        """Raises TaskError naming the field on a bad value."""
        check_numbers(self, ("task_frequency_hz", "orientation_frequency_hz", "null_space_frequency_hz",
                             "damping_ratio", "control_rate_hz"))
        check_numbers(self, ("singular_damping", "singular_value_floor", "limit_zone_deg", "lead_in_s", "settle_s"),
                      zero_allowed=True)
        if self.path not in PATHS:
            raise TaskError(None, "path", f"unknown path {self.path!r}; expected one of {PATHS}")
        try:
            kp, kd = self.servo_gains.vectors()
        except ValueError as e:
            raise TaskError(None, "servo_gains", str(e)) from None
        arms = [n for n in self.servo_gains.type_kp if n in ARM_TYPES and (self.servo_gains.type_kp[n]
                                                                          or self.servo_gains.type_kd.get(n, 0.0))]
        if arms or any(joint_type(n) in ARM_TYPES for n in {**self.servo_gains.kp, **self.servo_gains.kd}):
            raise TaskError(None, "servo_gains", f"the arms are driven by the operational-space law alone; expected "
                            f"kp and kd 0 on {list(ARM_TYPES)}, got gains on {arms or 'single arm joints'}")

    def control_period_s(self, time_step_s: float) -> float:
        """The law's period, checked to be a whole number of plant steps."""
        return reflex_period_s(self.control_rate_hz, time_step_s, "control_rate_hz")

    def task_gains(self, frequency_hz: float) -> tuple[float, float]:
        """(Kp in 1/s^2, Kd in 1/s) of a critically damped (damping_ratio 1) task error at frequency_hz."""
        omega = 2 * math.pi * frequency_hz
        return omega * omega, 2 * self.damping_ratio * omega
