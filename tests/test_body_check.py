"""Every run checks the body (evaluation/body.py): two parts through each other or a joint driven
into its limit marks the step, is printed, recorded in the manifest, and fails `run --strict`."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from adonis_drake.app.cli import main
from adonis_drake.evaluation.body import HIT_LIMIT_DEG, collision, limit_hits
from adonis_drake.model import JOINT_NAMES, NUM_DOF, REPO_ROOT

TIME = np.arange(0.0, 1.0, 0.001)


@pytest.mark.oracle
def test_a_dip_below_zero_is_named_at_its_deepest_and_a_graze_is_not():
    clearance = 0.02 - 0.05 * np.exp(-((TIME - 0.6) / 0.05) ** 2)  # deepest -3 cm at 0.6 s
    pairs = {600: "right_forearm vs torso"}
    assert collision(TIME, clearance, lambda i: pairs.get(i, "?"), 0, len(TIME) - 1) == \
        "right_forearm vs torso 3.00 cm deep at 0.600 s"
    assert collision(TIME, clearance, lambda i: "?", 0, 400) == ""  # before the dip
    assert collision(TIME, np.zeros_like(TIME), lambda i: "?", 0, len(TIME) - 1) == ""  # touching is not through


@pytest.mark.oracle
def test_a_joint_within_half_a_degree_of_its_limit_is_named_at_the_first_row():
    lower, upper = np.full(NUM_DOF, -1.0), np.full(NUM_DOF, 2.0)
    q = np.zeros((len(TIME), NUM_DOF))
    elbow, wrist = JOINT_NAMES.index("right_elbow_flexion"), JOINT_NAMES.index("left_wrist_flexion")
    q[:, elbow] = 2.0 * TIME  # reaches 2 - 0.5 deg at t = (2 - radians(0.5)) / 2
    q[:, wrist] = -1.0 + math.radians(HIT_LIMIT_DEG) + 1e-6  # just outside the margin: not a hit
    first = math.ceil((2.0 - math.radians(HIT_LIMIT_DEG)) / 2.0 / 0.001 - 1e-9)
    assert limit_hits(TIME, q, lower, upper, 0, len(TIME) - 1) == \
        f"right_elbow_flexion at its upper limit ({math.degrees(2.0):.1f} deg) at {TIME[first]:.3f} s"
    q[:, wrist] -= 2e-6
    assert "left_wrist_flexion at its lower limit (-57.3 deg) at 0.000 s" in limit_hits(TIME, q, lower, upper, 0,
                                                                                       len(TIME) - 1)
    assert limit_hits(TIME, np.zeros_like(q), lower, upper, 0, len(TIME) - 1) == ""


def test_a_run_through_the_body_says_so_and_fails_strict(tmp_path, capsys):
    """The paper's hand-made joint-torque plan passes the arms through each other (6, 10) and the
    hands into the hips (11, 12): `run --strict` writes the folder and exits 1; each step whose
    all-pair clearance went below zero is `collided`, naming its closest pair; the output has one
    warning line per problem and the manifest the same problems."""
    out = tmp_path / "run"
    assert main(["run", str(REPO_ROOT / "scenarios" / "paper_macarena_joint_torque.yaml"), "--out", str(out),
                 "--strict"]) == 1
    printed = capsys.readouterr().out
    table = pd.read_csv(out / "subtasks.csv", keep_default_na=False, na_values=[""])
    through = table[table["min_clearance_m"] < 0]
    assert set(through["subtask"]) >= {6, 10, 11, 12}
    for row in through.itertuples():
        assert row.goal_status.startswith("collided") and row.collision.startswith(row.closest_pair)
        assert f"{-100 * row.min_clearance_m:.2f} cm deep" in row.collision
    assert (table.loc[table["min_clearance_m"] >= 0, "collision"].isna()).all()
    problems = json.loads((out / "manifest.json").read_text())["body_problems"]
    assert {p["subtask"] for p in problems if p["problem"] == "collided"} == set(through["subtask"])
    warnings = [line for line in printed.splitlines() if line.startswith("warning: ")]
    assert warnings == [f"warning: subtask {p['subtask']} {p['problem']}: {p['detail']}" for p in problems]
    # Its pictures, from the folder alone: two rows of views, the frames titled with the dance's steps.
    assert main(["filmstrip", str(out), "--out", str(tmp_path / "strip.png")]) == 0
    import matplotlib.image

    from adonis_drake.reporting.filmstrip import (
        FRAMES_PER_LINE,
        GAP_PX,
        HEADER_PX,
        PICTURE_PX,
        TITLE_BAND_PX,
        VIEW_BAND_PX,
        VIEWS_DEG,
    )

    image = matplotlib.image.imread(tmp_path / "strip.png")
    line_px = TITLE_BAND_PX + len(VIEWS_DEG) * (PICTURE_PX[1] + GAP_PX)
    assert image.shape[1] == VIEW_BAND_PX + FRAMES_PER_LINE * (PICTURE_PX[0] + GAP_PX)
    assert (image.shape[0] - HEADER_PX) % line_px == 0 and (image.shape[0] - HEADER_PX) // line_px >= 2  # 24+ frames
