"""The benchmark's inputs: the repeated dance used for the growth figure is a valid, longer dance."""

from adonis_drake.bench import repeated_dance_files
from adonis_drake.plan import load_joint_torque_postures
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
    """Both simulators reach the dance's end (its duration, or the rounded stop time a feedback
    controller reports), whatever the chunk size."""
    import dataclasses

    from adonis_drake.bench import interleaved_walls
    from adonis_drake.diagrams import make_hold_diagram

    handles = make_hold_diagram(duration_s=0.25)
    dance_wall, plant_wall, simulated = interleaved_walls(handles, chunk_s=0.1)
    assert simulated == 0.25 and dance_wall > 0 and plant_wall > 0
    stopped = dataclasses.replace(make_hold_diagram(duration_s=1.0),
                                  stop_time=lambda context: 0.1234 if context.get_time() >= 0.1 else None)
    _, _, simulated = interleaved_walls(stopped, chunk_s=0.07)
    assert abs(simulated - 0.14) < 1e-12  # the stop (0.123 s) falls inside the second chunk, which ends at 0.14 s
    later = dataclasses.replace(make_hold_diagram(duration_s=1.0), stop_time=lambda context: 0.5004)
    _, _, simulated = interleaved_walls(later, chunk_s=0.07)
    assert abs(simulated - 0.5) < 1e-12  # rounded to the plant step, reached exactly
