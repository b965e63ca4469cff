"""The convergent force-field controller (paper Section 5): law.py (the field as plain functions),
sequencer.py (control points, named state), system.py (the LeafSystem), builder.py (the wiring)."""

from adonis_drake.controllers.force_field.builder import add_force_field_controller, reads_ik_plan, validate
from adonis_drake.controllers.force_field.config import ForceFieldConfig

__all__ = ["ForceFieldConfig", "add_force_field_controller", "reads_ik_plan", "validate"]
