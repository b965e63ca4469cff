"""YAML that cannot hurt: aliases, duplicate keys, missing fields, wrong types, nulls and bad bytes
are refused with a TaskError at the right line, quickly; a fuzz of both file kinds finds nothing else."""

import os
import re
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adonis_drake.sim.scenario import default_scenario_path, load_scenario
from adonis_drake.tasks import DEFAULT_TASK_PATH, TaskError, load_task
from adonis_drake.tasks.yaml_loading import MAX_YAML_BYTES

DANCE = DEFAULT_TASK_PATH.read_text()
SCENARIO = default_scenario_path("force-field").read_text().replace("../tasks/", f"{DEFAULT_TASK_PATH.parent}/")


def _line_of(text: str, needle: str, occurrence: int = 1) -> int:
    """1-based line of the n-th line containing `needle`: found by reading the text, not by the loader."""
    hits = [i + 1 for i, line in enumerate(text.splitlines()) if needle in line]
    return hits[occurrence - 1]


def _write(tmp_path, text: str | bytes, name: str = "dance.yaml"):
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def test_an_alias_bomb_is_refused_in_under_a_second(tmp_path):
    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"{b}: &{b} [{', '.join([f'*{a}'] * 9)}]" for a, b in zip("abcdefgh", "bcdefghi", strict=True)]
    path = _write(tmp_path, "\n".join(lines) + "\n")
    start = time.perf_counter()
    with pytest.raises(TaskError, match="anchors and aliases"):
        load_task(path)
    assert time.perf_counter() - start < 1.0


def test_a_type_error_is_reported_at_its_own_subtask_and_line(tmp_path):
    text = DANCE.replace("duration_s: 0.57", "duration_s: true")
    with pytest.raises(TaskError) as info:
        load_task(_write(tmp_path, text))
    assert info.value.field == f"subtasks[1].duration_s (line {_line_of(text, 'duration_s: true')})"
    assert "expected a number, got 'true'" in info.value.message


def test_a_missing_field_is_reported_as_missing(tmp_path):
    text = DANCE.replace("    hand: left\n", "", 1)
    with pytest.raises(TaskError) as info:
        load_task(_write(tmp_path, text))
    assert info.value.field.startswith("subtasks[1].hand (line")
    assert info.value.message.startswith("missing")
    text = DANCE.replace("landmark: left_shoulder_top, ", "", 1)
    with pytest.raises(TaskError, match="landmark.*missing"):
        load_task(_write(tmp_path, text))


def test_a_duplicate_key_is_refused_naming_both_lines(tmp_path):
    first = _line_of(DANCE, "duration_s: 0.57")
    text = DANCE.replace("duration_s: 0.57", "duration_s: 0.57\n    duration_s: 0.9")
    with pytest.raises(TaskError) as info:
        load_task(_write(tmp_path, text))
    assert info.value.field == f"subtasks[1].duration_s (line {first + 1})"
    assert f"first given on line {first}" in info.value.message


@pytest.mark.parametrize("text,expect", [
    ("", "the file is empty"),
    ("# only a comment\n", "the file is empty"),
    ("subtasks:\n", "subtasks (line 1): has no value"),
    ("name: x\nsubtasks: 3\n", "subtasks (line 2): expected a list"),
    ("- 1\n- 2\n", "<root> (line 1): expected a mapping"),
    ("name: a\n---\nname: b\n", "expected a single YAML document"),
])
def test_empty_documents_and_null_sections_are_reported_plainly(tmp_path, text, expect):
    with pytest.raises(TaskError, match=re.escape(expect)):
        load_task(_write(tmp_path, text))


def test_non_utf8_bytes_are_an_encoding_error_with_their_offset(tmp_path):
    data = DANCE.encode()
    offset = data.index(b"Extend right")
    bad = data[:offset] + b"\xe9" + data[offset + 1:]
    with pytest.raises(TaskError, match=f"not UTF-8 text: byte 0xe9 at byte offset {offset}"):
        load_task(_write(tmp_path, bad))


