"""Reads the package's plain-text docstrings as reStructuredText.

The docstrings are written for ``help()``: Google-style sections (Args:,
Returns:, Raises:; napoleon turns them into fields), ``name: text`` items whose
text wraps with a hanging indent, an indented list under a line ending in ``:``,
and ``|v|`` for a norm. reStructuredText reads a hanging indent as a block quote
and ``|v|`` as a substitution, so after napoleon (functions, classes
and modules) this hook joins wrapped lines to
their item, opens a block before an indented list, closes it before the text that
follows, and escapes the bars. Literal blocks (after ``::``) and directives
(``.. name::``, such as the systems' ``pydrake_system`` blocks) pass unchanged.
"""

import re

from sphinx.ext.napoleon import Config
from sphinx.ext.napoleon.docstring import GoogleDocstring


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _escape_bars(line: str) -> str:
    parts = line.split("``")
    for k in range(0, len(parts), 2):  # outside ``inline literals``
        parts[k] = re.sub(r"(?<!\\)\|", r"\\|", parts[k])
    return "``".join(parts)


TABLE_BORDER = re.compile(r"^\s*=+(\s+=+)+\s*$")


def _bullet(line: str) -> bool:
    return line.lstrip().startswith(("- ", "* "))


def normalise(lines: list[str]) -> list[str]:
    out: list[str] = []
    literal_indent = None  # the opener's indent while inside a literal block or directive
    bullets = False  # whether the current paragraph is a list
    table = False  # inside a simple table (its rows pass unchanged)
    for line in lines:
        if literal_indent is not None:
            if line.strip() and _indent(line) <= literal_indent:
                literal_indent = None
            else:
                out.append(line)
                continue
        if table or TABLE_BORDER.match(line):
            # A simple table ends at the first blank line after a border.
            if table and not line.strip() and out and TABLE_BORDER.match(out[-1]):
                table = False
            else:
                if not table and out and out[-1].strip():
                    out.append("")  # a table starts a block
                table = True
                out.append(line)
                continue
        if not line.strip():
            out.append(line)
            bullets = False
            continue
        prev = out[-1] if out else ""
        if prev.strip() and not prev.rstrip().endswith("::"):
            if _indent(line) > _indent(prev):
                if prev.rstrip().endswith(":"):
                    out.append("")  # an indented list under "Heading:"
                else:
                    out[-1] = prev.rstrip() + " " + _escape_bars(line.strip())
                    continue
            elif _indent(line) < _indent(prev):
                out.append("")  # the indented block ends
            elif bullets and not _bullet(line):
                out.append("")  # the list ends
                bullets = False
        stripped = line.strip()
        if stripped.endswith("::") or stripped.startswith(".. "):
            literal_indent = _indent(line)
            out.append(line if stripped.startswith(".. ") else _escape_bars(line))
            continue
        bullets = bullets or _bullet(line)
        out.append(_escape_bars(line))
    return out


def _process(app, what, name, obj, options, lines):
    if what in ("module", "class", "exception", "function", "method"):
        # Not for data and attributes: napoleon would read "text: more" as "type: text".
        lines[:] = GoogleDocstring(lines, _NAPOLEON, app, what, name, obj, options).lines()
    lines[:] = normalise(lines)


_NAPOLEON = Config(napoleon_use_param=True, napoleon_use_rtype=True)


def setup(app):
    app.connect("autodoc-process-docstring", _process)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
