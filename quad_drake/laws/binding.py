"""One source per law, evaluated on three kinds of scalar.

A law is a plain function of scalars and sequences that calls its math
through the module-level name ``sm`` (sm.sin, sm.min, ...) and other laws
by name. It is written once, in this package, and ``bind`` makes it run:

- ``"drake"``: ``sm`` is pydrake.math, for AutoDiffXd and symbolic
  Expression (the modular LeafSystems' scalar conversions, Linearize), and
  floats;
- ``"numba"``: ``sm`` is quad_drake.laws.numba_math and the function is
  compiled with numba (float64), the fast path of the fused and batched
  systems and of the modular systems' float instances.

Binding re-creates the function from its own code object with other
globals (``sm`` and every law it calls replaced by their bound versions),
so nothing is transcribed: a law changed here changes every backend.
"""

from __future__ import annotations

import hashlib
import os
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

__all__ = ["law", "bind", "target_for", "warm_up", "TARGETS", "numba_cache_dir"]

TARGETS = ("drake", "numba")
_LAWS: dict[str, Callable[..., Any]] = {}
_BOUND: dict[tuple[str, str], object] = {}
_MATH: dict[str, object] = {}

F = TypeVar("F", bound=Callable[..., Any])


def law(function: F) -> F:
    """Registers ``function`` as a law (returned unchanged; its ``sm`` is pydrake.math)."""
    key = f"{function.__module__}.{function.__qualname__}"
    _LAWS[key] = function
    function.__law_key__ = key  # type: ignore[attr-defined]  # the mark bind() looks for
    return function


def target_for(T) -> str:
    """The target a system of scalar type T binds its laws to: compiled for float."""
    return "numba" if T is float else "drake"


def _math(target: str) -> object:
    if target not in _MATH:
        m: object
        if target == "drake":
            from quad_drake.scalar_math import DRAKE_MATH as m
        else:
            from quad_drake.laws import numba_math as m
        _MATH[target] = m
    return _MATH[target]


def numba_cache_dir() -> Path:
    """Where the compiled laws are cached: one folder per version of the laws' source.

    numba's own cache keys a function by its file alone, so a change in a law
    it calls would reuse stale machine code; hashing every law file avoids that.
    """
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    root = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "quad_drake"
    )
    return Path(root) / f"laws-{digest.hexdigest()[:16]}"


def _compile(function):
    import numba

    folder = str(numba_cache_dir())
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = folder
    try:
        return numba.njit(cache=True, error_model="numpy")(function)
    finally:
        numba.config.CACHE_DIR = previous


def bind(function, target: str):
    """``function`` (a law) with ``sm`` and its callee laws bound to ``target`` (TARGETS)."""
    if target not in TARGETS:
        raise ValueError(f"law target = {target!r}: valid targets are {', '.join(TARGETS)}")
    key = (function.__law_key__, target)
    if key in _BOUND:
        return _BOUND[key]
    names = dict(function.__globals__)
    names["sm"] = _math(target)
    for name in function.__code__.co_names:
        callee = names.get(name)
        if getattr(callee, "__law_key__", None) is not None and callee is not function:
            names[name] = bind(callee, target)
    bound = types.FunctionType(
        function.__code__, names, function.__name__, function.__defaults__, function.__closure__
    )
    bound.__doc__ = function.__doc__
    if target == "numba":
        bound = _compile(bound)
    _BOUND[key] = bound
    return bound


def warm_up(bound, *example_arguments) -> None:
    """Compiles (or loads from the cache) a numba-bound law for these argument types now.

    Called by a system at construction: a first compile inside a simulation
    would spend seconds of its wall time (and trip the stall watchdog).
    Nothing to do for the other targets.
    """
    if hasattr(bound, "py_func"):
        bound(*example_arguments)
