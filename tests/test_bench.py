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
