"""The package's C extensions (everything else is in pyproject.toml): the force field's per-step
hot path, plain C on Python's own API, no Drake headers (the pip wheel of Drake ships none).

adonis_drake._palm_kinematics: both palms' position and velocity, one call instead of five pydrake
calls (+15% on the force-field dance). adonis_drake._field_force: one hand's force and EP from its
bases, the arithmetic of force_field.basis_force and combine_bases (+5%). adonis_drake._gravity: the
servos' gravity torques, in place of an InverseDynamics system (+11%).
"""

from setuptools import Extension, setup

POSE_H = ["adonis_drake/_pose.h"]  # shared by the two multibody kernels

setup(ext_modules=[
    Extension("adonis_drake._palm_kinematics", sources=["adonis_drake/_palm_kinematics.c"], depends=POSE_H),
    Extension("adonis_drake._field_force", sources=["adonis_drake/_field_force.c"]),
    Extension("adonis_drake._gravity", sources=["adonis_drake/_gravity.c"], depends=POSE_H),
])
