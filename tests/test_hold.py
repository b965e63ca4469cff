"""The neutral hold run: gravity-compensated PD keeps the posture and writes its run folder."""

import numpy as np
import pandas as pd

from adonis_drake.app.cli import main
from adonis_drake.model import positions_from_mapping
from adonis_drake.sim.diagrams import make_hold_diagram
from adonis_drake.sim.simulate import run


def test_hold_command_writes_run_folder(tmp_path):
    out = tmp_path / "hold"
    assert main(["hold", "--out", str(out), "--duration", "0.5"]) == 0
    log = pd.read_parquet(out / "log.parquet")
    assert len(log) == 501 and log["time_s"].iloc[-1] == 0.5
    assert {"q_right_elbow_flexion", "v_left_wrist_flexion", "right_palm_z"} <= set(log.columns)
    html = (out / "playback_hold.html").read_text()
    assert len(html) > 100_000 and "<html" in html.lower()
    assert "real-time factor" in (out / "summary.txt").read_text()


def test_gravity_compensated_pd_holds_a_raised_arm():
    # Without gravity compensation the PD alone would sag by m g l / kp ~ 11 N m / 150 ~ 4 deg.
    q_hold = positions_from_mapping({"right_shoulder_flexion": 90.0, "left_elbow_flexion": 90.0}, degrees=True)
    log = run(make_hold_diagram(duration_s=1.0, q_hold=q_hold), q0=q_hold, progress=False)
    assert np.max(np.abs(log.q[-1] - q_hold)) < np.radians(0.05)
