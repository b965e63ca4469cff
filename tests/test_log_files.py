"""A run's log.parquet (`write_log_atomic`): it reads back to the same bits and column types, and
`adonis-drake export DIR --csv` writes the CSV that pandas writes for the same frame, which reads
back to the same bits too."""

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adonis_drake.app.cli import main
from adonis_drake.app.files import write_log_atomic

AWKWARD = [0.0, -0.0, 0.1 + 0.2, 1e-05, 9.999e-05, 1e-4, 1e15, 1e16, 1.5e16, -2.5e-300, 5e-324,
           1.7976931348623157e308, 123456789.123456789, -1.0 / 3.0, math.pi]


def _same_bits(a: pd.Series, b: pd.Series) -> None:
    np.testing.assert_array_equal(a.to_numpy().view(np.int64), b.to_numpy().view(np.int64))


def test_awkward_numbers_read_back_bit_for_bit_with_their_types(tmp_path):
    frame = pd.DataFrame({"time_s": AWKWARD, "subtask": np.arange(len(AWKWARD)) - 3,
                          "q_x": [-x for x in AWKWARD]})
    back = pd.read_parquet(write_log_atomic(tmp_path / "log.parquet", frame))
    assert list(back.columns) == list(frame.columns) and back["subtask"].dtype.kind == "i"
    for name in ("time_s", "q_x"):
        _same_bits(back[name], frame[name])
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]  # the temporary file was renamed


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(allow_nan=False, allow_infinity=False), st.integers(-10**6, 10**6)),
                min_size=1, max_size=30))
def test_any_finite_log_reads_back_bit_for_bit(tmp_path_factory, rows):
    frame = pd.DataFrame(rows, columns=["v_joint", "subtask"])
    back = pd.read_parquet(write_log_atomic(tmp_path_factory.mktemp("log") / "log.parquet", frame))
    _same_bits(back["v_joint"], frame["v_joint"])
    np.testing.assert_array_equal(back["subtask"], frame["subtask"])


def test_a_column_that_is_not_a_number_is_refused(tmp_path):
    with pytest.raises(TypeError, match="must be numbers"):
        write_log_atomic(tmp_path / "log.parquet", pd.DataFrame({"time_s": [0.0], "note": ["x"]}))
    assert not list(tmp_path.iterdir())


def test_export_writes_csv_as_pandas_does_for_every_run_folder_of_a_reproduction(tmp_path, capsys):
    frame = pd.DataFrame({"time_s": AWKWARD, "subtask": np.arange(len(AWKWARD))})
    for run in ("joint_torque", "force_field"):
        write_log_atomic(tmp_path / run / "log.parquet", frame)
    assert main(["export", str(tmp_path), "--csv"]) == 0
    for run in ("joint_torque", "force_field"):
        csv = tmp_path / run / "log.csv"
        assert csv.read_text() == frame.to_csv(index=False, lineterminator="\n")
        _same_bits(pd.read_csv(csv)["time_s"], frame["time_s"])
    assert str(tmp_path / "force_field" / "log.csv") in capsys.readouterr().out


def test_export_of_a_folder_without_a_log_is_a_clear_error(tmp_path, capsys):
    assert main(["export", str(tmp_path), "--csv"]) == 2
    assert f"{tmp_path}: no log.parquet" in capsys.readouterr().err
