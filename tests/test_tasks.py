"""The dance file: structure, and clear errors for bad input before any simulation."""

import pathlib

import pytest

from adonis_drake.model import make_adonis_diagram
from adonis_drake.tasks import DEFAULT_TASK_PATH, TaskError, load_task, model_limits_deg

PAPER_WORDING = {1: "right arm", 2: "left arm", 3: "right hand", 4: "left hand", 5: "left shoulder",
                 6: "right shoulder", 7: "back of the head", 8: "back of the head", 9: "left side of the ribs",
                 10: "right side of the ribs", 11: "right hip", 12: "left hip"}


@pytest.fixture(scope="module")
def limits():
    _, adonis = make_adonis_diagram()
    return model_limits_deg(adonis)


def test_macarena_has_the_papers_twelve_subtasks(limits):
    task = load_task(DEFAULT_TASK_PATH, limits_deg=limits)
    assert [s.id for s in task.subtasks] == list(range(1, 13))
    assert [s.hand for s in task.subtasks] == ["right", "left"] * 6
    for s in task.subtasks:
        assert PAPER_WORDING[s.id] in s.description.lower()
        assert s.goal.kind == ("joint_posture" if s.id <= 4 else "cartesian")
    assert [s.goal.palm_normal for s in task.subtasks[:4]] == ["down", "down", "up", "up"]
    assert {s.goal.landmark for s in task.subtasks[4:]} == {
        "left_shoulder_top", "right_shoulder_top", "head_back", "left_ribs", "right_ribs", "right_hip", "left_hip"}


def _mutated(tmp_path, old, new):
    text = DEFAULT_TASK_PATH.read_text()
    assert old in text, old
    path = tmp_path / "dance.yaml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old,new,field,expect", [
    ("right_shoulder_flexion: 90", "right_shoulder_flexon: 90", "joints_deg.right_shoulder_flexon", "valid joints"),
    ("landmark: head_back", "landmark: back_of_head", "goal.landmark", "valid landmarks"),
    ("kind: cartesian", "kind: polar", "goal.kind", "joint_posture"),
    ("hand: right", "hand: middle", "hand", "right"),
    ("duration_s: 0.70", "duration_s: -0.70", "duration_s", "> 0"),
    ("id: 2", "id: 1", "id", "duplicate"),
    ("right_elbow_flexion: 0", "right_elbow_flexion: 170", "right_elbow_flexion", "limits"),
    ("offset_T_m: [0.0, 0.0, 0.02]", "offset_T_m: [0.0, 0.02]", "offset_T_m", "3 finite"),
    ("duration_s: 0.57", "duraton_s: 0.57", "subtasks[1].duraton_s (line", "unknown key"),
    ("duration_s: 0.53", "duration_s: abc", "subtasks[3].duration_s (line", "expected a number, got 'abc'"),
    ("duration_s: 0.47", "duration_s: .nan", "duration_s", "finite"),
    ("id: 3", "id: [3", "line", "YAML syntax error"),
])
def test_bad_dance_files_raise_task_error_naming_file_and_field(tmp_path, limits, old, new, field, expect):
    path = _mutated(tmp_path, old, new)
    with pytest.raises(TaskError) as info:
        load_task(path, limits_deg=limits)
    message = str(info.value)
    assert str(path) in message and field in message and expect in message, message


def test_missing_file_and_empty_dance(tmp_path):
    with pytest.raises(TaskError, match="no such file"):
        load_task(tmp_path / "nope.yaml")
    empty = tmp_path / "empty.yaml"
    empty.write_text("name: empty\nsubtasks: []\n")
    with pytest.raises(TaskError, match="empty"):
        load_task(pathlib.Path(empty))
