"""The force field's hand-force applicator: the fields' forces and torques, as commands in the
frames of the bodies they act on, turned into the plant's spatial forces by Drake's C++ `Propeller`.

`Propeller` is Drake's one C++ system that turns a vector into `ExternallyAppliedSpatialForce`s on
bodies: each of its "propellers" pushes (`thrust_ratio`) or twists (`moment_ratio`) along the z-axis
of a frame fixed in a body, in proportion to one command. Three at right angles at a palm give
any force there in the palm's frame, three more any torque; three at each elbow any elbow force.
The field computes its world-frame forces at its own rate and expresses them in those frames, so
between updates a command is fixed in the body, as a muscle's line of pull is fixed in the limb,
while a first-order hold moves it from one update's value to the next; no Python runs at the
plant's step (docs/performance.md).
"""

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import Propeller, PropellerInfo

from adonis_drake.model import HANDS, Adonis

# Frames whose z-axis is the x, y and z axis of the frame they are fixed to.
_ALONG_AXES = (RotationMatrix.MakeYRotation(np.pi / 2), RotationMatrix.MakeXRotation(-np.pi / 2), RotationMatrix())
# The commands, in order: right palm force (3, N, palm frame), right palm torque (3, N m, palm
# frame), the same for the left palm, then the right and left elbow force (3 each, N, forearm frame).
NUM_COMMANDS = 18


def elbow_frames(adonis: Adonis) -> list:
    """Where the elbow fields act: the forearms' body frames (their origins are the elbow joints)."""
    return [adonis.plant.GetBodyByName(f"{hand}_forearm").body_frame() for hand in HANDS]


def hand_force_applicator(adonis: Adonis) -> Propeller:
    """A `Propeller` with one unit "propeller" per command (see `NUM_COMMANDS` for their order)."""
    infos = []
    for hand in HANDS:
        palm = adonis.palm_frame(hand)
        X_BP = palm.GetFixedPoseInBodyFrame()
        for thrust, moment in ((1.0, 0.0), (0.0, 1.0)):
            infos += [PropellerInfo(palm.body().index(), X_BP @ RigidTransform(R, np.zeros(3)), thrust, moment)
                      for R in _ALONG_AXES]
    for frame in elbow_frames(adonis):
        infos += [PropellerInfo(frame.body().index(), RigidTransform(R, np.zeros(3)), 1.0, 0.0) for R in _ALONG_AXES]
    return Propeller(infos)


def commands(palm_forces_W, palm_torques_W, elbow_forces_W, R_WP, R_WE) -> np.ndarray:
    """The applicator's commands (18) for world-frame palm forces, palm torques and elbow forces
    (each (2, 3)), given the palms' and forearms' orientations (each (2, 3, 3))."""
    parts = []
    for i in range(2):
        parts += [R_WP[i].T @ palm_forces_W[i], R_WP[i].T @ palm_torques_W[i]]
    parts += [R_WE[i].T @ elbow_forces_W[i] for i in range(2)]
    return np.concatenate(parts)
