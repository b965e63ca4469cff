"""The controllers: one folder each (joint_torque/, force_field/), the shared servos, the registry."""
