"""Loading dataclass configs from YAML with errors that name the file and field.

Drake's ``yaml_load_typed`` does the actual loading. Before it runs, the raw YAML
is walked against the schema so that an unknown field or a value of the wrong
type is reported as ``ConfigError: FILE: field 'vehicle.mass': ...`` instead of
Drake's messages, which name neither the file nor the nesting path.
"""

from __future__ import annotations

import dataclasses
import math
import os
import typing

import yaml
from pydrake.common.yaml import yaml_load_typed

from quad_drake.progress import Step

#: Bytes of the largest config file read: 50 times the largest bundled scenario and
#: room for the 1000 obstacles of quad_drake.limits.MAX_OBSTACLES (~60 bytes a tree);
#: parsing one takes seconds (PyYAML, then Drake's loader: both pure Python).
MAX_CONFIG_BYTES = 256 * 1024

__all__ = ["MAX_CONFIG_BYTES", "ConfigError", "load_config", "load_validated", "check_positive",
           "check_nonnegative", "check_finite", "check_integer"]


class ConfigError(ValueError):
    """A configuration value or file is invalid; the message names it."""


def _field_types(schema) -> dict[str, object] | None:
    """Maps field names to types for a dataclass or a pydrake config class."""
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    fields = getattr(schema, "__fields__", None)
    if fields is not None:
        return {f.name: f.type for f in fields}
    return None


def _check(value, schema, path: str) -> None:
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    if origin is typing.Union:
        if value is None and type(None) in args:
            return
        options = [a for a in args if a is not type(None)]
        if len(options) == 1:
            return _check(value, options[0], path)
        return  # tagged unions are checked by yaml_load_typed itself
    if origin in (list, typing.List):
        if not isinstance(value, list):
            raise ConfigError(f"field '{path}': expected a list, got {value!r}")
        for i, item in enumerate(value):
            _check(item, args[0] if args else typing.Any, f"{path}[{i}]")
        return
    if schema is float:
        if isinstance(value, str):
            # PyYAML reads 1e-5 (no dot) as a string; Drake's loader converts it.
            try:
                float(value)
                return
            except ValueError:
                pass
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            return
        raise ConfigError(f"field '{path}': expected a number, got {value!r}")
    if schema is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"field '{path}': expected an integer, got {value!r}")
        return
    if schema is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"field '{path}': expected true or false, got {value!r}")
        return
    if schema is str:
        if not isinstance(value, str):
            raise ConfigError(f"field '{path}': expected a string, got {value!r}")
        return
    types = _field_types(schema)
    if types is None:
        return
    if not isinstance(value, dict):
        raise ConfigError(
            f"field '{path or '<root>'}': expected a mapping of "
            f"{sorted(types)}, got {value!r}")
    for key, item in value.items():
        sub = f"{path}.{key}" if path else str(key)
        if key not in types:
            raise ConfigError(
                f"unknown field '{sub}' (valid fields here: "
                f"{', '.join(sorted(types))})")
        _check(item, types[key], sub)


def load_config(schema, *, filename: str | os.PathLike | None = None,
                data: str | None = None, defaults=None, required: tuple = ()):
    """Loads ``schema`` (a dataclass) from a YAML file or string.

    Missing fields keep the values of ``defaults`` (or the schema's defaults),
    except the top-level fields named in ``required``, which must be given.
    Raises ConfigError naming the file and the dotted field path for unknown
    fields, values of the wrong type and malformed YAML; a missing file raises
    FileNotFoundError naming it.
    """
    if (filename is None) == (data is None):
        raise ValueError("give exactly one of filename= or data=")
    where = str(filename) if filename is not None else "<yaml string>"
    if filename is not None:
        if not os.path.isfile(filename):
            raise FileNotFoundError(f"config file not found: {where}")
        size = os.path.getsize(filename)
        if size > MAX_CONFIG_BYTES:
            raise ConfigError(f"{where}: {size / 1024:.0f} KiB: config files are limited to "
                              f"{MAX_CONFIG_BYTES // 1024} KiB")
        with open(filename, encoding="utf-8") as f:
            text = f.read()
    else:
        text = data
    with Step(f"reading {where} ({len(text) / 1024:.0f} KiB of YAML)"):
        return _load_text(schema, text, where, defaults, required)


def _load_text(schema, text: str, where: str, defaults, required: tuple):
    """load_config's parsing and checks of the YAML ``text`` read from ``where``."""
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ConfigError(f"{where}: malformed YAML: {e}") from None
    if raw is None:
        raw = {}
    missing = [name for name in required if not isinstance(raw, dict) or name not in raw]
    if missing:
        empty = "is empty" if not raw else f"has no {', '.join(missing)}"
        raise ConfigError(f"{where}: {empty}: a {schema.__name__} file must give "
                          f"{', '.join(required)} (the other fields have defaults)")
    try:
        _check(raw, schema, "")
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from None
    try:
        return yaml_load_typed(schema=schema, data=text or "{}",
                               defaults=defaults if defaults is not None else schema())
    except (RuntimeError, ValueError, TypeError) as e:
        raise ConfigError(f"{where}: {e}") from None


def load_validated(schema, filename: str | os.PathLike, *, required: tuple = ()):
    """load_config from a file, then ``validate()``; every error names the file."""
    config = load_config(schema, filename=filename, required=required)
    try:
        return config.validate()
    except ConfigError as e:
        raise ConfigError(f"{filename}: {e}") from None


def check_finite(owner: str, name: str, value: float) -> None:
    """Raises ConfigError unless ``value`` is a finite number."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise ConfigError(f"{owner}.{name} = {value!r}: must be a finite number")


def check_nonnegative(owner: str, name: str, value: float) -> None:
    """Raises ConfigError unless ``value`` is a finite number >= 0."""
    check_finite(owner, name, value)
    if value < 0:
        raise ConfigError(f"{owner}.{name} = {value!r}: must be >= 0")


def check_integer(owner: str, name: str, value, *, minimum: int = 0) -> None:
    """Raises ConfigError unless ``value`` is an int (not a bool) >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"{owner}.{name} = {value!r}: must be an integer >= {minimum}")


def check_positive(owner: str, name: str, value: float) -> None:
    """Raises ConfigError unless ``value`` is a finite number > 0."""
    check_finite(owner, name, value)
    if value <= 0:
        raise ConfigError(f"{owner}.{name} = {value!r}: must be > 0")
