"""Package attributes imported on first use (PEP 562).

A package ``__init__`` that re-exports names from its modules would import
them all, and with them NumPy and Drake, whenever any of its modules is
imported, the command line's ``--help`` included. ``lazy_exports`` gives the
package a ``__getattr__`` that imports a name's module only when the name is
first read.
"""

import importlib

__all__ = ["lazy_exports"]


def lazy_exports(package: str, sources: dict[str, tuple[str, ...]]):
    """``(__getattr__, __dir__)`` for ``package``: ``sources`` maps a module to its names.

    Module names are relative to ``package`` (``"planner"`` for
    ``package.planner``).
    """
    origin = {name: module for module, names in sources.items() for name in names}

    def __getattr__(name):
        if name not in origin:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{origin[name]}"), name)
        setattr(importlib.import_module(package), name, value)
        return value

    def __dir__():
        return sorted(origin)

    return __getattr__, __dir__
