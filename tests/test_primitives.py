"""Dances written in motor primitives (tasks/primitives.py): the Macarena in primitives is the same
dance as in subtasks, and bad primitives are refused naming the file, the field and its line before
anything is built."""

import dataclasses

import pytest

from adonis_drake.model import REPO_ROOT, make_adonis_diagram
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
    """Step by step the same ids, wording, hands, durations and goals: both controllers' plans,
    and so every figure of the standard runs (their golden tables), are unchanged."""
    primitives, subtasks = load_task(IK_DANCE, limits_deg=limits), load_task(SUBTASK_FORM, limits_deg=limits)
    assert len(primitives.subtasks) == 12
    assert [dataclasses.asdict(s) for s in primitives.subtasks] == [dataclasses.asdict(s) for s in subtasks.subtasks]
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
     "one of the tags !Reach, !Posture, !Oscillate, !Together, !WinnerTakeAll"),
    ("  - id: 2\n    duration_s: 6.0\n" + OSCILLATE.format(a=8, f=0.0), "steps[1].do.frequency_hz (line 11)",
     "expected a frequency in (0, 1] Hz"),
    ("  - id: 2\n    duration_s: 6.0\n" + OSCILLATE.format(a=8, f=3.0), "steps[1].do.frequency_hz (line 11)",
     "natural frequency is 2.3 Hz"),
    ("  - id: 2\n    duration_s: 6.0\n" + OSCILLATE.format(a=80, f=0.5),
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


def test_a_valid_co_activation_is_refused_until_a_controller_realises_it_before_anything_runs(tmp_path):
    """Hip circles co-active with both hands held on the hips: validated, then refused naming the
    step (no controller realises Oscillate or Together yet), from the scenario, before any plan."""
    path = _dance(tmp_path, "  - id: 2\n    duration_s: 6.0\n    do: !Together\n      parts:\n"
                            "        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}\n"
                            "        - !Oscillate\n"
                            "          amplitudes_deg: {waist_lateral_bend: 6, waist_flexion: 6}\n"
                            "          phases_deg: {waist_flexion: 90}\n          frequency_hz: 0.5\n"
                            "          cycles: 3\n")
    scenario = tmp_path / "s.yaml"
    scenario.write_text(f"dance_path: {path}\ncontroller: !JointTorqueConfig {{}}\n")
    with pytest.raises(TaskError, match="no controller realises it yet") as info:
        validate_scenario(load_scenario(scenario), scenario)
    assert str(path) in str(info.value) and info.value.field.startswith("steps[1].do (line 8)")
