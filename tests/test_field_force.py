"""The compiled field arithmetic (`_field_force.hand_force`) agrees with the readable reference in
force_field (basis_force, combine_bases) everywhere, for both combination modes."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adonis_drake import _field_force
from adonis_drake.force_field import ForceFieldConfig, _bell_table, basis_force, combine_bases, field_parameters

TABLE = _bell_table()
coordinate = st.floats(-1.0, 1.0, allow_nan=False)
point = st.tuples(coordinate, coordinate, coordinate)
speed = st.tuples(*(st.floats(-3.0, 3.0, allow_nan=False),) * 3)
distance = st.one_of(st.just(0.0), st.floats(0.0, 1.5, allow_nan=False))


def reference(config, p, v, cur, D_cur, prev, D_prev, w):
    fc = basis_force(p, v, cur, D_cur, config, TABLE)
    if w >= 1.0:
        return fc, list(cur)
    fp = basis_force(p, v, prev, D_prev, config, TABLE, linear_only=D_prev <= 0.0)
    return combine_bases(fp, fc, prev, cur, w, config.combination)


@pytest.mark.parametrize("mode", ["vector_sum", "winner_take_all"])
@settings(max_examples=300, deadline=None)
@given(p=point, v=speed, cur=point, D_cur=distance, prev=point, D_prev=distance, w=st.floats(0.0, 1.2))
def test_compiled_hand_force_matches_the_reference(mode, p, v, cur, D_cur, prev, D_prev, w):
    config = dataclasses.replace(ForceFieldConfig(), combination=mode)
    compiled = _field_force.hand_force(field_parameters(config, TABLE), p, v, cur, D_cur, prev, D_prev, w)
    f, ep = reference(config, p, v, cur, D_cur, prev, D_prev, w)
    np.testing.assert_allclose(compiled[:3], f, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(compiled[3:], ep, rtol=1e-12, atol=1e-15)


def test_bad_params_and_points_are_refused():
    params = field_parameters(ForceFieldConfig(), TABLE)
    with pytest.raises(ValueError, match="params"):
        _field_force.hand_force(params[:-1], (0, 0, 0), (0, 0, 0), (0, 0, 1), 0.0, None, 0.0, 1.0)
    with pytest.raises(ValueError, match="three numbers"):
        _field_force.hand_force(params, (0, 0), (0, 0, 0), (0, 0, 1), 0.0, None, 0.0, 1.0)
