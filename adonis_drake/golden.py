"""`make golden`: rerun both dances and rewrite the golden jerk tables on purpose, printing the change.

The golden files (tests/golden/<controller>.csv: subtask, jerk_m2_s5, duration_s) are reviewed
results; tests/test_reproduction.py compares every new run against them.
"""

import pathlib
import sys

import pandas as pd

from adonis_drake.runs import run_macarena
from adonis_drake.tasks import REPO_ROOT

GOLDEN_DIR = REPO_ROOT / "tests" / "golden"
GOLDEN_FILES = {"joint-torque": "joint_torque.csv", "force-field": "force_field.csv"}
GOLDEN_COLUMNS = ["subtask", "jerk_m2_s5", "duration_s"]


def golden_table(subtasks: pd.DataFrame) -> pd.DataFrame:
    """The golden columns of a run's subtask table."""
    return subtasks[GOLDEN_COLUMNS].copy()


def main() -> int:
    for controller, name in GOLDEN_FILES.items():
        new = golden_table(run_macarena(controller, progress=False).subtasks)
        path = pathlib.Path(GOLDEN_DIR / name)
        if path.exists():
            old = pd.read_csv(path)
            diff = new.merge(old, on="subtask", suffixes=("_new", "_old"))
            diff["jerk_change"] = diff.jerk_m2_s5_new / diff.jerk_m2_s5_old - 1
            diff["duration_change_s"] = diff.duration_s_new - diff.duration_s_old
            print(f"{controller}: change against {path}")
            print(diff[["subtask", "jerk_m2_s5_old", "jerk_m2_s5_new", "jerk_change", "duration_change_s"]]
                  .to_string(index=False, float_format=lambda x: f"{x:.6g}"))
        GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
        new.to_csv(path, index=False, float_format="%.9g")
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
