"""The diagram as a graph: Graphviz DOT from Drake, SVG when Graphviz's `dot` exists."""

import shutil
import subprocess
from pathlib import Path

from quad_drake.atomic import atomic_path, write_text_atomic

__all__ = ["write_diagram_graph", "dot_available"]


def dot_available() -> bool:
    """Whether Graphviz's ``dot`` is on the PATH."""
    return shutil.which("dot") is not None


def write_diagram_graph(system, out_dir, name: str, *, max_depth: int = 1) -> dict[str, Path]:
    """Writes ``name.dot`` (System.GetGraphvizString) and, with Graphviz, ``name.svg``.

    max_depth: how many levels of subdiagrams to expand (1: the children of
    ``system`` as boxes; larger values open the controller subdiagram too).
    Returns the paths written, keyed by "dot" and "svg".
    """
    out = Path(out_dir)
    dot_text = system.GetGraphvizString(max_depth=max_depth)
    written = {"dot": out / f"{name}.dot"}
    write_text_atomic(written["dot"], dot_text)
    if dot_available():
        svg = out / f"{name}.svg"
        with atomic_path(svg) as tmp:
            subprocess.run(["dot", "-Tsvg", "-o", tmp], input=dot_text.encode(),
                           check=True, capture_output=True, timeout=60)
        written["svg"] = svg
    return written
