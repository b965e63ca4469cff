"""Dances written in motor primitives (tasks/primitives.py): the Macarena in primitives is the same
dance as in subtasks (plus its ending), the combinators compile to what their semantics say
(checked against independent arithmetic), and bad primitives are refused naming the file, the
field and its line before anything is built."""

import dataclasses
import math

import numpy as np
import pytest

from adonis_drake.model import JOINT_NAMES, REPO_ROOT, make_adonis_diagram
from adonis_drake.sim.scenario import load_scenario, validate_scenario
from adonis_drake.tasks import TaskError, load_task, model_limits_deg

IK_DANCE = REPO_ROOT / "tasks" / "macarena_ik.yaml"
# The standard dance as it was written in subtasks before it was rewritten in primitives (reviewed).
SUBTASK_FORM = REPO_ROOT / "tests" / "golden" / "macarena_ik_subtasks.yaml"


@pytest.fixture(scope="module")
def limits():
    _, adonis = make_adonis_diagram()
    return model_limits_deg(adonis)


def test_the_macarena_in_primitives_is_the_same_dance_as_in_subtasks(limits):
    """Step by step, 1-12, the same ids, wording, hands, durations and goals: both controllers'
    plans, and so every figure of the standard runs (their golden tables), are unchanged; 13-14 are
    the ending the subtask form did not have."""
    primitives, subtasks = load_task(IK_DANCE, limits_deg=limits), load_task(SUBTASK_FORM, limits_deg=limits)
    assert len(primitives.subtasks) == 14 and len(subtasks.subtasks) == 12
    assert ([dataclasses.asdict(s) for s in primitives.subtasks[:12]]
            == [dataclasses.asdict(s) for s in subtasks.subtasks])
    assert primitives.name == subtasks.name


def _dance(tmp_path, step: str):
    path = tmp_path / "dance.yaml"
    path.write_text("name: test\nsteps:\n"
                    "  - id: 1\n    duration_s: 0.7\n"
                    "    do: !Reach {hand: right, landmark: right_hip, offset_T_m: [0.0, -0.02, 0.0]}\n"
                    + step)
    return path


OSCILLATE = ("    do: !Oscillate\n      amplitudes_deg: {{waist_lateral_bend: {a}, waist_flexion: 8}}\n"
             "      phases_deg: {{waist_flexion: 90}}\n      frequency_hz: {f}\n      cycles: 3\n")


