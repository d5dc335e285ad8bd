"""The scenario and campaign field references, rendered from the dataclasses at build time.

A page holding the line ``<!-- field-reference: module:Class title -->`` (title: the
root block's heading, e.g. ``scenario``) gets, in its place, a section per block of that
dataclass (quad_drake.config_reference), so the
reference lists exactly what the loader accepts.
"""

import importlib
import re

from quad_drake.config_reference import render_markdown

MARKER = re.compile(r"^<!-- field-reference: ([\w.]+):(\w+) (\w+) -->$", re.MULTILINE)


def _expand(app, docname, source):
    def table(match):
        schema = getattr(importlib.import_module(match.group(1)), match.group(2))
        return render_markdown(schema, match.group(3))

    source[0] = MARKER.sub(table, source[0])


def setup(app):
    app.connect("source-read", _expand)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
