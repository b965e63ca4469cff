"""The package's one C extension (everything else is in pyproject.toml).

adonis_drake._palm_kinematics: the force field's per-step palm kinematics, one call instead of
five pydrake calls (+15% on the force-field dance); plain C on Python's own API, no Drake headers
(the pip wheel of Drake ships none).
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("adonis_drake._palm_kinematics", sources=["adonis_drake/_palm_kinematics.c"])])
