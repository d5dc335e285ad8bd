"""The diagram as a graph: Graphviz DOT from Drake, SVG when Graphviz's `dot` exists."""

import re
import shutil
import subprocess
from pathlib import Path

from quad_drake.atomic import atomic_path, write_text_atomic

__all__ = ["write_diagram_graph", "dot_available", "canonical_dot"]


def dot_available() -> bool:
    """Whether Graphviz's ``dot`` is on the PATH."""
    return shutil.which("dot") is not None


def canonical_dot(text: str) -> str:
    """``text`` with Drake's system ids renumbered 0, 1, 2... and its edges sorted.

    GetGraphvizString names nodes and clusters by system id (s12, _18,
    cluster18diagram), a process-wide counter, so the same diagram built
    after other systems gets other ids; and it lists edges in the order of a
    map keyed by memory addresses. Renumbered (in order of appearance) and
    with each run of edge lines sorted, one diagram gives one text.
    """
    ids: dict[str, str] = {}

    def renumber(match):
        return match.group(1) + ids.setdefault(match.group(2), str(len(ids)))

    lines = re.sub(r"(?<![A-Za-z0-9_])(s|_|clusters|cluster)(\d+)", renumber, text).split("\n")
    out, edges = [], []
    for line in lines + [None]:
        if line is not None and " -> " in line:
            edges.append(line)
            continue
        out += sorted(edges)
        edges = []
        if line is not None:
            out.append(line)
    return "\n".join(out)


def write_diagram_graph(system, out_dir, name: str, *, max_depth: int = 1) -> dict[str, Path]:
    """Writes ``name.dot`` (System.GetGraphvizString) and, with Graphviz, ``name.svg``.

    max_depth: how many levels of subdiagrams to expand (1: the children of
    ``system`` as boxes; larger values open the controller subdiagram too).
    Returns the paths written, keyed by "dot" and "svg".
    """
    out = Path(out_dir)
    dot_text = canonical_dot(system.GetGraphvizString(max_depth=max_depth))
    written = {"dot": out / f"{name}.dot"}
    write_text_atomic(written["dot"], dot_text)
    if dot_available():
        svg = out / f"{name}.svg"
        with atomic_path(svg) as tmp:
            subprocess.run(
                ["dot", "-Tsvg", "-o", tmp],
                input=dot_text.encode(),
                check=True,
                capture_output=True,
                timeout=60,
            )
        written["svg"] = svg
    return written
