"""YAML files loaded into dataclasses with Drake's typed loader; every problem is a `TaskError`
naming the file, the field (with its line where YAML gives one) and what was expected."""

import pathlib
import re
from typing import Any

import yaml
from pydrake.common.yaml import yaml_load_typed


class TaskError(ValueError):
    """A dance, plan or config file is invalid; the message names the file, field and expectation."""

    def __init__(self, path: "pathlib.Path | str | None", field_name: str, message: str):
        self.path = str(path) if path is not None else "<data>"
        self.field = field_name
        self.message = message
        super().__init__(f"{self.path}: {field_name}: {message}")


def _scalar_locations(node, prefix: str = "") -> list[tuple[str, str, int]]:
    """(field path, scalar value, line) of every scalar in a composed YAML node tree; a mapping
    key is listed too, with its own path and line."""
    out = []
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            here = f"{prefix}.{key.value}" if prefix else str(key.value)
            if not isinstance(value, yaml.ScalarNode):
                out.append((here, "", key.start_mark.line + 1))
            out += _scalar_locations(value, here)
    elif isinstance(node, yaml.SequenceNode):
        for i, value in enumerate(node.value):
            out += _scalar_locations(value, f"{prefix}[{i}]")
    elif isinstance(node, yaml.ScalarNode):
        out.append((prefix, str(node.value), node.start_mark.line + 1))
    return out


def _locate_error(text: str, message: str) -> str:
    """The field (and line) a typed-loading error is about, found from the value it quotes."""
    quoted = re.findall(r"'([^']*)'", message)
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return "<yaml>"
    if root is None:
        return "<yaml>"
    locations = _scalar_locations(root)
    for value in quoted:
        for field_path, scalar, line in locations:
            if scalar == value or field_path.endswith("." + value) or field_path == value:
                return f"{field_path} (line {line})"
    return "<yaml>"


def load_yaml_typed(path: pathlib.Path | str, schema: type, defaults: Any = None) -> Any:
    """Loads a YAML file (safe loader only) into `schema` with Drake's typed loader; fields the file
    does not name keep their value in `defaults` (a `schema` instance) or the schema's own defaults.

    Raises TaskError naming the file, the field (with its line where YAML gives it) and what
    was expected, for a missing file, a YAML syntax error, an unknown key or a wrong type.
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise TaskError(path, "<file>", "no such file")
    text = path.read_text(encoding="utf-8", errors="replace")
    try:
        yaml.compose(text, Loader=yaml.SafeLoader)  # syntax only: tags (a scenario's controller) are the typed loader's
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "<yaml>"
        raise TaskError(path, where, f"YAML syntax error: {getattr(e, 'problem', e)}") from e
    try:
        if defaults is not None:
            return yaml_load_typed(schema=schema, data=text, defaults=defaults)
        return yaml_load_typed(schema=schema, data=text)
    except (RuntimeError, ValueError, TypeError, KeyError, AssertionError, AttributeError, yaml.YAMLError) as e:
        raise TaskError(path, _locate_error(text, str(e)),
                        f"does not match the {schema.__name__} schema (unknown key or wrong type): {e}") from e


def field_line(path: pathlib.Path | str, field_path: str) -> int | None:
    """The line of `field_path` (e.g. "controller.field_gain_N_s_m") in a YAML file, or None when
    the file does not spell it out (a default)."""
    try:
        root = yaml.compose(pathlib.Path(path).read_text(encoding="utf-8"), Loader=yaml.SafeLoader)
    except (OSError, yaml.YAMLError):
        return None
    if root is None:
        return None
    for here, _, line in _scalar_locations(root):
        if here == field_path:
            return line
    return None


def field_error(path: pathlib.Path | str | None, field_path: str, message: str) -> TaskError:
    """A TaskError for a bad value at `field_path` of `path`, with the field's line when the file has it."""
    line = field_line(path, field_path) if path is not None and pathlib.Path(path).is_file() else None
    return TaskError(path, f"{field_path} (line {line})" if line else field_path, message)
