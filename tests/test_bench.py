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
