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


def test_a_stiff_damper_is_stable_where_explicit_velocity_feedback_was_not():
    """kd = 5 N m s/rad on a wrist is 30 times its default: as explicit feedback at 1 ms it is
    unstable (dt * kd / I, with the hand's ~1.5e-3 kg m^2 about the forearm, is ~3 > 2: each step
    overshoots and the joint speed grows); as the plant's joint damping, integrated implicitly, the
    wrist released 0.3 rad off its set-point creeps back without a swing. With the arm raised above
    the head."""
    from adonis_drake.controllers.servos import PdGains
    from adonis_drake.model import JOINT_NAMES

    q_hold = positions_from_mapping({"right_shoulder_flexion": 170.0, "right_elbow_flexion": 10.0}, degrees=True)
    wrist = JOINT_NAMES.index("right_wrist_pronation")
    q0 = q_hold.copy()
    q0[wrist] += 0.3
    gains = PdGains(kd={"right_wrist_pronation": 5.0})
    log = run(make_hold_diagram(duration_s=1.0, q_hold=q_hold, gains=gains), q0=q0, progress=False)
    offset = log.q[:, wrist] - q_hold[wrist]
    # Overdamped: the joint creeps at about kp e / kd, never faster (kp 10 N m/rad, e 0.3 rad, kd 5).
    kp = gains.vectors()[0][wrist]
    assert np.all(np.isfinite(log.v)) and np.max(np.abs(log.v[:, wrist])) < 1.05 * kp * 0.3 / 5.0
    assert np.all(np.diff(offset) <= 1e-9) and 0.0 <= offset[-1] < 0.3  # back toward the set-point, no overshoot


def test_a_playback_of_two_runs_carries_meshcats_script_once():
    """Runs side by side share one page: Meshcat's ~2.2 MB script once, ~1 kB a frame per run."""
    from adonis_drake.sim.playback import playback_html

    frame = run(make_hold_diagram(duration_s=0.5), progress=False).to_frame()
    one, two = playback_html({"first": frame}), playback_html({"first": frame, "second": frame})
    assert len(one) > 1_000_000 and len(one) < len(two) < 1.1 * len(one), (len(one), len(two))
