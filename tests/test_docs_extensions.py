"""The documentation's reading of the package's plain-text docstrings (docs/_ext)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "docs" / "_ext"))

from plain_docstrings import normalise  # noqa: E402


def test_a_hanging_indent_joins_its_item_and_a_heading_opens_a_block():
    lines = [
        "config: the simulator's settings, wrapped",
        "    onto a second line.",
        "Fields:",
        "    mass: kg.",
        "Text after the list.",
    ]
    assert normalise(lines) == [
        "config: the simulator's settings, wrapped onto a second line.",
        "Fields:",
        "",
        "    mass: kg.",
        "",
        "Text after the list.",
    ]


def test_norm_bars_are_escaped_outside_inline_literals():
    assert normalise(["|v| <= max_speed, ``|a|`` stays"]) == ["\\|v\\| <= max_speed, ``|a|`` stays"]


def test_literal_blocks_directives_and_tables_pass_unchanged():
    literal = ["Layout::", "", "    x  |p|", "      continued", "", "After."]
    assert normalise(literal) == literal
    directive = [".. pydrake_system::", "", "    name: Plant", "    input_ports:", "    - u"]
    assert normalise(directive) == directive
    table = [
        "=====  ==========  ====",
        "index  meaning     unit",
        "=====  ==========  ====",
        "3-5    roll, yaw   rad",
        "         wrapped",
        "=====  ==========  ====",
        "",
        "Text.",
    ]
    assert normalise(table) == table
    assert normalise(["Rows:", *table])[:2] == ["Rows:", ""]


def test_a_list_ends_before_the_text_that_follows():
    assert normalise(["- one", "- two", "Then text."]) == ["- one", "- two", "", "Then text."]
