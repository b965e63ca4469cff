"""Self-contact in the simulation, measured by the contact meter (`sim.contact`) and checked against
SceneGraph's signed distances, an independent route through the same shapes."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from adonis_drake.app.runs import run_scenario
from adonis_drake.controllers.plan import shared_postures
from adonis_drake.controllers.servos import PdGains, add_joint_pd
from adonis_drake.evaluation.contact import DEPTH_PREFIX, FORCE_PREFIX, MAX_PENETRATION_M
from adonis_drake.evaluation.goals import ClearanceMeter
from adonis_drake.evaluation.run_log import RunLog
from adonis_drake.model import JOINT_NAMES, NUM_DOF, add_adonis
from adonis_drake.sim.contact import add_contact_meter
from adonis_drake.sim.scenario import default_scenario_path, load_scenario
from adonis_drake.tasks import load_task

# How far into the pelvis the held posture puts the right hand (the servo presses it there).
PRESS_M = 0.004


@pytest.fixture(scope="module")
def pressed_hand():
    """The right hand held 4 mm into the pelvis by the joint PD for 2 s, with self-contact on:
    (times, the meter's readings, its pair names, the states)."""
    scenario = load_scenario(default_scenario_path("joint-torque"))
    task = load_task(scenario.dance_path)
    q_start = shared_postures(task).goal_posture(12)  # both hands 1 cm from the hips
    meter = ClearanceMeter()
    i = JOINT_NAMES.index("right_shoulder_abduction")
    lo, hi = -0.5, 0.0  # the adduction that puts the hand PRESS_M into the pelvis, by bisection
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        q = q_start.copy()
        q[i] += mid
        lo, hi = (mid, hi) if meter.clearance(q)[0] < -PRESS_M else (lo, mid)
    q_hold = q_start.copy()
    q_hold[i] += hi
    builder = DiagramBuilder()
    gains = PdGains()
    adonis = add_adonis(builder, self_contact=True, servo_damping=gains.vectors()[1])
    pd = add_joint_pd(builder, adonis, gains, name="hold_pd", gravity="measured")
    hold = builder.AddSystem(ConstantVectorSource(np.concatenate([q_hold, np.zeros(NUM_DOF)])))
    builder.Connect(hold.get_output_port(), pd.GetInputPort("desired_state"))
    builder.Connect(pd.GetOutputPort("actuation"), adonis.plant.get_actuation_input_port())
    port, columns = add_contact_meter(builder, adonis)
    contact_log = LogVectorOutput(port, builder, publish_period=adonis.plant.time_step())
    state_log = LogVectorOutput(adonis.plant.get_state_output_port(), builder, publish_period=adonis.plant.time_step())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    plant_context = adonis.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    adonis.plant.SetPositions(plant_context, q_start)
    simulator.AdvanceTo(2.0)
    readings = contact_log.FindLog(simulator.get_context())
    states = state_log.FindLog(simulator.get_context()).data().T
    return readings.sample_times(), readings.data().T, columns, states, meter


def test_a_pressed_hand_touches_steadily_on_the_pair_it_presses(pressed_hand):
    t, values, columns, _, _ = pressed_hand
    force = dict(zip(columns, values.T, strict=True))
    pair = next(c for c in columns if c.startswith(FORCE_PREFIX) and set(c[len(FORCE_PREFIX):].split(" vs "))
                == {"pelvis", "right_hand"})
    settled = t > 0.5
    f = force[pair][settled]
    # A light, steady touch: a few newtons, never lost, varying by less than a third of its mean.
    assert np.all(f > 0.0)
    assert 0.5 < f.mean() < 20.0
    assert f.std() < f.mean() / 3
    others = [c for c in columns if c.startswith(FORCE_PREFIX) and c != pair]
    assert max(force[c].max() for c in others) == 0.0
    depths = [c for c in columns if c.startswith(DEPTH_PREFIX)]
    assert max(force[c].max() for c in depths) <= MAX_PENETRATION_M


def test_the_meters_penetration_is_scenegraphs_signed_distance(pressed_hand):
    """The contact solver's point pair and SceneGraph's signed-distance query, at logged states."""
    t, values, columns, states, meter = pressed_hand
    depth = values[:, columns.index(next(c for c in columns if c.startswith(DEPTH_PREFIX)
                                         and set(c[len(DEPTH_PREFIX):].split(" vs ")) == {"pelvis", "right_hand"}))]
    pelvis_shapes = {"pelvis", "right_thigh", "left_thigh"}  # the pelvis body's collision shapes
    for k in (600, 1200, 1800):
        distance, pair = meter.clearance(states[k, :NUM_DOF])  # named by shape
        a, b = pair.split(" vs ")
        assert "right_hand" in (a, b) and ({a, b} - {"right_hand"}) <= pelvis_shapes
        np.testing.assert_allclose(depth[k], -distance, atol=1e-6)


def test_a_dance_with_self_contact_and_clearance_everywhere_touches_nothing(tmp_path):
    """The Macarena keeps 0.5 cm between all parts: with contact on, every pair's force is zero, and
    the tables say so; the log keeps the readings through a save and a reload."""
    scenario = load_scenario(default_scenario_path("joint-torque"))
    scenario = dataclasses.replace(scenario, plant=dataclasses.replace(scenario.plant, self_contact=True))
    result = run_scenario(scenario, out=tmp_path / "run")
    forces = [c for c in result.frame.columns if c.startswith(FORCE_PREFIX)]
    assert len(forces) >= 20  # every pair of bodies not joined by a joint
    assert float(result.frame[forces].to_numpy().max()) == 0.0
    assert result.subtasks["min_clearance_m"].min() > 0.0
    assert (result.subtasks["unasked_contact_N"] == 0.0).all()
    assert (result.subtasks["max_penetration_m"] == 0.0).all()
    import pandas as pd

    reloaded = RunLog.from_frame(pd.read_parquet(tmp_path / "run" / "log.parquet"))
    assert reloaded.extra_columns["contact"] == [c for c in result.frame.columns if c.startswith(("contact_",))]


def _timeline(subtasks: list[int], force_N: list[float]):
    """A hand-made log at 1 kHz: the active subtask per row, the right palm still, one pair's force."""
    import pandas as pd

    n = len(subtasks)
    frame = pd.DataFrame({"time_s": np.arange(n) * 1e-3, "subtask": subtasks,
                          **{f"right_palm_{a}": np.zeros(n) for a in "xyz"},
                          "right_palm_vx": np.full(n, 0.2), "right_palm_vy": np.zeros(n), "right_palm_vz": np.zeros(n),
                          f"{FORCE_PREFIX}pelvis vs right_hand": force_N,
                          f"{DEPTH_PREFIX}pelvis vs right_hand": np.zeros(n)})
    return frame


def test_a_touch_is_judged_over_its_hold_and_a_touch_left_at_once_over_its_last_tenth_of_a_second(tmp_path):
    """Hand-worked timelines: step 1 puts the right palm on the hip (rows 0-499), step 2 keeps it
    there (500-999) or, in the other dance, takes it elsewhere at once."""
    from adonis_drake.evaluation.contact import TOUCH_MIN_HOLD_S, asked_touches, read_touch

    on_hip = "!Reach {hand: right, landmark: right_hip, touch: pelvis}"
    kept = load_task_text(tmp_path / "kept.yaml", [on_hip, on_hip])
    # Touching from row 300 on, landing with 9 N: the hold of step 1 runs through step 2, which keeps
    # the hand there.
    frame = _timeline([1] * 500 + [2] * 500, [0.0] * 300 + [9.0] + [2.0] * 699)
    first, second = asked_touches(kept, frame)
    assert (first.step, first.hold) == ((0, 501), (501, 1000))  # the step's rows and the first after it
    assert second.hold == (500, 1000)  # a kept touch: over its own step
    reading = read_touch(frame, first)
    assert reading.made and reading.began_s == pytest.approx(0.3) and reading.mean_N == pytest.approx(2.0)
    assert reading.impact_N == 9.0 and reading.peak_N == 2.0  # the landing's, and the hold's
    assert reading.approach_m_s == pytest.approx(0.2)  # the palm's speed as the touch began
    assert reading.impulse_N_s == pytest.approx(2.0 * (1000 - 501 - 1) * 1e-3)
    left = load_task_text(tmp_path / "left.yaml", [on_hip, "!Reach {hand: right, landmark: sternum, "
                                                   "offset_T_m: [0.3, 0, 0]}"])
    frame = _timeline([1] * 500 + [2] * 500, [0.0] * 450 + [2.0] * 50 + [0.0] * 500)
    (touch,) = asked_touches(left, frame)
    # Left at once: judged over the last TOUCH_MIN_HOLD_S up to where the hand goes on (row 500).
    assert touch.hold == (round(501 - 1 - TOUCH_MIN_HOLD_S * 1000), 501)
    assert read_touch(frame, touch).held_fraction == pytest.approx(51 / 101, abs=0.02)


def load_task_text(path, reaches: list[str]):
    path.write_text("name: t\nsteps:\n" + "".join(f"  - {{id: {k + 1}, duration_s: 0.5, do: {r}}}\n"
                                                  for k, r in enumerate(reaches)))
    return load_task(path)
