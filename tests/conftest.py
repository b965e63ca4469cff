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