@pytest.mark.parametrize("step,field,expect", [
    ("  - id: 2\n    duration_s: 1.0\n    do: !Wave {hand: right}\n", "steps[1].do (line 8)",
     "one of the tags !Reach, !Posture, !Oscillate, !LookAt, !Together, !WinnerTakeAll"),
    # The head's gaze: a part of a !Together, at a palm or a landmark, one at a time.
    ("  - id: 2\n    duration_s: 1.0\n    do: !LookAt {at: right_palm}\n", "steps[1].do (line 8)",
     "a !LookAt turns the head while the hands move or hold: put it among the parts of a !Together with a "
     "!Reach, !Posture or !Oscillate"),
    ("  - id: 2\n    duration_s: 1.0\n    do: !Together\n      parts:\n"
     "        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}\n"
     "        - !LookAt {at: left_knee}\n", "steps[1].do.parts[1].at (line 11)",
     "unknown gaze target 'left_knee'; expected one of ['right_palm', 'left_palm', 'left_shoulder_top'"),
    ("  - id: 2\n    duration_s: 1.0\n    do: !Together\n      parts:\n"
     "        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}\n"
     "        - !LookAt {at: left_palm}\n        - !LookAt {at: right_palm}\n", "steps[1].do.parts",
     "expected at most one !LookAt among the parts (the head looks at one thing)"),
    ("  - id: 2\n    duration_s: 1.0\n    do: !Together\n      parts:\n"
     "        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}\n"
     "        - !LookAt {at: sternum, offset_T_m: [1.0, 0.0]}\n", "steps[1].do.parts[1].offset_T_m (line 11)",
     "expected 3 finite numbers (m, torso frame), got [1.0, 0.0]"),
    ("  - id: 2\n    duration_s: 6.0\n" + OSCILLATE.format(a=8, f=0.0), "steps[1].do.frequency_hz (line 11)",
     "expected a frequency > 0 Hz, got 0.0"),
    # A centre named: checked when the dance is loaded (one not named is checked by the planner).
    ("  - id: 2\n    duration_s: 6.0\n" + OSCILLATE.format(a=80, f=0.5)
     + "      centers_deg: {waist_lateral_bend: 0}\n",
     "steps[1].do.amplitudes_deg.waist_lateral_bend", "leaves the joint's limits"),
    ("  - id: 2\n    duration_s: 1.0\n    do: !Together\n      parts:\n"
     "        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}\n"
     "        - !Reach {hand: left, landmark: head_back, offset_T_m: [-0.01, 0.03, 0.05]}\n",
     "steps[1].do.weights", "two parts drive the left hand: give weights"),
    ("  - id: 2\n    duration_s: 1.0\n    do: !WinnerTakeAll\n      parts:\n"
     "        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}\n"
     "        - !Reach {hand: left, landmark: head_back, offset_T_m: [-0.01, 0.03, 0.05]}\n"
     "      weights: [1.0]\n", "steps[1].do.weights (line 12)", "one finite weight >= 0 per part"),
    ("  - id: 2\n    duration_s: 1.0\n    do: !Reach {hand: middle, landmark: left_hip}\n",
     "steps[1].do.hand (line 8)", "unknown hand 'middle'"),
    ("  - id: 2\n    duration_s: 1.0\n    do: !Reach {hand: left, landmark: left_knee}\n",
     "steps[1].do.landmark (line 8)", "unknown landmark 'left_knee'"),
    ("  - id: 2\n    duration_s: 1.0\n    move_on: whenever\n    do: !Reach {hand: left, landmark: left_hip}\n",
     "steps[1].move_on (line 8)", "expected one of ['time', 'goal']"),
])
def test_a_bad_primitive_names_the_file_the_field_and_its_line(tmp_path, limits, step, field, expect):
    path = _dance(tmp_path, step)
    with pytest.raises(TaskError, match=expect.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")) as info:
        load_task(path, limits_deg=limits)
    assert str(path) in str(info.value) and info.value.field.startswith(field), info.value.field


def test_the_whole_macarena_ends_with_hip_circles_and_a_clap(limits):
    """13: an oscillation of the waist's lateral bend and flexion in quadrature, three cycles, with
    both hands held on the hips; 14: both hands to the front of the chest at once."""
    task = load_task(IK_DANCE, limits_deg=limits)
    circles, clap = task.subtask(13), task.subtask(14)
    osc = circles.oscillation
    assert set(osc.amplitudes_deg) == {"waist_lateral_bend", "waist_flexion"} and osc.cycles == 3
    assert osc.phases_deg.get("waist_flexion", 0) - osc.phases_deg.get("waist_lateral_bend", 0) == 90
    assert [(h, g.landmark) for h, g in circles.hand_goals()] == [("right", "right_hip"), ("left", "left_hip")]
    assert [(h, g.landmark) for h, g in clap.hand_goals()] == [("right", "sternum"), ("left", "sternum")]
    assert clap.oscillation is None and math.isclose(circles.duration_s, osc.cycles / osc.frequency_hz)


def _compiled(tmp_path, limits, do: str):
    return load_task(_dance(tmp_path, "  - id: 2\n    duration_s: 1.0\n    do: " + do), limits_deg=limits).subtask(2)


@pytest.mark.oracle
def test_a_superposition_on_one_hand_is_the_weighted_mean_of_its_targets(tmp_path, limits):
    """Two weighted reaches of one hand to one landmark: the compiled target is sum(w o) / sum(w),
    computed here by hand; the other hand is not driven."""
    sub = _compiled(tmp_path, limits, "!Together\n      parts:\n"
                    "        - !Reach {hand: left, landmark: left_ribs, offset_T_m: [0.10, 0.0, 0.0]}\n"
                    "        - !Reach {hand: left, landmark: left_ribs, offset_T_m: [0.02, 0.04, -0.06]}\n"
                    "      weights: [1.0, 3.0]\n")
    want = [(1.0 * 0.10 + 3.0 * 0.02) / 4, (3.0 * 0.04) / 4, (3.0 * -0.06) / 4]
    assert sub.hand == "left" and sub.other_goal is None and sub.goal.landmark == "left_ribs"
    np.testing.assert_allclose(sub.goal.offset_T_m, want, atol=1e-12)


@pytest.mark.oracle
def test_the_superposed_field_is_the_weighted_sum_of_its_parts_fields():
    """Why the weighted mean: near their EPs two convergent fields of one stiffness (the field law's
    hold basis, F = c (k (ep - p) - v)) add up, with weights, to the field of the weighted-mean EP
    times the total weight; checked at random states against the law itself."""
    from adonis_drake.controllers.force_field.law import BellLaw, basis_force
    from adonis_drake.tasks.primitives import superpose

    law = BellLaw(gain=40.0, reach_time_s=1.0, bell_floor=0.18, final_gain_per_s=12.0)
    rng = np.random.default_rng(3)
    for _ in range(5):
        eps, w = rng.normal(0, 0.2, (3, 3)), rng.uniform(0.1, 2.0, 3)
        p, v = rng.normal(0, 0.2, 3), rng.normal(0, 0.3, 3)
        parts = sum(wi * basis_force(p, v, ep, 0.0, law) for wi, ep in zip(w, eps, strict=True))
        np.testing.assert_allclose(w.sum() * basis_force(p, v, superpose(list(eps), list(w)), 0.0, law), parts,
                                   rtol=1e-12, atol=1e-12)


@pytest.mark.oracle
def test_winner_take_all_compiles_the_heavier_part_alone_and_weights_scale_an_oscillation(tmp_path, limits):
    sub = _compiled(tmp_path, limits, "!WinnerTakeAll\n      parts:\n"
                    "        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}\n"
                    "        - !Reach {hand: left, landmark: head_back, offset_T_m: [-0.01, 0.03, 0.05]}\n"
                    "      weights: [0.4, 0.6]\n")
    assert sub.goal.landmark == "head_back" and sub.other_goal is None
    from adonis_drake.tasks.primitives import winner

    assert winner(["a", "b", "c"], [0.2, 0.9, 0.9]) == "b"  # the first of equal weights
    path = _dance(tmp_path, "  - id: 2\n    duration_s: 6.0\n    do: !Together\n      parts:\n"
                  "        - !Oscillate {amplitudes_deg: {waist_lateral_bend: 8}, frequency_hz: 0.5, cycles: 3}\n"
                  "        - !Reach {hand: right, landmark: right_hip, offset_T_m: [0.0, -0.02, 0.0]}\n"
                  "      weights: [0.5, 1.0]\n")
    held = load_task(path, limits_deg=limits).subtask(2)
    assert held.oscillation.amplitudes_deg == {"waist_lateral_bend": 4.0} and held.goal.landmark == "right_hip"


@pytest.mark.oracle
def test_an_oscillation_ramps_in_and_out_smoothly_and_runs_at_full_amplitude_between():
    """angles_rad against the formula: centre + A sin(2 pi f t + phase) between the ramps; at both
    ends the angle is where it starts (resp. the centre) with zero velocity and acceleration
    (finite differences)."""
    from adonis_drake.tasks.schema import Oscillate

    osc = Oscillate(amplitudes_deg={"waist_flexion": 8.0}, frequency_hz=0.5, cycles=3,
                    phases_deg={"waist_flexion": 90.0}, centers_deg={"waist_flexion": 2.0})
    start = {"waist_flexion": math.radians(-3.0)}
    for t in (1.2, 2.5, 4.0):  # the ramps are the first and last second
        want = math.radians(2.0) + math.radians(8.0) * math.sin(2 * math.pi * 0.5 * t + math.pi / 2)
        assert math.isclose(osc.angles_rad(t, start)["waist_flexion"], want, abs_tol=1e-12)
    h = 1e-4
    for t0, value in ((0.0, -3.0), (6.0, 2.0)):
        x = [osc.angles_rad(t0 + k * h, start)["waist_flexion"] for k in (-1, 0, 1)]
        assert math.isclose(x[1], math.radians(value), abs_tol=1e-12)
        assert abs(x[2] - x[0]) / (2 * h) < 1e-6 and abs(x[2] - 2 * x[1] + x[0]) / h**2 < 1e-3


@pytest.mark.parametrize("do,field,expect", [
    ("!Together\n      parts:\n"
     "        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}\n"
     "        - !Reach {hand: left, landmark: head_back, offset_T_m: [-0.01, 0.03, 0.05]}\n"
     "      weights: [1.0, 1.0]\n", "steps[1].do.parts", "superpose only as !Reach parts to one landmark"),
    ("!Oscillate {amplitudes_deg: {waist_flexion: 5}, frequency_hz: 0.5, cycles: 3}\n",
     "steps[1].duration_s", "lasts its cycles / frequency_hz = 6 s"),
    ("!Oscillate {amplitudes_deg: {waist_flexion: 5}, frequency_hz: 1.0, cycles: 1, ramp_cycles: 0}\n",
     "steps[1].do.ramp_cycles", "smooth onset and offset"),
    ("!Together\n      parts:\n"
     "        - !Oscillate {amplitudes_deg: {waist_flexion: 5}, frequency_hz: 1.0, cycles: 1}\n"
     "        - !Oscillate {amplitudes_deg: {neck_flexion: 5}, frequency_hz: 1.0, cycles: 1}\n",
     "steps[1].do.parts", "at most one !Oscillate"),
    ("!Reach {hand: left, landmark: sternum, offset_T_m: [0.3, 0.0, 0.0], palm_normal_T: [0, 0, 0]}\n",
     "steps[1].do.palm_normal_T", "non-zero torso-frame vector"),
])
def test_a_bad_combination_names_the_file_and_the_field(tmp_path, limits, do, field, expect):
    path = _dance(tmp_path, "  - id: 2\n    duration_s: 1.0\n    do: " + do)
    with pytest.raises(TaskError, match=expect.replace("(", r"\(").replace(")", r"\)").replace("!", "!")) as info:
        load_task(path, limits_deg=limits)
    assert str(path) in str(info.value) and info.value.field.startswith(field), info.value.field


def test_an_oscillation_that_moves_a_hand_off_its_goal_is_refused_before_anything_runs(tmp_path):
    """A held reach in an oscillating step must already be reached: refused at plan time, naming
    the step, before any simulation."""
    path = _dance(tmp_path, "  - id: 2\n    duration_s: 6.0\n    do: !Together\n      parts:\n"
                            "        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}\n"
                            "        - !Oscillate\n"
                            "          amplitudes_deg: {waist_lateral_bend: 6, waist_flexion: 6}\n"
                            "          phases_deg: {waist_flexion: 90}\n          frequency_hz: 0.5\n"
                            "          cycles: 3\n")
    scenario = tmp_path / "s.yaml"
    scenario.write_text(f"dance_path: {path}\ncontroller: !JointTorqueConfig {{postures_path: '', "
                        "time_scaling: minimum_jerk}\n")
    with pytest.raises(TaskError, match="an oscillation keeps the hands where they are") as info:
        validate_scenario(load_scenario(scenario), scenario)
    assert str(path) in str(info.value) and info.value.field.startswith("steps[1].do"), info.value.field


@pytest.mark.parametrize("step,message", [
    # A joint misspelled in amplitudes_deg is named there, not where centers_deg spells it right.
    ("  - id: 2\n    duration_s: 6.0\n    do: !Oscillate\n      amplitudes_deg: {waist_lateral_bnd: 8}\n"
     "      centers_deg: {waist_lateral_bend: 2}\n      frequency_hz: 0.5\n      cycles: 3\n",
     "steps[1].do.amplitudes_deg.waist_lateral_bnd (line 9): unknown joint; valid joints are ['waist_flexion', "),
    # The tag's example is how the tag is written where it stands.
    ("  - id: 2\n    duration_s: 1.0\n    do: !Wave {hand: right}\n",
     "steps[1].do (line 8): expected one of the tags !Reach, !Posture, !Oscillate, !LookAt, !Together, "
     "!WinnerTakeAll "
     "before the mapping (e.g. do: !Reach), got '!Wave'"),
    ("  - id: 2\n    duration_s: 1.0\n    do: !Together\n      parts:\n        - !Wave {hand: right}\n",
     "steps[1].do.parts[0] (line 10): expected one of the tags !Reach, !Posture, !Oscillate, !LookAt before the "
     "mapping "
     "(e.g. - !Reach), got '!Wave'"),
    # An unquoted comma in a flow-style description splits it: the key it left gets a hint.
    ("  - {id: 2, description: Wave the hand, then rest, duration_s: 1.0,\n"
     "     do: !Reach {hand: left, landmark: left_hip}}\n",
     "steps[1].then rest (line 6): unknown key; Step has ['description', 'do', 'duration_s', 'id', 'move_on', "
     "'timeout_s']; if it is the rest of a description with a comma in it, quote the description "
     "(description: \"..., ...\")"),
])
def test_a_new_users_mistakes_get_messages_that_say_what_to_do(tmp_path, limits, step, message):
    path = _dance(tmp_path, step)
    with pytest.raises(TaskError) as info:
        load_task(path, limits_deg=limits)
    assert str(info.value).startswith(f"{path}: {message}"), str(info.value)


@pytest.mark.oracle
def test_an_oscillation_without_a_centre_is_about_where_its_step_begins():
    """No centers_deg: each joint oscillates about the angle it had when the step began (a raised
    arm waves where it is), start + A sin(2 pi f t) at full amplitude, back at the start at the end."""
    from adonis_drake.tasks.schema import Oscillate

    osc = Oscillate(amplitudes_deg={"right_elbow_flexion": 20.0}, frequency_hz=1.0, cycles=3)
    start = {"right_elbow_flexion": math.radians(95.0)}
    for t in (0.75, 1.5, 2.2):  # the ramps are the first and last half second
        want = math.radians(95.0) + math.radians(20.0) * math.sin(2 * math.pi * t)
        assert math.isclose(osc.angles_rad(t, start)["right_elbow_flexion"], want, abs_tol=1e-12)
    assert math.isclose(osc.angles_rad(3.0, start)["right_elbow_flexion"], math.radians(95.0), abs_tol=1e-12)


RAISED = ("  - id: 2\n    duration_s: 1.5\n    do: !Reach {hand: right, landmark: right_shoulder_top, "
          "offset_T_m: [0.03, 0.0, 0.50], palm_normal_T: [1, 0, 0]}\n")


def test_a_wave_of_the_raised_arm_while_the_other_hand_holds_is_that_arms_row(tmp_path, limits):
    """A step that waves the right arm while the left hand holds a goal: its moving hand is the
    waving one (its row in subtasks.csv), the holding hand the other; the wave's goal is the
    posture it begins in (no joint named)."""
    wave = ("  - id: 3\n    duration_s: 3.0\n    do: !Together\n      parts:\n"
            "        - !Oscillate {amplitudes_deg: {right_wrist_deviation: 15}, frequency_hz: 1.0, cycles: 3}\n"
            "        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}\n")
    task = load_task(_dance(tmp_path, RAISED + wave), limits_deg=limits)
    step = task.subtasks[2]
    assert (step.hand, step.other_hand) == ("right", "left")
    assert step.goal.kind == "joint_posture" and step.goal.joints_deg == {} and step.other_goal.landmark == "left_hip"


@pytest.mark.slow
def test_a_raised_arm_waves_about_where_it_is_and_too_wide_a_wave_is_refused_with_the_numbers(tmp_path, limits):
    """Planned: the elbow's wave is about its angle at the end of the raise (the plan's samples
    average to it over whole cycles); a wave that would leave the elbow's limits from there is
    refused before anything runs, naming the step, the joint, the angle it starts from and the
    limits."""
    from adonis_drake.controllers.plan import shared_postures

    wave = ("  - id: 3\n    duration_s: 3.0\n    do: !Oscillate {amplitudes_deg: {right_elbow_flexion: %g}, "
            "frequency_hz: 1.0, cycles: 3}\n")
    path = _dance(tmp_path, RAISED + wave % 20)
    task = load_task(path)
    plan = shared_postures(task, path)
    key = plan.key_posture(3)
    elbow = JOINT_NAMES.index("right_elbow_flexion")
    raised = plan.goal_posture(2)[elbow]
    samples = np.array([np.radians(v.joints_deg["right_elbow_flexion"]) for v in key.vias])
    assert abs(np.degrees(samples).max() - np.degrees(samples).min()) > 30  # it waves
    assert abs(np.degrees(samples.mean() - raised)) < 1.5, (np.degrees(samples.mean()), np.degrees(raised))
    (tmp_path / "wide").mkdir()
    wide = _dance(tmp_path / "wide", RAISED + wave % 80)
    with pytest.raises(TaskError) as info:
        shared_postures(load_task(wide), wide)
    lo, hi = limits["right_elbow_flexion"]
    assert str(info.value) == (f"{wide}: steps[2].do (step id 3, line 9): amplitudes_deg.right_elbow_flexion: it "
                               f"oscillates about {np.degrees(raised):.1f} deg (where the step begins) +- 80 deg, "
                               f"which leaves its limits [{lo:g}, {hi:g}] deg: reduce the amplitude or name a centre "
                               "(centers_deg)")


def _wave(tmp_path, joint: str, hz: float):
    cycles = 3
    path = tmp_path / "wave.yaml"
    path.write_text("name: wave\nsteps:\n"
                    f"  - {{id: 1, duration_s: {cycles / hz!r}, do: !Oscillate {{amplitudes_deg: {{{joint}: 5}}, "
                    f"frequency_hz: {hz!r}, cycles: {cycles}}}}}\n")
    return path


@pytest.mark.parametrize("scenario,joint,hz,expect", [
    # The waist: kp 800 N m/rad on the trunk's ~3.7 kg m^2 is sqrt(800 / 3.7) / 2 pi = 2.3 Hz.
    ("macarena_joint_torque", "waist_lateral_bend", 1.5,
     r"frequency_hz: 1.5 Hz is faster than waist_lateral_bend follows under the joint-torque controller \(at "
     r"most 1.0\d Hz\): its servo \(kp 800 N m/rad\) has a natural frequency of 2.[2-4]\d Hz, and a PD follows "
     r"a sinusoid only well below it \(1/2.3 of it\)"),
    ("macarena_joint_torque", "right_wrist_deviation", 3.0, None),  # the hand is light: its servo follows
    # The force field leaves the shoulders without a servo: its tracking fields, k = 12 /s, move them.
    ("macarena_force_field", "right_shoulder_flexion", 1.0,
     r"frequency_hz: 1 Hz is faster than right_shoulder_flexion follows under the force-field controller "
     r"\(at most 0.83 Hz\): it has no servo under this controller, and what moves it follows the plan up to "
     r"1.91 Hz \(1/2.3 of that\)"),
])
def test_an_oscillation_may_be_as_fast_as_the_joints_it_moves_can_follow(tmp_path, scenario, joint, hz, expect):
    """The cap comes from the joints that oscillate under the scenario's controller, checked before
    anything is planned: a wrist wave may be faster than the waist's circles."""
    path = _wave(tmp_path, joint, hz)
    run = dataclasses.replace(load_scenario(REPO_ROOT / "scenarios" / f"{scenario}.yaml"), dance_path=str(path))
    if expect is None:
        validate_scenario(run)
        return
    with pytest.raises(TaskError, match=expect) as info:
        validate_scenario(run)
    assert info.value.path == str(path) and info.value.field.startswith("steps[0].do (step id 1, line 3)")
