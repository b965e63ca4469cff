"""Gravity-compensated joint PD servos built only from Drake's C++ systems (no Python per step).

u = Kp (q_d - q) + Kd (v_d - v) + g(q), with g(q) the torque that holds the body against gravity
(`InverseDynamics` in gravity-compensation mode). Gains are diagonal and may be zero on joints the
servo leaves free (the force-field controller's shoulders and elbows). The pieces are public so
that a controller can wire the law differently (the joint-torque controller feeds the time-only
part from its plan).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import Adder, MatrixGain

from adonis_drake.model import JOINT_NAMES, NUM_DOF, Adonis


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
    # N m s/rad: damping ratios 0.5-1.3, and inside the explicit-PD stability bound
    # dt * lambda_max(M^-1 Kd) < 1 at 1 ms with margin (about 0.35 at neutral; tested).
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


def pd_stability_number(adonis: Adonis, kd: np.ndarray, q: np.ndarray, time_step: float) -> float:
    """dt * lambda_max(M(q)^-1 Kd): explicit PD at step dt is stable only when this is below ~1."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    M = plant.CalcMassMatrix(context)
    # M^-1 Kd is similar to the symmetric Kd^1/2 M^-1 Kd^1/2, whose eigenvalues are real.
    s = np.sqrt(np.asarray(kd, dtype=float))
    A = s[:, None] * np.linalg.inv(M) * s[None, :]
    return float(time_step * np.max(np.linalg.eigvalsh(0.5 * (A + A.T))))


@dataclass
class ServoPorts:
    """The servo's ports: desired state in, joint torques out."""

    desired_state: InputPort  # [q_d; v_d], 40-vector in JOINT_NAMES order.
    actuation: OutputPort  # 20 joint torques, N m.


def add_pd_feedback(builder: DiagramBuilder, adonis: Adonis, gains: PdGains, *, name: str) -> OutputPort:
    """Adds -Kp q - Kd v (one MatrixGain on the plant's state): the feedback half of a PD law."""
    kp, kd = gains.vectors()
    feedback = builder.AddNamedSystem(f"{name}_feedback", MatrixGain(-np.hstack([np.diag(kp), np.diag(kd)])))
    builder.Connect(adonis.plant.get_state_output_port(), feedback.get_input_port())
    return feedback.get_output_port()


def add_gravity_compensation(builder: DiagramBuilder, adonis: Adonis, *, name: str) -> OutputPort:
    """Adds g(q), the torque that holds the measured posture against gravity (`InverseDynamics`)."""
    plant = adonis.plant
    inverse_dynamics = builder.AddNamedSystem(
        f"{name}_gravity_compensation",
        InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    builder.Connect(plant.get_state_output_port(), inverse_dynamics.get_input_port_estimated_state())
    return inverse_dynamics.get_output_port_generalized_force()


def add_gravity_compensated_pd(builder: DiagramBuilder, adonis: Adonis, gains: PdGains, *,
                               name: str = "joint_pd", gravity: OutputPort | None = None) -> ServoPorts:
    """Adds u = Kp(q_d - q) + Kd(v_d - v) + g(q) to `builder`, reading the plant's state.

    Built as K x_d + (-K) x + g(q) (two MatrixGains, InverseDynamics and one Adder: the fewest C++
    systems, each one costing framework time per step); `gravity`, when given, is the g(q) port to
    use instead of an InverseDynamics of its own. Returns the desired-state input (to connect) and
    the torque output (to feed the plant, or to sum with another controller's torques).
    """
    kp, kd = gains.vectors()
    desired = builder.AddNamedSystem(f"{name}_gains", MatrixGain(np.hstack([np.diag(kp), np.diag(kd)])))
    feedback = add_pd_feedback(builder, adonis, gains, name=name)
    if gravity is None:
        gravity = add_gravity_compensation(builder, adonis, name=name)
    total = builder.AddNamedSystem(f"{name}_torque", Adder(3, NUM_DOF))
    builder.Connect(desired.get_output_port(), total.get_input_port(0))
    builder.Connect(feedback, total.get_input_port(1))
    builder.Connect(gravity, total.get_input_port(2))
    return ServoPorts(desired_state=desired.get_input_port(), actuation=total.get_output_port())
