"""Dotted field paths into a Scenario: ``"wind.gusts.intensity"``, ``"world.trees[3].x"``.

A path is a chain of attribute names, each optionally followed by list
indices. It is resolved against the schema (the dataclass field types, or a
pydrake config class's ``__fields__``) and the values of a concrete
scenario, so that a campaign file can be checked before any run starts.
"""

import re
import types
import typing

import numpy as np

from quad_drake.config import ConfigError, _field_types

__all__ = ["FieldRef", "resolve_field", "set_field", "seed_fields", "value_kind"]

_TOKEN = re.compile(r"([A-Za-z_]\w*)((?:\[\d+\])*)")


class FieldRef(typing.NamedTuple):
    """Where a path points: the object holding the value and how to reach it."""

    parent: typing.Any  # the dataclass (or list) that holds the value
    key: str | int  # attribute name (str) or list index (int)
    schema: object  # declared type of the value
    value: typing.Any  # current value


def _tokens(path: str) -> list[str | int]:
    parts: list[str | int] = []
    for part in path.split("."):
        m = _TOKEN.fullmatch(part)
        if m is None:
            raise ConfigError(f"field path {path!r}: {part!r} is not a name or name[index]")
        parts.append(m.group(1))
        parts.extend(int(i) for i in re.findall(r"\d+", m.group(2)))
    return parts


def _strip_optional(schema):
    args = typing.get_args(schema)
    if typing.get_origin(schema) in (typing.Union, types.UnionType) and type(None) in args:
        options = [a for a in args if a is not type(None)]
        if len(options) == 1:
            return options[0]
    return schema


def resolve_field(root, path: str) -> FieldRef:
    """Follows ``path`` from ``root``; ConfigError names the first part that does not exist."""
    schema: object  # the declared type of obj: a class, or a typing construct
    key: str | int | None  # how parent holds obj
    obj, schema, parent, key, where = root, type(root), None, None, ""
    for token in _tokens(path):
        if obj is None:
            raise ConfigError(f"field path {path!r}: '{where}' is null in the base scenario")
        if isinstance(token, int):
            if not isinstance(obj, list):
                raise ConfigError(f"field path {path!r}: '{where}' is not a list")
            if token >= len(obj):
                raise ConfigError(f"field path {path!r}: '{where}' has {len(obj)} entries")
            args = typing.get_args(_strip_optional(schema))
            parent, key, obj = obj, token, obj[token]
            schema = args[0] if args else typing.Any
            where = f"{where}[{token}]"
            continue
        types = _field_types(type(obj))
        where = f"{where}.{token}" if where else token
        if types is None or token not in types:
            valid = f" (valid fields here: {', '.join(sorted(types))})" if types else ""
            raise ConfigError(f"field path {path!r}: unknown field '{where}'{valid}")
        parent, key, schema, obj = obj, token, types[token], getattr(obj, token)
    if parent is None or key is None:  # both are set together
        raise ConfigError(f"field path {path!r}: empty")
    return FieldRef(parent, key, schema, obj)


def set_field(root, path: str, value) -> None:
    """Sets the field at ``path`` (which must exist) to ``value``."""
    ref = resolve_field(root, path)
    if isinstance(ref.key, int):
        ref.parent[ref.key] = value
    else:
        setattr(ref.parent, ref.key, value)


def value_kind(schema) -> str | None:
    """ "float", "int", "bool", "str", "vector" (list of floats) or None (cannot be varied)."""
    schema = _strip_optional(schema)
    if schema in (float, int, bool, str):
        return schema.__name__
    if schema is np.ndarray:
        return "vector"
    if typing.get_origin(schema) in (list, list) and typing.get_args(schema) == (float,):
        return "vector"
    return None


def seed_fields(root, prefix: str = "") -> list[str]:
    """Paths of every integer field named ``seed`` below ``root``, in declaration order."""
    found: list[str] = []
    types = _field_types(type(root))
    if types is None:
        return found
    for name, schema in types.items():
        value = getattr(root, name)
        path = f"{prefix}.{name}" if prefix else name
        if name == "seed" and _strip_optional(schema) is int:
            found.append(path)
        elif isinstance(value, list):
            for i, item in enumerate(value):
                found.extend(seed_fields(item, f"{path}[{i}]"))
        elif value is not None:
            found.extend(seed_fields(value, path))
    return found
