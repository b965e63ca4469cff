"""YAML files loaded into dataclasses with Drake's typed loader, after a check of our own.

Before Drake's `yaml_load_typed` sees a file, it is read as UTF-8 (bad bytes are reported with their
offset), parsed event by event with anchors and aliases refused (an alias "bomb" costs nothing to
refuse, and a hand-written dance or scenario has no need of them), and walked against the schema:
unknown, duplicate and missing required keys, null values and wrong types are reported at their own
line. Every problem is a `TaskError` naming the file, the field and what was expected.
"""

import dataclasses
import math
import pathlib
import types
import typing
from typing import Any

import yaml
from pydrake.common.yaml import yaml_load_typed

from adonis_drake.errors import AdonisError

# A dance, scenario or plan file is a few kB; anything much larger is not one.
MAX_YAML_BYTES = 1_000_000

# PyYAML's composer recurses once per nesting level; real files nest fewer than ten.
MAX_YAML_DEPTH = 40

# libyaml's parser when PyYAML was built with it (its wheels are): the same events, nodes and
# marks as the pure-Python one, about ten times faster on the planners' cache files (0.7 MB).
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class TaskError(AdonisError, ValueError):
    """A dance, plan or config file is invalid; the message names the file, field and expectation."""

    def __init__(self, path: "pathlib.Path | str | None", field_name: str, message: str):
        self.path = str(path) if path is not None else "<data>"
        self.field = field_name
        self.message = message
        super().__init__(f"{self.path}: {field_name}: {message}")


def is_finite_number(x: Any) -> bool:
    """Whether a value read from a file is a finite number (a bool is not one)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def check_numbers(config: Any, names: tuple[str, ...], *, zero_allowed: bool = False) -> None:
    """Each named setting of `config` a finite number > 0 (or >= 0 with `zero_allowed`); TaskError
    naming the field otherwise (the file and line come from the scenario that holds the config)."""
    for name in names:
        value = getattr(config, name)
        if not (is_finite_number(value) and (value >= 0 if zero_allowed else value > 0)):
            raise TaskError(None, name, f"expected a finite number {'>=' if zero_allowed else '>'} 0, got {value!r}")


def required(default: Any = dataclasses.MISSING, **kwargs) -> Any:
    """A dataclass field a YAML file must spell out; the default only serves objects built in code."""
    metadata = {**kwargs.pop("metadata", {}), "required": True}
    if default is dataclasses.MISSING:
        return dataclasses.field(metadata=metadata, **kwargs)
    return dataclasses.field(default=default, metadata=metadata, **kwargs)


def read_yaml_text(path: pathlib.Path | str) -> str:
    """The file's text: TaskError if it is missing, unreadable, too large or not UTF-8."""
    path = pathlib.Path(path)
    try:
        if not path.is_file():
            raise TaskError(path, "<file>", "no such file" if not path.exists() else "not a regular file")
        size = path.stat().st_size
        if size > MAX_YAML_BYTES:
            raise TaskError(path, "<file>", f"{size} bytes; a YAML input may be at most {MAX_YAML_BYTES} bytes")
        data = path.read_bytes()
    except OSError as e:
        raise TaskError(path, "<file>", f"cannot be read: {e.strerror or e}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise TaskError(path, "<file>", f"not UTF-8 text: byte 0x{data[e.start]:02x} at byte offset {e.start} "
                        f"({e.reason}); save the file as UTF-8") from None


def _where(field_path: str, node: yaml.Node) -> str:
    return f"{field_path or '<root>'} (line {node.start_mark.line + 1})"


def compose_checked(path: pathlib.Path | str, text: str) -> yaml.Node | None:
    """The document's node tree (None for an empty document). TaskError on a syntax error, an anchor
    or alias, nesting deeper than MAX_YAML_DEPTH, or more than one document."""
    depth = 0
    try:
        for event in yaml.parse(text, Loader=_LOADER):
            if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
                raise TaskError(path, f"line {event.start_mark.line + 1}",
                                "YAML anchors and aliases (&name, *name) are not accepted; write the values out")
            if isinstance(event, yaml.CollectionStartEvent):
                depth += 1
                if depth > MAX_YAML_DEPTH:
                    raise TaskError(path, f"line {event.start_mark.line + 1}",
                                    f"nested more than {MAX_YAML_DEPTH} levels deep")
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                depth -= 1
        return yaml.compose(text, Loader=_LOADER)
    except yaml.composer.ComposerError as e:  # e.g. a second document
        raise TaskError(path, _mark(e), "expected a single YAML document, found another") from None
    except yaml.YAMLError as e:
        raise TaskError(path, _mark(e), f"YAML syntax error: {getattr(e, 'problem', None) or e}") from None


