"""The golden jerk tables' comparison, shared by the tests of every run that has one."""

import numpy as np
import pandas as pd

# What may differ between two machines that run the same plan bits (the plans of data/plans/, or the
# paper scenarios' hand-made files) on the same wheels: only the last bits of floating-point kernels
# that numpy's BLAS and SIMD loops choose per CPU. A relative error of ~1e-16 in the state grows to
# ~1e-14 over a dance's 10^4-10^5 steps; the jerk is the second difference of logged velocities over
# dt^2 = 1e-6 s^2, which makes that ~1e-8 m/s^3 against a subtask's r.m.s. jerk of 1-10^3 m/s^3, a
# relative 1e-8 at the worst (the palm rotations). 1e-6 leaves a factor of 100 over that, and is far
# below a change of behaviour: a 1% change of a gain, a posture or a duration moves jerk by > 1%.
# With self-contact (the touch runs) the contact solver amplifies such differences more: measured by
# perturbing the initial posture by 1e-13 rad (1000 times a last bit), one subtask's jerk moved by
# 1.0e-7 (the joint torque's hip circles, the hands sliding on the hips) and 9e-9 (the force field's),
# every other by at most 2e-11: the same tolerance holds, by a factor of 10 at the worst. With the
# hands held on the hips through the circles of the tapered-forearm touch dance the same
# perturbation moved 13's jerk by 14 % under both controllers (every other subtask by 6e-11 at
# most): a golden table leaves that jerk out (`app.golden.golden_table`).
# Durations are whole plant steps: the same step (half a step's tolerance).
GOLDEN_JERK_RTOL = 1e-6
GOLDEN_DURATION_ATOL_S = 0.5e-3


def assert_matches_golden(new: pd.DataFrame, path) -> None:
    """A run's golden columns against the reviewed table at `path` (`make golden` rewrites it)."""
    golden = pd.read_csv(path)
    assert list(new.subtask) == list(golden.subtask)
    np.testing.assert_allclose(new.jerk_m2_s5, golden.jerk_m2_s5, rtol=GOLDEN_JERK_RTOL, equal_nan=True,
                               err_msg=f"{path} (a change of behaviour? `make golden` rewrites it on purpose)")
    np.testing.assert_allclose(new.duration_s, golden.duration_s, atol=GOLDEN_DURATION_ATOL_S, equal_nan=True,
                               err_msg=str(path))
