"""A run's log.csv: written by `write_log_csv_atomic` with Python's shortest repr. Its text must be
what pandas' `to_csv` (the independent writer, used for every other table) gives the same frame,
and it must read back to the same bits."""

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adonis_drake.app.files import write_log_csv_atomic

AWKWARD = [0.0, -0.0, 0.1 + 0.2, 1e-05, 9.999e-05, 1e-4, 1e15, 1e16, 1.5e16, -2.5e-300, 5e-324,
           1.7976931348623157e308, 123456789.123456789, -1.0 / 3.0, math.pi]


def _pandas_text(frame: pd.DataFrame) -> str:
    return frame.to_csv(index=False, lineterminator="\n")


def test_awkward_numbers_are_written_as_pandas_writes_them_and_read_back_bit_for_bit(tmp_path):
    frame = pd.DataFrame({"time_s": AWKWARD, "subtask": np.arange(len(AWKWARD)) - 3,
                          "q_x": [-x for x in AWKWARD]})
    path = write_log_csv_atomic(tmp_path / "log.csv", frame)
    assert path.read_text() == _pandas_text(frame)
    back = pd.read_csv(path)
    assert list(back.columns) == list(frame.columns) and back["subtask"].dtype.kind == "i"
    for name in ("time_s", "q_x"):
        np.testing.assert_array_equal(back[name].to_numpy().view(np.int64), frame[name].to_numpy().view(np.int64))


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(allow_nan=False, allow_infinity=False), st.integers(-10**6, 10**6)),
                min_size=1, max_size=30))
def test_any_finite_log_is_written_as_pandas_writes_it(tmp_path_factory, rows):
    frame = pd.DataFrame(rows, columns=["v_joint", "subtask"])
    path = write_log_csv_atomic(tmp_path_factory.mktemp("log") / "log.csv", frame)
    assert path.read_text() == _pandas_text(frame)


def test_a_column_that_is_not_a_number_is_refused(tmp_path):
    with pytest.raises(TypeError, match="must be numbers"):
        write_log_csv_atomic(tmp_path / "log.csv", pd.DataFrame({"time_s": [0.0], "note": ["x"]}))
    assert not (tmp_path / "log.csv").exists()