def _mark(e: yaml.YAMLError) -> str:
    mark = getattr(e, "problem_mark", None)
    return f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "<yaml>"


# ----- the schema walk -----

_NULL = "tag:yaml.org,2002:null"
_BOOL = "tag:yaml.org,2002:bool"
_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_STR = "tag:yaml.org,2002:str"


def _describe(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        return f"a mapping ({tp.__name__})"
    if origin in (typing.Union, types.UnionType):
        return "one of the tags " + ", ".join(f"!{t.__name__}" for t in typing.get_args(tp))
    if origin is list:
        return f"a list (each item {_describe(typing.get_args(tp)[0])})"
    if origin is dict:
        return f"a mapping of names to values (each {_describe(typing.get_args(tp)[1])})"
    return {float: "a number", int: "a whole number", bool: "true or false", str: "text"}.get(tp, str(tp))


def _scalar_ok(node: yaml.ScalarNode, tp: type) -> bool:
    """Whether Drake's loader will read this scalar as `tp` without a surprise."""
    tag, value = node.tag, node.value
    if tp is str:
        return tag == _STR
    if tp is bool:
        return tag == _BOOL and value in ("true", "false", "True", "False", "TRUE", "FALSE")
    if tp is int:
        return tag == _INT and ":" not in value
    if tp is float:
        if tag in (_INT, _FLOAT):
            return ":" not in value  # YAML 1.1 sexagesimal (1:20 = 80) is a trap, not a number
        # e.g. 1e9, which YAML 1.1 leaves a string; a plain scalar's style is None in PyYAML's own
        # parser and '' in libyaml's
        if tag == _STR and not node.style:
            try:
                float(value)
            except ValueError:
                return False
            return True
    return False


# Where a mapping of one of several types must name its type by a tag. Untagged, Drake reads the
# first type; the controllers' settings share field names (postures_path, lead_in_s, ...), so a force
# field's settings without their tag (or `controller: {}`) would silently be the joint torque's. A
# dance's primitives keep Drake's default (an untagged `do:` is a !Reach: no other primitive's
# fields fit one).
TAG_REQUIRED = {"controller"}


def check_node(path, node: yaml.Node, tp: Any, field_path: str = "") -> None:
    """Raises TaskError at the first place the node tree does not fit the type `tp`."""
    if isinstance(node, yaml.ScalarNode) and node.tag == _NULL:
        raise TaskError(path, _where(field_path, node), f"has no value; expected {_describe(tp)}")
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        options = {f"!{t.__name__}": t for t in typing.get_args(tp)}
        if node.tag == "tag:yaml.org,2002:map" and field_path not in TAG_REQUIRED:
            return _check_mapping(path, node, typing.get_args(tp)[0], field_path)  # as Drake reads it
        if node.tag not in options:
            got = "a mapping without one" if node.tag == "tag:yaml.org,2002:map" else repr(node.tag)
            raise TaskError(path, _where(field_path, node), f"expected {_describe(tp)} before the mapping "
                            f"(e.g. {_example_of(field_path, next(iter(options)))}), got {got}")
        return _check_mapping(path, node, options[node.tag], field_path)
    if dataclasses.is_dataclass(tp):
        return _check_mapping(path, node, tp, field_path)
    if origin is list:
        if not isinstance(node, yaml.SequenceNode):
            raise TaskError(path, _where(field_path, node), f"expected {_describe(tp)}")
        for i, item in enumerate(node.value):
            check_node(path, item, typing.get_args(tp)[0], f"{field_path}[{i}]")
        return None
    if origin is dict:
        for key, value in _mapping_items(path, node, tp, field_path):
            check_node(path, value, typing.get_args(tp)[1], f"{field_path}.{key}")
        return None
    if not isinstance(node, yaml.ScalarNode) or not _scalar_ok(node, tp):
        got = repr(node.value) if isinstance(node, yaml.ScalarNode) else ("a list" if isinstance(
            node, yaml.SequenceNode) else "a mapping")
        raise TaskError(path, _where(field_path, node), f"expected {_describe(tp)}, got {got}")
    return None


def _example_of(field_path: str, tag: str) -> str:
    """How a tag is written where `field_path` is: "do: !Reach", or "- !Reach" for a list's item."""
    last = field_path.rsplit(".", 1)[-1]
    return f"- {tag}" if last.endswith("]") else f"{last or 'controller'}: {tag}"


def _mapping_items(path, node: yaml.Node, tp: Any, field_path: str) -> list[tuple[str, yaml.Node]]:
    """The (key, value node) pairs of a mapping node; TaskError on a non-mapping or a repeated key."""
    if not isinstance(node, yaml.MappingNode):
        raise TaskError(path, _where(field_path, node), f"expected {_describe(tp)}")
    seen: dict[str, int] = {}
    items = []
    for key_node, value in node.value:
        if not isinstance(key_node, yaml.ScalarNode):
            raise TaskError(path, _where(field_path, key_node), "a key must be a plain name")
        key = key_node.value
        here = f"{field_path}.{key}" if field_path else key
        if key in seen:
            raise TaskError(path, _where(here, key_node), f"duplicate key (first given on line {seen[key]})")
        seen[key] = key_node.start_mark.line + 1
        items.append((key, value))
    return items


def _check_mapping(path, node: yaml.Node, schema: type, field_path: str) -> None:
    hints = typing.get_type_hints(schema)
    fields = {f.name: f for f in dataclasses.fields(schema)}
    items = _mapping_items(path, node, schema, field_path)
    for key, value in items:
        here = f"{field_path}.{key}" if field_path else key
        if key not in fields:
            hint = ""
            if "description" in fields and (" " in key or (isinstance(value, yaml.ScalarNode) and value.tag == _NULL)):
                hint = ("; if it is the rest of a description with a comma in it, quote the description "
                        "(description: \"..., ...\")")
            raise TaskError(path, _where(here, value), f"unknown key; {schema.__name__} has {sorted(fields)}{hint}")
        check_node(path, value, hints[key], here)
    given = {key for key, _ in items}
    for name, f in fields.items():
        if f.metadata.get("required") and name not in given:
            raise TaskError(path, _where(f"{field_path}.{name}" if field_path else name, node),
                            f"missing; a {schema.__name__} needs `{name}`: {_describe(hints[name])}")


def load_yaml_typed(path: pathlib.Path | str, schema: type, defaults: Any = None) -> Any:
    """Loads a YAML file into `schema` with Drake's typed loader after `check_node`; fields the file
    does not name keep their value in `defaults` (a `schema` instance) or the schema's defaults.

    Raises TaskError naming the file, the field (with its line) and what was expected.
    """
    text = read_yaml_text(path)
    root = compose_checked(path, text)
    if root is None:
        raise TaskError(path, "<file>", f"the file is empty; expected a mapping ({schema.__name__}) "
                        f"with the fields {[f.name for f in dataclasses.fields(schema)]}")
    check_node(path, root, schema)
    try:
        if defaults is not None:
            return yaml_load_typed(schema=schema, data=text, defaults=defaults)
        return yaml_load_typed(schema=schema, data=text)
    except (RuntimeError, ValueError, TypeError, KeyError, AssertionError, AttributeError, yaml.YAMLError) as e:
        # The walk above should catch everything; this names what Drake found if it did not.
        raise TaskError(path, "<yaml>", f"does not match the {schema.__name__} schema: {e}") from None


def _scalar_locations(node: yaml.Node, prefix: str = "") -> list[tuple[str, int]]:
    """(field path, line) of every key and item of a checked (alias-free) node tree."""
    out = []
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            here = f"{prefix}.{key.value}" if prefix else str(key.value)
            out.append((here, key.start_mark.line + 1))
            out += _scalar_locations(value, here)
    elif isinstance(node, yaml.SequenceNode):
        for i, value in enumerate(node.value):
            out.append((f"{prefix}[{i}]", value.start_mark.line + 1))
            out += _scalar_locations(value, f"{prefix}[{i}]")
    return out


def field_line(path: pathlib.Path | str, field_path: str) -> int | None:
    """The line of `field_path` (e.g. "controller.field_gain_N_s_m") in a YAML file; where the file
    does not spell it out (a default), the first line of the nearest enclosing entry it has (e.g. the
    step whose `do` lacks the field); None if it has none."""
    try:
        root = compose_checked(path, read_yaml_text(path))
    except TaskError:
        return None
    if root is None:
        return None
    locations = list(_scalar_locations(root))
    for here, line in locations:
        if here == field_path:
            return line
    parent = field_path
    while "." in parent:
        parent = parent.rsplit(".", 1)[0]
        inside = [line for here, line in locations if here.startswith(parent + ".")]
        if inside:
            return min(inside)
    return None


def field_error(path: pathlib.Path | str | None, field_path: str, message: str) -> TaskError:
    """A TaskError for a bad value at `field_path` of `path`, with the field's line when the file has it."""
    line = field_line(path, field_path) if path is not None and pathlib.Path(path).is_file() else None
    return TaskError(path, f"{field_path} (line {line})" if line else field_path, message)

