"""Adonis in Drake: loads models/adonis.urdf and gives named access to joints, palms and landmarks.

Nothing else in the package parses the URDF. Joint order is fixed and documented in
`JOINT_NAMES`; it is also the plant's position, velocity and actuator order (checked on load), so a
position vector indexed by `JOINT_NAMES` can be handed to the plant as it is.
"""

from __future__ import annotations

import math
import pathlib
import re
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import Frame, RevoluteJoint
from pydrake.systems.framework import Diagram, DiagramBuilder

# The repository: the package is installed editable from it (see README), and the committed model,
# dances and scenarios live beside it.
REPO_ROOT = pathlib.Path(__file__).resolve().parents[1]
MODEL_PATH = REPO_ROOT / "models" / "adonis.urdf"
PAPER_FIGURE3_PATH = REPO_ROOT / "data" / "figure3_jerk.csv"  # the paper's Figure 3 as numbers

# Discrete time step of the plant, s. 1 ms keeps the servos' explicit stiffness far inside its
# stability bound (their damping is implicit) and the jerk's triple difference well resolved.
DEFAULT_TIME_STEP_S = 1e-3

HANDS = ("right", "left")
_CENTRE_3DOF = ("flexion", "lateral_bend", "rotation")
_ARM = ("shoulder_flexion", "shoulder_abduction", "shoulder_rotation", "elbow_flexion",
        "wrist_pronation", "wrist_flexion", "wrist_deviation")

# The 20 DOF in the fixed order used everywhere (q, v, actuators, logs): waist, neck, right arm,
# left arm. Positive directions (right side; the left side's axes are mirrored so that the same
# angle gives the mirror-image posture):
#   waist/neck_flexion: forward / chin down; *_lateral_bend: to the right; *_rotation: to the left;
#   shoulder_flexion: arm raised forward; shoulder_abduction: arm raised sideways, away from the
#   body; shoulder_rotation: internal rotation; elbow_flexion: elbow bent; wrist_pronation: palm
#   turned down/back (negative = supination, palm up/forward); wrist_flexion: toward the palm;
#   wrist_deviation: radial (thumb side).
JOINT_NAMES: tuple[str, ...] = (
    tuple(f"waist_{a}" for a in _CENTRE_3DOF)
    + tuple(f"neck_{a}" for a in _CENTRE_3DOF)
    + tuple(f"right_{a}" for a in _ARM)
    + tuple(f"left_{a}" for a in _ARM)
)
NUM_DOF = len(JOINT_NAMES)

# The seven joints of each arm.
ARM_JOINTS = {hand: tuple(f"{hand}_{a}" for a in _ARM) for hand in HANDS}

# Bodies with mass (the "8 rigid links" of the paper).
BODY_NAMES = ("torso", "head", "right_upper_arm", "right_forearm", "right_hand",
              "left_upper_arm", "left_forearm", "left_hand")
PALM_FRAME_NAMES = {hand: f"{hand}_palm" for hand in HANDS}
LANDMARK_NAMES = ("left_shoulder_top", "right_shoulder_top", "head_back", "left_ribs",
                  "right_ribs", "left_hip", "right_hip", "sternum")
# Bodies whose clearance is watched: a hand or forearm must not pass through the head or torso.
MOVING_BODY_NAMES = tuple(f"{hand}_{b}" for hand in HANDS for b in ("hand", "forearm"))
TRUNK_BODY_NAMES = ("torso", "head")
# The bodies with collision shapes, which a palm may touch (the pelvis's include the thighs).
TOUCHABLE_BODY_NAMES = ("pelvis", "torso", "head", *(f"{hand}_{b}" for hand in HANDS
                                                     for b in ("upper_arm", "forearm", "hand")))


def _mirror_index() -> tuple[np.ndarray, np.ndarray]:
    """Permutation and signs taking a posture to its mirror image through the sagittal plane."""
    perm = np.arange(NUM_DOF)
    sign = np.ones(NUM_DOF)
    for i, name in enumerate(JOINT_NAMES):
        if name.startswith("right_"):
            perm[i] = JOINT_NAMES.index("left_" + name[len("right_"):])
        elif name.startswith("left_"):
            perm[i] = JOINT_NAMES.index("right_" + name[len("left_"):])
        elif name.endswith(("lateral_bend", "rotation")):
            sign[i] = -1.0
    return perm, sign


_MIRROR_PERM, _MIRROR_SIGN = _mirror_index()


def mirror_positions(q: np.ndarray) -> np.ndarray:
    """The mirror-image posture: left and right arms swapped, trunk bends and turns negated."""
    q = np.asarray(q, dtype=float)
    return _MIRROR_SIGN * q[_MIRROR_PERM]


