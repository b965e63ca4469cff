"""Gravity-compensated joint PD, one named sub-diagram of Drake's C++ systems (no Python per step).

tau = sat(Kp (q_d - q) + Kd (v_d - v) + g), saturated at the body's effort limits. The velocity
feedback -Kd v is the plant's joint damping (`model.add_adonis(servo_damping=Kd)`), which SAP
integrates implicitly: the servo is stable at any gain and posture the body can take. So the
sub-diagram sends the plant u = tau + Kd v, which is Kp (q_d - q) + Kd v_d + g while unsaturated
(the two Kd v cancel in the same evaluation: no explicit velocity feedback), and the damping takes
Kd v back off. g holds the body against gravity: g(q) of the measured posture (`InverseDynamics` in
gravity-compensation mode, inside the sub-diagram), or a torque fed in on the `feedforward_torque`
input (the joint-torque controller feeds g(q_d(t)) from its plan), or one that comes with the
set-points in a single `command` (the force field computes it at its thought).
Gains are diagonal and may be zero on joints a servo leaves free (the force-field controller's
shoulders and elbows). Both controllers use it: the joint-torque controller on every joint, the
force field for its waist, neck, wrist and humeral-rotation servos.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, MatrixGain, Saturation

from adonis_drake.model import JOINT_NAMES, NUM_DOF, Adonis, stiffness_number
from adonis_drake.tasks import TaskError


def joint_type(name: str) -> str:
    """The joint name without its side, e.g. 'right_elbow_flexion' -> 'elbow_flexion'."""
    for side in ("right_", "left_"):
        if name.startswith(side):
            return name[len(side):]
    return name


JOINT_TYPES = tuple(dict.fromkeys(joint_type(n) for n in JOINT_NAMES))


@dataclass
class PdGains:
    """Per-joint PD gains: kp in N m/rad, kd in N m s/rad.

    `type_kp`/`type_kd` hold one value per joint type (both sides share it, so postures stay
    symmetric); `kp`/`kd` override single joints by full name.
    """

    # N m/rad: stiff enough to track the Macarena's 0.5-1 s moves to a few degrees; natural
    # frequencies 15-40 rad/s against each joint's inertia (arm about the shoulder ~0.45 kg m^2,
    # forearm + hand about the elbow ~0.08, hand about the wrist ~0.004, trunk ~3.7).
    type_kp: dict[str, float] = field(default_factory=lambda: {
        "waist_flexion": 800.0, "waist_lateral_bend": 800.0, "waist_rotation": 500.0,
        "neck_flexion": 60.0, "neck_lateral_bend": 60.0, "neck_rotation": 30.0,
        "shoulder_flexion": 300.0, "shoulder_abduction": 300.0, "shoulder_rotation": 80.0,
        "elbow_flexion": 120.0,
        "wrist_pronation": 10.0, "wrist_flexion": 15.0, "wrist_deviation": 15.0})
    # N m s/rad: damping ratios 0.5-1.3 (the plant's joint damping: stable at any value).
    type_kd: dict[str, float] = field(default_factory=lambda: {
        "waist_flexion": 80.0, "waist_lateral_bend": 80.0, "waist_rotation": 40.0,
        "neck_flexion": 3.0, "neck_lateral_bend": 3.0, "neck_rotation": 1.5,
        "shoulder_flexion": 15.0, "shoulder_abduction": 15.0, "shoulder_rotation": 2.0,
        "elbow_flexion": 4.0,
        "wrist_pronation": 0.15, "wrist_flexion": 0.25, "wrist_deviation": 0.25})
    # Per-joint overrides, by full joint name.
    kp: dict[str, float] = field(default_factory=dict)
    kd: dict[str, float] = field(default_factory=dict)

    def vectors(self) -> tuple[np.ndarray, np.ndarray]:
        """(kp, kd) as 20-vectors in `JOINT_NAMES` order; raises ValueError on a bad name or value."""
        for label, table, valid in (("kp", self.kp, JOINT_NAMES), ("kd", self.kd, JOINT_NAMES),
                                    ("type_kp", self.type_kp, JOINT_TYPES), ("type_kd", self.type_kd, JOINT_TYPES)):
            unknown = sorted(set(table) - set(valid))
            if unknown:
                raise ValueError(f"gains.{label}: unknown joint(s) {unknown}; valid: {', '.join(valid)}")
        for label, table in (("type_kp", self.type_kp), ("type_kd", self.type_kd)):
            missing = [n for n in JOINT_TYPES if n not in table]
            if missing:
                raise ValueError(f"gains.{label}: no value for joint type(s) {missing}")
        kp = np.array([self.kp.get(n, self.type_kp[joint_type(n)]) for n in JOINT_NAMES], dtype=float)
        kd = np.array([self.kd.get(n, self.type_kd[joint_type(n)]) for n in JOINT_NAMES], dtype=float)
        for label, vec in (("kp", kp), ("kd", kd)):
            bad = [JOINT_NAMES[i] for i in range(NUM_DOF) if not math.isfinite(vec[i]) or vec[i] < 0]
            if bad:
                raise ValueError(f"gains.{label}: must be finite and >= 0, got bad values for {bad}")
        return kp, kd


GRAVITY_MODES = ("measured", "input", "command", "none")


def add_joint_pd(builder: DiagramBuilder, adonis: Adonis, gains: PdGains, *, name: str,
                 gravity: str = "measured") -> Diagram:
    """Adds the sub-diagram `name`: u = sat(Kp (q_d - q) + Kd (v_d - v) + g) + Kd v (module
    docstring), and connects the plant's state to it; the plant must carry Kd as its servo damping
    (`add_adonis(servo_damping=...)`).

    Ports: inputs `desired_state` ([q_d; v_d], 40) and `estimated_state` (the plant's [q; v]),
    plus `feedforward_torque` (20, N m) when `gravity` is "input"; output `actuation` (20, N m).
    `gravity`: "measured" g(q) by InverseDynamics, "input" g from the feedforward port, "command"
    one input `command` ([q_d; v_d; g], 60) in place of `desired_state`, "none".
    """
    if gravity not in GRAVITY_MODES:
        raise ValueError(f"gravity must be one of {GRAVITY_MODES}, got {gravity!r}")
    kp, kd = gains.vectors()
    if not np.array_equal(adonis.servo_damping, kd):
        raise ValueError(f"servo {name!r}: the plant's servo damping {adonis.servo_damping.tolist()} is not the "
                         f"servo's kd {kd.tolist()}; build the plant with add_adonis(servo_damping=kd)")
    plant = adonis.plant
    inner = DiagramBuilder()
    K = np.hstack([np.diag(kp), np.diag(kd)])
    if gravity == "command":
        # Kp q_d + Kd v_d + g in one gain: the command's last 20 entries pass straight through.
        desired = inner.AddNamedSystem("command_gain", MatrixGain(np.hstack([K, np.eye(NUM_DOF)])))
        inner.ExportInput(desired.get_input_port(), "command")
    else:
        desired = inner.AddNamedSystem("desired_state_gain", MatrixGain(K))
        inner.ExportInput(desired.get_input_port(), "desired_state")
    feedback = inner.AddNamedSystem("state_feedback_gain", MatrixGain(-K))
    terms = [desired.get_output_port(), feedback.get_output_port()]
    if gravity == "measured":
        inverse_dynamics = inner.AddNamedSystem(
            "gravity_compensation", InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
        inner.ExportInput(feedback.get_input_port(), "estimated_state")
        inner.ConnectInput("estimated_state", inverse_dynamics.get_input_port_estimated_state())
        terms.append(inverse_dynamics.get_output_port_generalized_force())
    else:
        inner.ExportInput(feedback.get_input_port(), "estimated_state")
    total = inner.AddNamedSystem("torque_sum", Adder(len(terms) + (gravity == "input"), NUM_DOF))
    for i, port in enumerate(terms):
        inner.Connect(port, total.get_input_port(i))
    if gravity == "input":
        inner.ExportInput(total.get_input_port(len(terms)), "feedforward_torque")
    limits = adonis.effort_limits()
    saturated = inner.AddNamedSystem("effort_limit", Saturation(-limits, limits))
    inner.Connect(total.get_output_port(), saturated.get_input_port())
    # + Kd v: what the plant's implicit damping takes back off.
    damping = inner.AddNamedSystem("damping_share", MatrixGain(np.hstack([np.zeros((NUM_DOF, NUM_DOF)), np.diag(kd)])))
    inner.ConnectInput("estimated_state", damping.get_input_port())
    actuation = inner.AddNamedSystem("actuation_sum", Adder(2, NUM_DOF))
    inner.Connect(saturated.get_output_port(), actuation.get_input_port(0))
    inner.Connect(damping.get_output_port(), actuation.get_input_port(1))
    inner.ExportOutput(actuation.get_output_port(), "actuation")
    pd = inner.Build()
    pd.set_name(name)
    builder.AddSystem(pd)
    builder.Connect(plant.get_state_output_port(), pd.GetInputPort("estimated_state"))
    return pd


def check_gains(gains: PdGains, adonis: Adonis, path=None, field_name: str = "gains") -> None:
    """Raises TaskError unless the gains are finite, >= 0 and their explicit stiffness is far inside
    its stability bound (the damping is implicit: any kd is stable)."""
    try:
        kp, _ = gains.vectors()
    except ValueError as e:
        raise TaskError(path, field_name, str(e)) from e
    # dt^2 lambda_max(M^-1 Kp) varies with the posture by a few times; the default gains are at
    # 0.023, so a bound of 1 (a quarter of the explicit limit, 4) leaves room everywhere.
    number = stiffness_number(adonis, kp, np.zeros(len(kp)), adonis.plant.time_step())
    if number > 1.0:
        raise TaskError(path, f"{field_name}.kp",
                        f"outside the stability bound of explicit stiffness at dt = {adonis.plant.time_step():g} s: "
                        f"dt^2 * lambda_max(M^-1 Kp) = {number:.2f} at the neutral posture, expected < 1")


# A PD servo follows a sinusoid to within ~10 % in amplitude only well below its natural frequency
# sqrt(kp / I): an oscillation may ask a joint for at most 1 / FOLLOW_RATIO of it (the waist's
# lateral bend, 2.4 Hz at kp 800 N m/rad, allows 1 Hz).
FOLLOW_RATIO = 2.3


def natural_frequency_hz(adonis: Adonis, kp: np.ndarray) -> np.ndarray:
    """(20,) each servo's natural frequency sqrt(kp_i / M_ii) / 2 pi, Hz, with M_ii the joint's
    inertia (Drake's mass matrix, reflected rotor inertia included) in the upright rest posture."""
    context = adonis.plant.CreateDefaultContext()
    return np.sqrt(np.maximum(kp, 0.0) / np.diag(adonis.plant.CalcMassMatrix(context))) / (2 * math.pi)
