"""The field reference of the YAML files, read from their dataclasses.

Every block of a scenario (quad_drake.scenario.Scenario) or campaign
(quad_drake.campaign.config.CampaignConfig) file is a dataclass (or a pydrake
config class such as SimulatorConfig); a field's description is the comment the
dataclass gives it, on its line or on the comment lines just above it. The
documentation's field reference is rendered from here when the docs are built,
so it lists exactly the fields the loader accepts, with their defaults.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import io
import math
import textwrap
import tokenize
import typing
from dataclasses import dataclass

import numpy as np

from quad_drake.config import _field_types

__all__ = ["FieldDoc", "Block", "blocks", "field_comments", "render_markdown", "undocumented"]


@dataclass(frozen=True)
class FieldDoc:
    """One field of a block: its YAML key, type, default and description."""

    name: str
    type: str  # as written in YAML terms: float, list[float], str, a block's name
    default: str  # the default in YAML flow style; "" for a block (see its own table)
    doc: str  # the dataclass's comment on the field ("" when it has none)
    block: typing.Optional[str] = None  # the nested block's path, when the field is one


@dataclass(frozen=True)
class Block:
    """A dataclass reached from the root: its dotted path and its fields."""

    path: str  # e.g. "planner", "wind.gusts", "variations[]"
    schema: str  # the class's name
    summary: str  # the first line of the class's docstring
    fields: tuple[FieldDoc, ...]
    is_dataclass: bool  # False for a pydrake config class (compiled: no field comments)


def field_comments(schema) -> dict[str, str]:
    """Maps each field of ``schema`` to the comment written beside or above it.

    A comment block directly above a field (no blank line between) comes first,
    then the comment on the field's own lines; pydrake classes (compiled) have none.
    """
    try:
        source = textwrap.dedent(inspect.getsource(schema))
    except (OSError, TypeError):
        return {}
    lines = source.splitlines()
    comments: dict[int, str] = {}
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.COMMENT:
            comments[token.start[0]] = token.string.lstrip("#").strip()
    tree = ast.parse(source)
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    docs: dict[str, str] = {}
    for node in body:
        if not (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)):
            continue
        above: list[str] = []
        row = node.lineno - 1
        while row >= 1 and lines[row - 1].strip().startswith("#"):
            above.insert(0, comments.get(row, ""))
            row -= 1
        end = node.end_lineno or node.lineno
        beside = [comments[r] for r in range(node.lineno, end + 1) if r in comments]
        docs[node.target.id] = " ".join(c for c in above + beside if c)
    return docs


def _type_name(kind) -> str:
    origin = typing.get_origin(kind)
    args = typing.get_args(kind)
    if origin is typing.Union:
        options = [a for a in args if a is not type(None)]
        name = " or ".join(_type_name(a) for a in options)
        return f"{name} or null" if type(None) in args else name
    if origin is list:
        return f"list[{_type_name(args[0])}]" if args else "list"
    if origin is dict:
        return "mapping"
    if kind is np.ndarray:
        return "number or list[float]"
    return getattr(kind, "__name__", str(kind))


def _is_block(kind) -> bool:
    return isinstance(kind, type) and _field_types(kind) is not None


def _yaml_value(value) -> str:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        return ".inf" if value == math.inf else "-.inf" if value == -math.inf else repr(value)
    if isinstance(value, str):
        return repr(value) if value == "" else value
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_yaml_value(v) for v in value) + "]"
    if _is_block(type(value)):
        return "{...}"
    return str(value)


def _block_of(kind):
    """The block a field holds, directly or as the items of a list (or an Optional)."""
    origin = typing.get_origin(kind)
    args = [a for a in typing.get_args(kind) if a is not type(None)]
    if origin is typing.Union and len(args) == 1:
        return _block_of(args[0])
    if origin is list and args and _is_block(args[0]):
        return args[0], "[]"
    if _is_block(kind):
        return kind, ""
    return None


def blocks(schema, path: str = "") -> list[Block]:
    """The blocks reachable from ``schema``, depth first, each listed once per path."""
    types = _field_types(schema)
    assert types is not None, f"{schema!r} is not a dataclass or pydrake config class"
    comments = field_comments(schema)
    defaults = schema()
    rows, below = [], []
    for name, kind in types.items():
        nested = _block_of(kind)
        child = None
        default = getattr(defaults, name)
        if nested is not None:
            child = f"{path}.{name}{nested[1]}" if path else f"{name}{nested[1]}"
            below += blocks(nested[0], child)
        shown = "" if nested is not None and not nested[1] else _yaml_value(default)
        rows.append(FieldDoc(name, _type_name(kind), shown, comments.get(name, ""), child))
    doc = inspect.getdoc(schema) or ""
    summary = doc.strip().splitlines()[0] if doc.strip() else ""
    block = Block(path, schema.__name__, summary, tuple(rows), dataclasses.is_dataclass(schema))
    return [block, *below]


def _anchor(root: str, path: str) -> str:
    return f"{root}-" + (path.replace(".", "-").replace("[]", "-items") or "fields")


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_markdown(schema, title: str, level: int = 2) -> str:
    """A MyST section per block: a table of its fields, linking to nested blocks."""
    out = []
    for block in blocks(schema):
        heading = block.path or title
        out.append(f"({_anchor(title, block.path)})=")
        out.append(f"{'#' * level} `{heading}`: {block.schema}\n")
        if block.summary:
            out.append(block.summary + "\n")
        out.append("| field | type | default | description |")
        out.append("|---|---|---|---|")
        for f in block.fields:
            kind = f"[{f.type}](#{_anchor(title, f.block)})" if f.block else f"`{_cell(f.type)}`"
            default = f"`{_cell(f.default)}`" if f.default else ""
            out.append(f"| `{f.name}` | {kind} | {default} | {_cell(f.doc)} |")
        out.append("")
    return "\n".join(out)


def undocumented(schema) -> list[str]:
    """Dotted paths of the dataclass fields that carry no description."""
    return [
        f"{b.path + '.' if b.path else ''}{f.name}"
        for b in blocks(schema)
        if b.is_dataclass
        for f in b.fields
        if not f.doc
    ]
