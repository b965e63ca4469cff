"""Shared test fixtures."""

import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RevoluteJoint, SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from adonis_drake.model import Adonis, add_adonis


@pytest.fixture
def adonis() -> Adonis:
    """Adonis as the dances simulate it (no collision geometry), its plant finalized in a diagram."""
    builder = DiagramBuilder()
    handles = add_adonis(builder, self_contact=False)
    builder.Build()
    return handles


@pytest.fixture
def two_link_plant():
    """A factory: a finalized plant world -(revolute about first_axis)- a -(second_joint(a, b))- b,
    returned with body b (the compiled kernels' small cases)."""

    def make(second_joint, first_axis=(0.0, 0.0, 1.0)):
        plant = MultibodyPlant(0.0)
        inertia = SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.1, 0.1)
        a = plant.AddRigidBody("a", inertia)
        b = plant.AddRigidBody("b", inertia)
        plant.AddJoint(RevoluteJoint("ja", plant.world_frame(), a.body_frame(), list(first_axis)))
        plant.AddJoint(second_joint(a, b))
        plant.Finalize()
        return plant, b

    return make