def test_unreadable_oversized_and_non_file_inputs_are_task_errors(tmp_path):
    with pytest.raises(TaskError, match="not a regular file"):
        load_task(tmp_path)
    with pytest.raises(TaskError, match=f"at most {MAX_YAML_BYTES} bytes"):
        load_task(_write(tmp_path, "name: x\n" + "#" * MAX_YAML_BYTES))
    if os.geteuid() != 0:  # root reads a mode-000 file anyway
        path = _write(tmp_path, DANCE)
        path.chmod(0)
        with pytest.raises(TaskError, match="cannot be read"):
            load_task(path)


def test_sexagesimal_and_huge_numbers_do_not_slip_through(tmp_path):
    with pytest.raises(TaskError, match="expected a number, got '1:20'"):
        load_task(_write(tmp_path, DANCE.replace("duration_s: 0.57", "duration_s: 1:20")))
    with pytest.raises(TaskError, match="finite duration"):
        load_task(_write(tmp_path, DANCE.replace("duration_s: 0.57", "duration_s: 1e999")))


# ----- the fuzz -----

_values = st.sampled_from([
    "", "~", "null", "true", "no", "1e999", "-1e999", "99999999999999999999999", "1:20", "0x1f", ".nan",
    "[1, 2]", "{a: 1}", "[", "}", "&x 1", "*x", "!!binary AAAA", "!Tag {}", "!ForceFieldConfig {}", "'\\u0000'",
    "&a [*a]", "\"\\xff\"", "{<<: {a: 1}}",
])
_junk_bytes = st.binary(min_size=1, max_size=4)


def _mutate(text: str, data) -> bytes:
    lines = text.splitlines()
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(lines) - 1))
        action = data.draw(st.sampled_from(["value", "duplicate", "delete", "alias", "anchor_ref"]))
        key, colon, _ = lines[i].partition(":")
        if action == "value" and colon:
            lines[i] = f"{key}: {data.draw(_values)}"
        elif action == "duplicate":
            lines.insert(i, lines[i])
        elif action == "delete":
            del lines[i]
        elif action == "alias" and colon:
            lines[i] = f"{key}: &v{i} {lines[i].partition(':')[2].strip() or '1'}"
            lines.append(f"extra{i}: *v{i}")
        else:
            lines.insert(i, data.draw(_values))
        if not lines:
            lines = [""]
    raw = ("\n".join(lines) + "\n").encode()
    if data.draw(st.booleans()):
        at = data.draw(st.integers(0, len(raw)))
        raw = raw[:at] + data.draw(_junk_bytes) + raw[at:]
    return raw


def _loads_or_task_error(load, path) -> None:
    start = time.perf_counter()
    try:
        load(path)
    except TaskError as e:
        assert str(path) in str(e)
    assert time.perf_counter() - start < 1.0


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzzed_dance_files_load_or_raise_task_error_quickly(tmp_path, data):
    _loads_or_task_error(load_task, _write(tmp_path, _mutate(DANCE, data)))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzzed_scenario_files_load_or_raise_task_error_quickly(tmp_path, data):
    _loads_or_task_error(load_scenario, _write(tmp_path, _mutate(SCENARIO, data), "scenario.yaml"))


@pytest.mark.parametrize("name", ["macarena_joint_torque", "macarena_force_field", "macarena_operational_space"])
def test_a_scenario_the_tool_writes_reads_back_with_its_controller_tag(tmp_path, name):
    """Drake writes the first controller type untagged; the tool's scenarios (a run's stored copy, a
    search's best) keep the tag, which the loader requires."""
    from adonis_drake.sim.scenario import dump_scenario

    scenario = load_scenario(default_scenario_path("joint-torque").parent / f"{name}.yaml")
    path = tmp_path / "written.yaml"
    path.write_text(dump_scenario(scenario))
    assert f"controller: !{type(scenario.controller).__name__}" in path.read_text()
    assert load_scenario(path) == scenario


@pytest.mark.parametrize("text,expect", [("", "the file is empty; expected a mapping (PrimitiveDance) with the fields "
                                              "['name', 'source', 'steps']"),
                                         ("name: mine\n", "steps (line 1): missing; a PrimitiveDance needs `steps`")])
def test_an_empty_or_half_written_dance_is_told_about_steps(tmp_path, text, expect):
    """The form the docs teach (`steps`), not the older `subtasks` one that a file naming neither was read as."""
    path = tmp_path / "dance.yaml"
    path.write_text(text)
    with pytest.raises(TaskError, match=re.escape(expect)):
        load_task(path)
