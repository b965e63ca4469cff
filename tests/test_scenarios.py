"""Scenario files and the controller registry: defaults, overrides, and bad settings named with
file, field and line before anything is built."""

import pytest

from adonis_drake.app.cli import main
from adonis_drake.controllers.force_field import ForceFieldConfig
from adonis_drake.controllers.joint_torque import JointTorqueConfig
from adonis_drake.controllers.registry import CONTROLLERS, controller
from adonis_drake.model import REPO_ROOT
from adonis_drake.sim.scenario import default_scenario_path, load_scenario, validate_scenario, with_overrides
from adonis_drake.tasks import TaskError


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_each_registered_controller_has_a_default_scenario_that_loads_and_validates(name):
    path = default_scenario_path(name)
    scenario = load_scenario(path)
    assert scenario.entry is controller(name)
    assert scenario.dance_path == str((REPO_ROOT / "tasks" / "macarena_ik.yaml").resolve())  # relative to the file
    assert len(validate_scenario(scenario, path).subtasks) == 14


def test_the_scenario_sets_controller_fields_and_the_rest_keep_their_defaults(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(f"dance_path: {REPO_ROOT / 'tasks' / 'macarena.yaml'}\n"
                    "controller: !ForceFieldConfig\n  field_gain_N_s_m: 55.0\n  combination: winner_take_all\n")
    scenario = load_scenario(path)
    assert isinstance(scenario.controller, ForceFieldConfig)
    assert scenario.controller.field_gain_N_s_m == 55.0 and scenario.controller.combination == "winner_take_all"
    assert scenario.controller.reach_time_s == ForceFieldConfig().reach_time_s
    assert scenario.plant.time_step_s == 1e-3


def test_the_controller_override_swaps_in_that_controllers_defaults():
    scenario = load_scenario(default_scenario_path("force-field"))
    assert isinstance(with_overrides(scenario, controller_name="joint-torque").controller, JointTorqueConfig)
    assert with_overrides(scenario, controller_name="force-field") is scenario


@pytest.mark.parametrize("body,field,expect", [
    ("controller: !ForceFieldConfig\n  reach_time_s: -1.0\n", "controller.reach_time_s (line 3)", "> 0"),
    ("controller: !ForceFieldConfig\n  field_rate_hz: 300.0\n", "controller.field_rate_hz (line 3)", "whole number"),
    ("controller: !ForceFieldConfig\n  turn_gain_N_m_s_rad: -0.1\n", "controller.turn_gain_N_m_s_rad (line 3)", "> 0"),
    ("controller: !ForceFieldConfig\n  turn_gain_N_m_s_rad: .nan\n", "controller.turn_gain_N_m_s_rad (line 3)", "> 0"),
    ("controller: !ForceFieldConfig\n  turn_reach_time_s: 0.0\n", "controller.turn_reach_time_s (line 3)", "> 0"),
    ("controller: !JointTorqueConfig\n  gravity_compensation: psychic\n",
     "controller.gravity_compensation (line 3)", "unknown mode"),
    ("controller: !JointTorqueConfig\n  time_scaling: brisk\n", "controller.time_scaling (line 3)",
     "unknown time scaling"),
    ("controller: !JointTorqueConfig\n  gravity_compensation: planned_dynamics\n  time_scaling: spline\n",
     "controller.time_scaling (line 4)", "needs time_scaling: minimum_jerk"),
    ("controller: !JointTorqueConfig\n  postures_path: ''\n  time_scaling: spline\n",
     "controller.time_scaling (line 4)", "expected time_scaling: minimum_jerk"),
    ("controller: !JointTorqueConfig\n  gains:\n    kp: {right_wrist_pronation: 1.0e6}\n",
     "controller.gains.kp (line 4)", "stability bound"),
    ("plant:\n  time_step_s: 0.5\n", "plant.time_step_s (line 3)", "discrete step"),
])
def test_a_bad_setting_names_the_file_the_field_and_its_line(tmp_path, body, field, expect):
    path = tmp_path / "bad.yaml"
    path.write_text("# a scenario\n" + body)
    with pytest.raises(TaskError, match=expect) as info:
        validate_scenario(load_scenario(path), path)
    assert str(path) in str(info.value) and info.value.field == field


@pytest.mark.parametrize("body,expect", [
    ("controller: !NoSuchConfig {}\n", "expected one of the tags !JointTorqueConfig, !ForceFieldConfig"),
    ("controller: !ForceFieldConfig\n  field_gian_N_s_m: 1.0\n", "unknown"),
    ("dancer: x\n", "unknown"),
])
def test_an_unknown_controller_or_key_is_refused_by_the_loader(tmp_path, body, expect):
    path = tmp_path / "bad.yaml"
    path.write_text(body)
    with pytest.raises(TaskError, match=expect) as info:
        load_scenario(path)
    assert str(path) in str(info.value)


def test_the_cli_runs_a_scenario_and_refuses_a_bad_one_with_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller: !ForceFieldConfig\n  timeout_s: .nan\n")
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "controller.timeout_s (line 2)" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    assert main(["run", "--out", str(tmp_path / "none")]) == 2  # neither a scenario nor --controller


@pytest.mark.parametrize("elbow,expect", [("[0.1, 0.2]", "expected 3 finite numbers"),
                                          ("[0.1, .nan, 0.2]", "expected 3 finite numbers")])
def test_a_bad_elbow_point_in_a_control_point_file_names_the_file_and_the_field(tmp_path, elbow, expect):
    """A control point's elbow EP must be 3 finite numbers (or absent): refused before anything runs."""
    text = (REPO_ROOT / "tasks" / "macarena_force_field.yaml").read_text()
    first = text.index("kind: torso")  # the first hand-placed point: give it a bad elbow EP
    bad = tmp_path / "points.yaml"
    bad.write_text(text[:first] + f"elbow_p_T_m: {elbow}, " + text[first:])
    scenario = tmp_path / "s.yaml"
    scenario.write_text(f"controller: !ForceFieldConfig\n  control_points_path: {bad}\n")
    with pytest.raises(TaskError, match=expect) as info:
        validate_scenario(load_scenario(scenario), scenario)
    assert str(bad) in str(info.value) and "elbow_p_T_m" in str(info.value)