def positions_from_mapping(angles: Mapping[str, float], *, degrees: bool = False,
                           base: np.ndarray | None = None) -> np.ndarray:
    """A full 20-vector from `{joint_name: angle}`; joints not named keep `base` (default zero).

    Raises ValueError naming any unknown joint and listing the valid ones.
    """
    q = np.zeros(NUM_DOF) if base is None else np.array(base, dtype=float)
    unknown = sorted(set(angles) - set(JOINT_NAMES))
    if unknown:
        raise ValueError(f"unknown joint name(s) {unknown}; valid joints are: {', '.join(JOINT_NAMES)}")
    scale = math.pi / 180.0 if degrees else 1.0
    for name, angle in angles.items():
        q[JOINT_NAMES.index(name)] = float(angle) * scale
    return q


def joint_index(name: str) -> int:
    """Index of a joint in `JOINT_NAMES` (= the plant's q, v and actuator index)."""
    if name not in JOINT_NAMES:
        raise ValueError(f"unknown joint name {name!r}; valid joints are: {', '.join(JOINT_NAMES)}")
    return JOINT_NAMES.index(name)


@dataclass
class Adonis:
    """Handles to Adonis inside a diagram under construction (or built)."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    # The servos' velocity gains (N m s/rad, `JOINT_NAMES` order) added to the joints' damping
    # (`add_adonis(servo_damping=...)`); zero: no servo's D term is in the plant.
    servo_damping: np.ndarray = field(default_factory=lambda: np.zeros(NUM_DOF))
    # The body's effort limits (N m, `JOINT_NAMES` order): the plant's own, unless servos with
    # damping in the plant drive it, which saturate their whole torque at these (`servos.add_joint_pd`).
    body_effort_limits: np.ndarray | None = None

    def body_context(self):
        """A plant context whose joints have the body's own damping only (the servos' D terms,
        `servo_damping`, taken out): for the dynamics of the body, e.g. a plan's inverse dynamics."""
        context = self.plant.CreateDefaultContext()
        for name, d in zip(JOINT_NAMES, self.servo_damping, strict=True):
            joint = self.plant.GetJointByName(name)
            joint.SetDampingVector(context, joint.default_damping_vector() - d)
        return context

    def joint(self, name: str) -> RevoluteJoint:
        """The revolute joint called `name`."""
        joint_index(name)
        return self.plant.GetJointByName(name)

    def palm_frame(self, hand: str) -> Frame:
        """The palm frame of `hand` ('right' or 'left'): origin at the palm centre, +z the normal."""
        if hand not in PALM_FRAME_NAMES:
            raise ValueError(f"unknown hand {hand!r}; valid hands are: {', '.join(HANDS)}")
        return self.plant.GetFrameByName(PALM_FRAME_NAMES[hand])

    def landmark_frame(self, name: str) -> Frame:
        """A body landmark the dance touches (see `LANDMARK_NAMES`)."""
        if name not in LANDMARK_NAMES:
            raise ValueError(f"unknown landmark {name!r}; valid landmarks are: {', '.join(LANDMARK_NAMES)}")
        return self.plant.GetFrameByName(name)

    def torso_frame(self) -> Frame:
        """The torso body frame: origin at the waist joint, axes as the world's at zero."""
        return self.plant.GetBodyByName("torso").body_frame()

    def position_lower_limits(self) -> np.ndarray:
        """Joint lower limits, rad, in `JOINT_NAMES` order."""
        return self.plant.GetPositionLowerLimits()

    def position_upper_limits(self) -> np.ndarray:
        """Joint upper limits, rad, in `JOINT_NAMES` order."""
        return self.plant.GetPositionUpperLimits()

    def effort_limits(self) -> np.ndarray:
        """The body's effort limits, N m, in `JOINT_NAMES` order."""
        return self.plant.GetEffortUpperLimits() if self.body_effort_limits is None else self.body_effort_limits


