"""Shared test fixtures."""

import pytest
from pydrake.systems.framework import DiagramBuilder

from adonis_drake.model import Adonis, add_adonis


@pytest.fixture
def adonis() -> Adonis:
    """Adonis as the dances simulate it (no collision geometry), its plant finalized in a diagram."""
    builder = DiagramBuilder()
    handles = add_adonis(builder, self_contact=False)
    builder.Build()
    return handles


# The torso-frame geometry of the model (models/generate_adonis_urdf.py): the shoulder joints sit
# at y = +-0.20 m, 0.33 m above the waist joint.
SHOULDER_Z_T = 0.33
SHOULDER_Y_T = 0.20


def _elbow_rule_broken(adonis: Adonis, plant_context, subtask) -> str | None:
    """None if the moving arm's elbow is where a dancer puts it for the subtask's Cartesian goal
    (shoulder, rib and sternum touches: below the shoulder and in front of the chest; behind the head: out
    to the side and above the shoulder; on the hips: out to the side, more than behind), else what
    is wrong."""
    x, y, z = adonis.plant.GetBodyByName(f"{subtask.hand}_forearm").body_frame().CalcPose(
        plant_context, adonis.torso_frame()).translation()
    side = abs(y) if (y < 0) == (subtask.hand == "right") else -abs(y)  # outward on the hand's own side
    where = f"subtask {subtask.id}: elbow at x {x:.3f}, y {y:.3f}, z {z:.3f} m (torso frame)"
    if "shoulder" in subtask.goal.landmark or "ribs" in subtask.goal.landmark or subtask.goal.landmark == "sternum":
        return None if z < SHOULDER_Z_T and x > 0.1 else where
    if subtask.goal.landmark == "head_back":
        return None if side > SHOULDER_Y_T and z > SHOULDER_Z_T else where
    return None if side - SHOULDER_Y_T > max(0.05, -x) else where


@pytest.fixture(scope="session")
def elbow_rule_broken():
    """The elbow rules of the believable-body issue as a function (adonis, plant context, subtask)."""
    return _elbow_rule_broken
