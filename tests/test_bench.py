"""The benchmark's inputs: the repeated dance used for the growth figure is a valid, longer dance."""

import pytest

from adonis_drake.app.bench import repeated_dance_files
from adonis_drake.planning.key_postures import load_joint_torque_postures
from adonis_drake.tasks import load_task


def test_repeated_dance_is_the_macarena_n_times_with_renumbered_subtasks(tmp_path):
    once = load_task()
    task_path, postures_path = repeated_dance_files(3, tmp_path)
    thrice = load_task(task_path)
    n = len(once.subtasks)
    assert [s.id for s in thrice.subtasks] == list(range(1, 3 * n + 1))
    for r in range(3):
        for a, b in zip(once.subtasks, thrice.subtasks[r * n:(r + 1) * n], strict=True):
            assert (a.hand, a.duration_s, a.goal) == (b.hand, b.duration_s, b.goal)
    postures = load_joint_torque_postures(postures_path)
    assert postures.key_posture(3 * n).joints_deg == load_joint_torque_postures().key_posture(n).joints_deg


def test_interleaved_walls_runs_both_to_the_dance_end_and_honours_a_stop_time():
    """Both simulators reach the dance's end: its duration, or the stop time (rounded to the plant
    step) that a feedback-timed controller reports, whatever the chunk size."""
    import dataclasses

    from adonis_drake.app.bench import interleaved_walls, plant_alone_handles
    from adonis_drake.sim.diagrams import make_hold_diagram
    from adonis_drake.sim.scenario import Scenario

    reference = plant_alone_handles(Scenario())
    dance_wall, plant_wall, simulated = interleaved_walls(make_hold_diagram(duration_s=0.25), reference, chunk_s=0.1)
    assert simulated == pytest.approx(0.25, abs=1e-12) and dance_wall > 0 and plant_wall > 0
    stopped = dataclasses.replace(make_hold_diagram(duration_s=1.0),
                                  stop_time=lambda context: 0.1234 if context.get_time() >= 0.1 else None)
    _, _, simulated = interleaved_walls(stopped, plant_alone_handles(Scenario()), chunk_s=0.07)
    assert simulated == pytest.approx(0.123, abs=1e-12)  # the first step at or past 0.1234 - dt / 2


def test_the_table_has_every_standard_run_with_the_registrys_speed_targets():
    """No controller is named in the bench: its rows come from the standard runs, its targets and
    rates from the registry (the joint torque 0.8 of the plant alone's speed, the force field 0.33 at
    its field rate, in orientation mode 0.3, operational-space control 0.3 at its law's rate; the other
    variants are measured without a target)."""
    from adonis_drake.app.bench import format_table, standard_run_targets
    from adonis_drake.sim.scenario import run_stem, standard_runs

    runs = standard_run_targets()
    assert list(runs) == [run_stem(label) for label in standard_runs()]
    assert {stem: run["target"] for stem, run in runs.items()} == {
        "joint_torque": 0.8, "joint_torque_human": None, "joint_torque_optimised": None,
        "force_field": 0.33, "force_field_orientation": 0.3, "force_field_optimised": None,
        "operational_space": 0.3}
    figures = {"plant_only": 20.0, **{stem: 10.0 for stem in runs}}
    result = {**{f"{k}_rtf": v for k, v in figures.items()}, **{f"{k}_to_plant_rtf": 0.5 for k in runs},
              "spread": {f"{k}_rtf": {"min": v, "max": v} for k, v in figures.items()},
              "force_field_rate_hz": 200.0, "standard_runs": runs, "startup_s": 1.0, "growth_exponent": 1.0,
              "pool": {"jobs": 4}, "cores": 2, "pool_speedup": 1.8, "sweep_sims_per_min_1w": 5.0,
              "sweep_sims_per_min_2w": 9.0, "sweep_efficiency": 0.9}
    lines = format_table(result).splitlines()
    row = {line.split("  ")[0]: line for line in lines}
    assert row["force_field dance, real-time factor (at 200 Hz)"]
    assert row["force_field_orientation RTF / plant-alone RTF (interleaved)"].endswith(">= 0.3")
    assert row["joint_torque RTF / plant-alone RTF (interleaved)"].endswith(">= 0.8")
    assert row["joint_torque_optimised RTF / plant-alone RTF (interleaved)"].rstrip().endswith("0.50")


def test_the_table_has_the_touch_runs_with_self_contact_beside_the_standard_ones():
    from adonis_drake.app.bench import format_table, standard_run_targets, touch_runs

    touches = list(touch_runs())
    assert touches == ["touch_macarena_force_field", "touch_macarena_joint_torque", "touch_macarena_operational_space"]
    runs = standard_run_targets()
    stems = [*runs, *touches]
    result = {**{f"{k}_rtf": 10.0 for k in ["plant_only", *stems]}, **{f"{k}_to_plant_rtf": 0.5 for k in stems},
              "spread": {f"{k}_rtf": {"min": 10.0, "max": 10.0} for k in ["plant_only", *stems]},
              "standard_runs": runs, "touch_runs": touches, "startup_s": 1.0, "growth_exponent": 1.0,
              "pool": {"jobs": 4}, "cores": 2, "pool_speedup": 1.8, "sweep_sims_per_min_1w": 5.0,
              "sweep_sims_per_min_2w": 9.0, "sweep_efficiency": 0.9}
    row = {line.split("  ")[0]: line for line in format_table(result).splitlines()}
    assert row["touch_macarena_joint_torque dance, real-time factor (self-contact on)"]
    assert row["touch_macarena_force_field RTF / plant-alone RTF (both with self-contact)"].rstrip().endswith("0.50")
