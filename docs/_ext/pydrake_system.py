"""The ``.. pydrake_system::`` directive of the systems' docstrings, as Drake renders it.

The directive's body is YAML: ``name``, and the optional lists ``input_ports`` and
``output_ports``. HTML output draws the block: inputs on the left, outputs on the
right; other builders get the port lists as text. A malformed block is a build
error (the docs are built with warnings as errors), so a port list cannot rot.
"""

import html

import yaml
from docutils import nodes
from sphinx import addnodes
from sphinx.util.docutils import SphinxDirective

KEYS = {"name", "input_ports", "output_ports"}


class PydrakeSystem(SphinxDirective):
    has_content = True

    def run(self):
        text = "\n".join(self.content)
        try:
            spec = yaml.safe_load(text)
        except yaml.YAMLError as e:
            raise self.error(f"pydrake_system: malformed YAML: {e}") from None
        if not isinstance(spec, dict) or not isinstance(spec.get("name"), str):
            raise self.error(f"pydrake_system: needs a 'name' string, got {spec!r}")
        unknown = set(spec) - KEYS
        if unknown:
            raise self.error(f"pydrake_system: unknown keys {sorted(unknown)} in {spec['name']}")
        ports = {}
        for key in ("input_ports", "output_ports"):
            value = spec.get(key) or []
            if not isinstance(value, list) or not all(isinstance(p, str) for p in value):
                raise self.error(f"pydrake_system: {spec['name']}.{key} must be a list of names")
            ports[key] = value
        inputs = "".join(f"<li>{html.escape(p)} &rarr;</li>" for p in ports["input_ports"])
        outputs = "".join(f"<li>&rarr; {html.escape(p)}</li>" for p in ports["output_ports"])
        block = (
            '<table class="pydrake-system"><tr>'
            f'<td class="pydrake-system-in"><ul>{inputs}</ul></td>'
            f'<td class="pydrake-system-name">{html.escape(spec["name"])}</td>'
            f'<td class="pydrake-system-out"><ul>{outputs}</ul></td>'
            "</tr></table>"
        )
        plain = (
            f"{spec['name']}: inputs {', '.join(ports['input_ports']) or '-'}; "
            f"outputs {', '.join(ports['output_ports']) or '-'}"
        )
        return [
            nodes.raw("", block, format="html"),
            addnodes.only("", nodes.paragraph(text=plain), expr="not html"),
        ]


def setup(app):
    app.add_directive("pydrake_system", PydrakeSystem)
    app.add_css_file("pydrake_system.css")
    return {"parallel_read_safe": True, "parallel_write_safe": True}
