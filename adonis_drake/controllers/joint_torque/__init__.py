"""The joint-space PD torque controller (paper Section 6): config.py and builder.py."""

from adonis_drake.controllers.joint_torque.builder import add_joint_torque_controller, validate
from adonis_drake.controllers.joint_torque.config import JointTorqueConfig

__all__ = ["JointTorqueConfig", "add_joint_torque_controller", "validate"]
