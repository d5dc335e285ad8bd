"""Loading dataclass configs from YAML with errors that name the file and field.

Drake's ``yaml_load_typed`` does the actual loading. Before it runs, the raw YAML
is walked against the schema so that an unknown field or a value of the wrong
type is reported as ``ConfigError: FILE: field 'vehicle.mass': ...`` instead of
Drake's messages, which name neither the file nor the nesting path.

A dataclass may offer named presets: with a class attribute ``YAML_PRESET_KEY`` and a
classmethod ``yaml_preset(name)``, a field of its type may be given as the preset's name
(``vehicle: crazyflie``) or as a mapping that names it and overrides some fields
(``vehicle: {airframe: crazyflie, mass: 0.031}``); the preset replaces the defaults of
that field. A file of the dataclass itself may name one at its top level.

Files are read strictly (``read_yaml_file``, ``parse_yaml``): a regular UTF-8
file of at most 256 KiB; a key given twice, an anchor or alias, a tag, or a
plain value that YAML 1.1 and 1.2 read differently (``yes``, ``on``, ``0755``,
``1:30``, ``1_000``, dates) is an error naming the line, never a guess.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import re
import stat
import typing

import yaml

from quad_drake.progress import Step

#: Bytes of the largest config file read: 50 times the largest bundled scenario and
#: room for the 1000 obstacles of quad_drake.limits.MAX_OBSTACLES (~60 bytes a tree);
#: parsing one takes seconds (PyYAML, then Drake's loader: both pure Python).
MAX_CONFIG_BYTES = 256 * 1024

__all__ = [
    "MAX_CONFIG_BYTES",
    "ConfigError",
    "load_config",
    "load_validated",
    "read_yaml_file",
    "parse_yaml",
    "check_positive",
    "check_nonnegative",
    "check_finite",
    "check_integer",
    "check_types",
]


class ConfigError(ValueError):
    """A configuration value or file is invalid; the message names it."""


def read_yaml_file(filename: str | os.PathLike, where: str | None = None) -> str:
    """The text of a config file; ConfigError (or FileNotFoundError) naming it otherwise.

    Only a regular file is opened (a FIFO would block, a device never end), of
    at most MAX_CONFIG_BYTES, and it must be UTF-8.
    """
    where = where or str(filename)
    try:
        info = os.stat(filename)
    except FileNotFoundError:
        raise FileNotFoundError(f"config file not found: {where}") from None
    except (OSError, ValueError) as e:
        raise ConfigError(
            f"{where}: cannot read it ({getattr(e, 'strerror', None) or e})"
        ) from None
    if stat.S_ISDIR(info.st_mode):
        raise ConfigError(f"{where}: is a folder, not a YAML file")
    if not stat.S_ISREG(info.st_mode):
        raise ConfigError(
            f"{where}: is not a regular file (a device, pipe or socket); give a YAML file"
        )
    too_big = ConfigError(
        f"{where}: {info.st_size / 1024:.0f} KiB: config files are limited "
        f"to {MAX_CONFIG_BYTES // 1024} KiB"
    )
    if info.st_size > MAX_CONFIG_BYTES:
        raise too_big
    try:
        with open(filename, "rb") as f:
            data = f.read(MAX_CONFIG_BYTES + 1)
    except OSError as e:
        raise ConfigError(f"{where}: cannot read it ({e.strerror or e})") from None
    if len(data) > MAX_CONFIG_BYTES:
        raise too_big
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(
            f"{where}: is not UTF-8 text (byte 0x{data[e.start]:02x} at offset "
            f"{e.start}); a config file is YAML text"
        ) from None


# Plain scalars as YAML 1.2's core schema reads them (as Drake's loader does) ...
_NULL = re.compile(r"(?:null|Null|NULL|~)?\Z")
_BOOL = {"true": True, "True": True, "TRUE": True, "false": False, "False": False, "FALSE": False}
_INT = re.compile(r"[-+]?(?:0|[1-9][0-9]*)\Z")
_FLOAT = re.compile(r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?\Z")
_SPECIAL = {
    ".inf": math.inf,
    ".Inf": math.inf,
    ".INF": math.inf,
    "+.inf": math.inf,
    "+.Inf": math.inf,
    "+.INF": math.inf,
    "-.inf": -math.inf,
    "-.Inf": -math.inf,
    "-.INF": -math.inf,
    ".nan": math.nan,
    ".NaN": math.nan,
    ".NAN": math.nan,
}
# ... and those that YAML 1.1 (PyYAML, many other tools) reads as something else.
_AMBIGUOUS = re.compile(
    r"(?:y|Y|yes|Yes|YES|n|N|no|No|NO|on|On|ON|off|Off|OFF"  # 1.1 booleans
    r"|[-+]?0[0-9]+|[-+]?0[oxb][0-9a-fA-F_]+"  # leading zero: 1.1 octal; 0o, 0x, 0b
    r"|[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+(?:\.[0-9_]*)?"  # 1.1 base 60 (1:30)
    r"|[-+]?(?:[0-9][0-9_]*)?\.?[0-9_]*_[0-9_]*(?:[eE][-+]?[0-9]+)?"  # 1.1 digit groups (1_000)
    r"|[0-9]{4}-[0-9]{1,2}-[0-9]{1,2}(?:[Tt ].*)?"  # 1.1 timestamps
    r"|=|<<)\Z"
)


def _plain_scalar(text: str, line: int, path: str):
    if _NULL.match(text):
        return None
    if text in _BOOL:
        return _BOOL[text]
    if _AMBIGUOUS.match(text):
        raise ConfigError(
            f"line {line}: field '{path or '<root>'}': the plain value {text} "
            f"reads differently in YAML 1.1 and 1.2; quote it ('{text}') for "
            f"a string, or write true/false or a plain decimal number"
        )
    if _INT.match(text):
        return int(text)
    if _FLOAT.match(text):
        return float(text)
    if text in _SPECIAL:
        return _SPECIAL[text]
    return text


def _node_value(node, path: str, seen: set):
    line = node.start_mark.line + 1
    if id(node) in seen:
        raise ConfigError(
            f"line {line}: field '{path or '<root>'}': anchors and aliases "
            f"(& and *) are not supported; write the value out"
        )
    seen.add(id(node))
    kind = {yaml.ScalarNode: yaml.ScalarNode, yaml.SequenceNode: yaml.SequenceNode}.get(
        type(node), yaml.MappingNode
    )
    implicit = yaml.SafeLoader.resolve(
        yaml.SafeLoader,  # type: ignore[arg-type]  # resolve() reads only class-level tables
        kind,
        getattr(node, "value", None) if kind is yaml.ScalarNode else None,
        (True, False),
    )
    quoted = isinstance(node, yaml.ScalarNode) and node.style is not None
    if not quoted and node.tag != implicit:
        raise ConfigError(
            f"line {line}: field '{path or '<root>'}': the tag {node.tag} is "
            f"not supported; write the value without it"
        )
    if isinstance(node, yaml.ScalarNode):
        if quoted:
            return node.value  # a quoted or block scalar is a string
        return _plain_scalar(node.value, line, path)
    if isinstance(node, yaml.SequenceNode):
        return [_node_value(item, f"{path}[{i}]", seen) for i, item in enumerate(node.value)]
    result = {}
    for key_node, value_node in node.value:
        if not isinstance(key_node, yaml.ScalarNode):
            raise ConfigError(
                f"line {key_node.start_mark.line + 1}: field "
                f"'{path or '<root>'}': a key must be a plain name"
            )
        key = key_node.value
        sub = f"{path}.{key}" if path else key
        if key in result:
            raise ConfigError(f"line {key_node.start_mark.line + 1}: field '{sub}' is given twice")
        result[key] = _node_value(value_node, sub, seen)
    return result


def _an(word: str) -> str:
    """``word`` with its indefinite article."""
    return f"{'an' if word[:1] in 'aeiou' else 'a'} {word}"


def _kind_of(value) -> str:
    return {
        list: "a list",
        str: "a string",
        bool: "a boolean",
        int: "a number",
        float: "a number",
    }.get(type(value), type(value).__name__)


def parse_yaml(text: str):
    """The data of a YAML document, read strictly (see the module docstring).

    Raises ConfigError (without the file's name: the caller adds it) for
    malformed YAML, several documents, keys given twice, anchors, aliases,
    tags and ambiguous plain values.
    """
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = ", ".join(p for p in (e.context, e.problem) if p)
        raise ConfigError(f"malformed YAML{where}: {what}") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"malformed YAML: {' '.join(str(e).split())}") from None
    except RecursionError:
        raise ConfigError("malformed YAML: nested too deeply") from None
    if node is None:
        return None
    try:
        return _node_value(node, "", set())
    except RecursionError:
        raise ConfigError("malformed YAML: nested too deeply") from None


def _field_types(schema) -> dict[str, object] | None:
    """Maps field names to types for a dataclass or a pydrake config class."""
    try:
        types = _schema_field_types(schema)
    except TypeError:  # an unhashable schema: read it each time
        types = _schema_field_types.__wrapped__(schema)
    return None if types is None else dict(types)


@functools.cache
def _schema_field_types(schema) -> dict[str, object] | None:
    # Cached: typing.get_type_hints re-evaluates every annotation, and the loader, the
    # campaign's field paths and every drawn scenario ask again for the same classes.
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    fields = getattr(schema, "__fields__", None)
    if fields is not None:
        return {f.name: f.type for f in fields}
    return None


#: The largest magnitude a real-valued field may have. No quantity here comes near it,
#: and the squares and products the checks compute (thrust ~ Kf w^2) stay finite.
MAX_MAGNITUDE = 1e12


def _check_magnitude(value, path: str) -> None:
    if math.isfinite(value) and abs(value) > MAX_MAGNITUDE:
        raise ConfigError(
            f"field '{path}': {value!r} is out of range (a value here has "
            f"magnitude <= {MAX_MAGNITUDE:g})"
        )


def _check(value, schema, path: str) -> None:
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    if origin is typing.Union:
        if value is None and type(None) in args:
            return
        options = [a for a in args if a is not type(None)]
        if len(options) == 1:
            return _check(value, options[0], path)
        for option in options:  # a plain union (no YAML tags): any one of its types
            try:
                return _check(value, option, path)
            except ConfigError:
                pass
        names = " or ".join(getattr(o, "__name__", None) or str(o) for o in options)
        raise ConfigError(f"field '{path}': expected {names}, got {value!r}")
    if origin in (list, list):
        if not isinstance(value, list):
            raise ConfigError(f"field '{path}': expected a list, got {value!r}")
        for i, item in enumerate(value):
            _check(item, args[0] if args else typing.Any, f"{path}[{i}]")
        return
    if getattr(schema, "__module__", None) == "numpy" and schema.__name__ == "ndarray":
        items = value if isinstance(value, list) else [value]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
            for i, v in enumerate(items):
                _check_magnitude(v, f"{path}[{i}]" if isinstance(value, list) else path)
            return
        raise ConfigError(f"field '{path}': expected a number or a list of numbers, got {value!r}")
    if schema is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            _check_magnitude(value, path)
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
        preset = getattr(schema, "YAML_PRESET_KEY", None)
        named = f"{_an(preset)} name or " if preset else ""
        raise ConfigError(
            f"field '{path or '<root>'}': expected {named}a mapping of "
            f"{sorted(types)}, got {value!r}"
        )
    preset = getattr(schema, "YAML_PRESET_KEY", None)
    for key, item in value.items():
        sub = f"{path}.{key}" if path else str(key)
        if key not in types:
            valid = [f"{preset} (a name)"] if preset else []
            raise ConfigError(
                f"unknown field '{sub}' (valid fields here: {', '.join(valid + sorted(types))})"
            )
        _check(item, types[key], sub)


def _as_raw(value):
    """``value`` as the YAML loader would have read it: mappings for dataclasses and
    pydrake config classes, lists for sequences, Python numbers for NumPy's."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _as_raw(getattr(value, f.name)) for f in dataclasses.fields(value)}
    fields = getattr(type(value), "__fields__", None)
    if fields is not None:
        return {f.name: _as_raw(getattr(value, f.name)) for f in fields}
    if (
        isinstance(value, (list, tuple))
        or type(value).__module__ == "numpy"
        and hasattr(value, "tolist")
    ):
        raw = value.tolist() if hasattr(value, "tolist") else value
        return [_as_raw(v) for v in raw] if isinstance(raw, (list, tuple)) else raw
    return value


def check_types(config, name: str = "") -> None:
    """Raises ConfigError naming the first field of ``config`` (a dataclass, built in
    Python rather than loaded) whose value does not have its declared type: what loading
    from YAML checks (quad_drake.config), for configs made or changed in code."""
    try:
        _check(_as_raw(config), type(config), name)
    except ConfigError as e:
        raise ConfigError(str(e).replace("field '.", "field '")) from None


def _preset(schema, value, path: str):
    """(preset, the rest of ``value``) when ``value`` names a preset of ``schema``, else None.

    ``value`` is a preset name (a string) or a mapping holding schema.YAML_PRESET_KEY.
    """
    key = getattr(schema, "YAML_PRESET_KEY", None)
    if key is None or not dataclasses.is_dataclass(schema):
        return None
    if isinstance(value, str):
        name, rest = value, {}
    elif isinstance(value, dict) and key in value:
        rest = {k: v for k, v in value.items() if k != key}
        name = value[key]
        path = f"{path}.{key}" if path else key
        if not isinstance(name, str):
            raise ConfigError(f"field '{path}': expected {_an(key)} name (a string), got {name!r}")
    else:
        return None
    try:
        # A schema with a YAML_PRESET_KEY has the classmethod yaml_preset.
        return typing.cast(typing.Any, schema).yaml_preset(name), rest
    except ConfigError as e:
        raise ConfigError(f"field '{path or '<root>'}': {e}") from None


def _apply_presets(raw, schema, defaults, path: str = "") -> tuple:
    """(raw, defaults, changed) with every preset ``raw`` names taken out of it.

    A field naming a preset keeps only its overrides in ``raw`` and gets the
    preset as its defaults (``defaults`` is copied first when anything changes);
    the walk follows nested dataclass fields given as mappings.
    """
    import copy

    changed = False
    found = _preset(schema, raw, path) if not path else None
    if found is not None:  # the file of the preset's schema itself names one
        defaults, raw = copy.deepcopy(found[0]), found[1]
        changed = True
    types = _field_types(schema)
    if types is None or not isinstance(raw, dict):
        return raw, defaults, changed
    raw = dict(raw)
    for key, value in raw.items():
        field_type = types.get(key)
        if field_type is None or not dataclasses.is_dataclass(field_type):
            continue
        sub = f"{path}.{key}" if path else key
        found = _preset(field_type, value, sub)
        inner = getattr(defaults, key)
        if found is not None:
            inner, value = found
            raw[key] = value
        value, inner, nested = _apply_presets(value, field_type, inner, sub)
        if found is not None or nested:
            if not changed:
                defaults, changed = copy.deepcopy(defaults), True
            raw[key] = value
            setattr(defaults, key, inner)
    return raw, defaults, changed


def load_config(
    schema,
    *,
    filename: str | os.PathLike | None = None,
    data: str | None = None,
    defaults=None,
    required: tuple = (),
):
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
        text = read_yaml_file(filename, where)
    else:
        assert data is not None  # exactly one of them is given (checked above)
        text = data
    with Step(f"reading {where} ({len(text) / 1024:.0f} KiB of YAML)"):
        return _load_text(schema, text, where, defaults, required, from_file=filename is not None)


def _load_text(schema, text: str, where: str, defaults, required: tuple, *, from_file: bool):
    """load_config's parsing and checks of the YAML ``text`` read from ``where``."""
    try:
        raw = parse_yaml(text)
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from None
    if raw is None and from_file:
        # An empty file is a mistake more often than a wish for every default.
        raise ConfigError(
            f"{where}: is empty: a {schema.__name__} file must give "
            + (", ".join(required) if required else "at least one field")
        )
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(
            f"{where}: holds {_kind_of(raw)}, not a mapping of {schema.__name__} fields"
        )
    missing = [name for name in required if not isinstance(raw, dict) or name not in raw]
    if missing:
        empty = "is empty" if not raw else f"has no {', '.join(missing)}"
        raise ConfigError(
            f"{where}: {empty}: a {schema.__name__} file must give "
            f"{', '.join(required)} (the other fields have defaults)"
        )
    defaults = defaults if defaults is not None else schema()
    try:
        raw, defaults, named = _apply_presets(raw, schema, defaults)
        _check(raw, schema, "")
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from None
    if named:  # Drake reads the overrides alone, on the preset's defaults
        text = yaml.safe_dump(raw, default_flow_style=False, sort_keys=False)
    from pydrake.common.yaml import yaml_load_typed  # here: the CLI's --help needs no Drake

    try:
        return yaml_load_typed(schema=schema, data=text or "{}", defaults=defaults)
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
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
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