def stiffness_number(adonis: Adonis, kp: np.ndarray, q: np.ndarray, time_step: float) -> float:
    """dt^2 * lambda_max(M(q)^-1 Kp): an explicit joint stiffness Kp at step dt is stable only
    while this stays well below 4 (the squared largest natural frequency times dt^2)."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    M = plant.CalcMassMatrix(context)
    # M^-1 Kp is similar to the symmetric Kp^1/2 M^-1 Kp^1/2, whose eigenvalues are real.
    s = np.sqrt(np.asarray(kp, dtype=float))
    A = s[:, None] * np.linalg.inv(M) * s[None, :]
    return float(time_step**2 * np.max(np.linalg.eigvalsh(0.5 * (A + A.T))))


def add_adonis(builder: DiagramBuilder, *, time_step: float = DEFAULT_TIME_STEP_S,
               self_contact: bool = True, servo_damping: np.ndarray | None = None) -> Adonis:
    """Adds Adonis (discrete plant with SAP, plus its SceneGraph) to `builder`; finalizes the plant.

    `servo_damping` (N m s/rad per joint): the velocity gains of the servos that will drive it,
    added to each joint's own damping. SAP integrates joint damping implicitly, so a servo's D
    term there is stable at any gain and posture (as explicit feedback it was stable only while
    dt * lambda_max(M^-1 Kd) < 1, which a raised arm's light distal links broke). The plant's own
    clamp of the actuation at the effort limits is then lifted: it would cut the servo's explicit
    part alone (Kp e + Kd v_d + g, large in a fast move that the damping mostly cancels), and the
    servo saturates its whole torque at the body's limits instead.

    With `self_contact=False` the model is loaded without its collision geometry, so the body
    exerts no contact forces on itself (the paper's Adonis had no collision detection) and the
    plant makes no geometry query per step (docs/performance.md); clearance is measured on a
    plant of its own that has the geometry (goals.ClearanceMeter, `make_adonis_diagram`).
    """
    # Choice: the plant's output ports are computed from the current state when asked for, not
    # sampled at every step. Only the state port is read during a run; sampling the others
    # (reaction forces, contact results, accelerations) cost time and nothing reads them
    # (docs/performance.md).
    config = MultibodyPlantConfig(time_step=time_step, discrete_contact_approximation="lagged", contact_model="point",
                                  use_sampled_output_ports=False)
    if time_step == 0:
        config.discrete_contact_approximation = ""
    plant, scene_graph = AddMultibodyPlant(config, builder)
    plant.set_name("adonis_plant")
    scene_graph.set_name("scene_graph")
    if self_contact:
        Parser(plant).AddModels(str(MODEL_PATH))
    else:
        Parser(plant).AddModelsFromString(_without_collision_geometry(MODEL_PATH.read_text()), "urdf")
    damping = np.zeros(NUM_DOF) if servo_damping is None else np.asarray(servo_damping, dtype=float)
    body_limits = None
    if np.any(damping):
        actuators = [plant.GetJointActuatorByName(name) for name in JOINT_NAMES]
        body_limits = np.array([actuator.effort_limit() for actuator in actuators])
        for name, d, actuator in zip(JOINT_NAMES, damping, actuators, strict=True):
            joint = plant.GetJointByName(name)
            joint.set_default_damping_vector(joint.default_damping_vector() + d)
            actuator.set_effort_limit(np.inf)
    plant.Finalize()
    _check_order(plant)
    return Adonis(plant=plant, scene_graph=scene_graph, servo_damping=damping, body_effort_limits=body_limits)


def _without_collision_geometry(urdf: str) -> str:
    """The URDF text with every <collision> element removed (visuals, inertias and frames kept)."""
    stripped = re.sub(r"<collision\b.*?</collision>", "", urdf, flags=re.S)
    if "<collision" in stripped:
        raise RuntimeError(f"{MODEL_PATH}: a <collision> element is not closed")
    return stripped


def _check_order(plant: MultibodyPlant) -> None:
    """The plant's q, v and actuator order must be `JOINT_NAMES`: the rest of the code relies on it."""
    for name in JOINT_NAMES:
        j = plant.GetJointByName(name)
        i = JOINT_NAMES.index(name)
        actuator = plant.GetJointActuatorByName(name)
        if (j.position_start(), j.velocity_start(), int(actuator.input_start())) != (i, i, i):
            raise RuntimeError(f"{MODEL_PATH}: joint {name} is not at index {i} of q, v and u")


def make_adonis_diagram(*, time_step: float = DEFAULT_TIME_STEP_S) -> tuple[Diagram, Adonis]:
    """A diagram holding only Adonis (plant + SceneGraph), for kinematics and geometry queries."""
    builder = DiagramBuilder()
    adonis = add_adonis(builder, time_step=time_step)
    diagram = builder.Build()
    diagram.set_name("adonis_only")
    return diagram, adonis


def summary_table(adonis: Adonis) -> str:
    """Text table of the links with mass (mass, CM, inertia) and the joints (limits, effort)."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    lines = ["links with mass:",
             f"  {'link':<18}{'mass kg':>9}{'CM z m':>9}{'Ixx':>9}{'Iyy':>9}{'Izz':>9}  (kg m^2, about CM)"]
    total = 0.0
    for name in BODY_NAMES:
        body = plant.GetBodyByName(name)
        M = body.CalcSpatialInertiaInBodyFrame(context)
        I_com = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
        total += M.get_mass()
        lines.append(f"  {name:<18}{M.get_mass():>9.3f}{M.get_com()[2]:>9.3f}"
                     f"{I_com[0, 0]:>9.4f}{I_com[1, 1]:>9.4f}{I_com[2, 2]:>9.4f}")
    lines.append(f"  {'total':<18}{total:>9.3f}")
    lines.append("joints (deg; N m):")
    lines.append(f"  {'joint':<28}{'lower':>8}{'upper':>8}{'effort':>8}  axis (parent frame)")
    lo, hi, effort = adonis.position_lower_limits(), adonis.position_upper_limits(), adonis.effort_limits()
    for i, name in enumerate(JOINT_NAMES):
        axis = adonis.joint(name).revolute_axis()
        lines.append(f"  {name:<28}{math.degrees(lo[i]):>8.0f}{math.degrees(hi[i]):>8.0f}{effort[i]:>8.0f}"
                     f"  [{axis[0]:+.0f} {axis[1]:+.0f} {axis[2]:+.0f}]")
    return "\n".join(lines)
