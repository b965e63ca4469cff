"""`make golden`: rerun every standard scenario (each controller's default and its variants), each
touch scenario and each of the paper's controllers' paper scenario, and rewrite their golden jerk
tables on purpose, printing the change.

The golden files (tests/golden/<run>.csv and paper_<controller>.csv: subtask, jerk_m2_s5,
duration_s) are reviewed results; the regression tests compare every new run against them.
"""

import pathlib
import sys

import pandas as pd

from adonis_drake.app.runs import run_scenario
from adonis_drake.controllers.registry import PAPER_CONTROLLERS
from adonis_drake.model import REPO_ROOT
from adonis_drake.sim.scenario import load_scenario, paper_scenario_path, run_stem, standard_runs, touch_runs

GOLDEN_DIR = REPO_ROOT / "tests" / "golden"
GOLDEN_COLUMNS = ["subtask", "jerk_m2_s5", "duration_s"]


def golden_path(label: str, *, paper: bool = False) -> pathlib.Path:
    """tests/golden/<run stem>.csv of a standard run (a controller's name, or name-variant), or
    paper_<controller stem>.csv for a controller's paper scenario."""
    return GOLDEN_DIR / f"{'paper_' if paper else ''}{run_stem(label)}.csv"


def golden_table(subtasks: pd.DataFrame) -> pd.DataFrame:
    """The golden columns of a run's subtask table, the jerk left out (NaN) of a subtask that
    oscillates with a hand held on a touch: the hands held on the hips through the hip circles
    slide on them, and a start perturbed by 1e-13 rad moved that subtask's jerk by 14 % (every
    other by 6e-11 at most), so no golden value of it holds on another CPU."""
    table = subtasks[GOLDEN_COLUMNS].copy()
    if "touch_pair" in subtasks:
        sliding = subtasks["touch_pair"].notna() & subtasks["oscillation_requested_hz"].notna()
        table.loc[sliding.to_numpy(), "jerk_m2_s5"] = float("nan")
    return table


def main() -> int:
    runs = [(label, path, False) for label, (_, path) in standard_runs().items()]
    runs += [(label, path, False) for label, (_, path) in touch_runs().items() if label not in standard_runs()]
    runs += [(name, paper_scenario_path(name), True) for name in PAPER_CONTROLLERS]
    for name, path, paper in runs:
        new = golden_table(run_scenario(load_scenario(path), scenario_path=path, progress=False).subtasks)
        target = golden_path(name, paper=paper)
        if target.exists():
            old = pd.read_csv(target)
            diff = new.merge(old, on="subtask", suffixes=("_new", "_old"))
            diff["jerk_change"] = diff.jerk_m2_s5_new / diff.jerk_m2_s5_old - 1
            diff["duration_change_s"] = diff.duration_s_new - diff.duration_s_old
            print(f"{name}: change against {target}")
            print(diff[["subtask", "jerk_m2_s5_old", "jerk_m2_s5_new", "jerk_change", "duration_change_s"]]
                  .to_string(index=False, float_format=lambda x: f"{x:.6g}"))
        GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
        new.to_csv(target, index=False, float_format="%.9g")
        print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
