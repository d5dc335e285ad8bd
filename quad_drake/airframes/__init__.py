"""The library of identified airframes: one YAML file of QuadrotorParams fields per vehicle.

Each file cites every number it holds (a paper, a datasheet, or a peer's
identified file); docs/equations.md §12 and the user guide's airframes page
(docs/guide/airframes.md) tabulate them. Load one with ``QuadrotorParams.airframe(name)`` or
``load_airframe(name)``; a scenario selects one with ``vehicle: NAME`` or
overrides some of its fields with ``vehicle: {airframe: NAME, mass: ...}``, and
``quad-drake fly --vehicle NAME`` / ``quad-drake tune --vehicle NAME`` fly it.
"""

from __future__ import annotations

import copy
import functools
from pathlib import Path

from quad_drake.config import ConfigError

__all__ = ["AIRFRAME_DIR", "AIRFRAMES", "airframe_path", "load_airframe", "airframe_name"]

#: The folder of the airframe files (package data).
AIRFRAME_DIR = Path(__file__).resolve().parent
#: The airframes' names: their files' names without ".yaml", sorted.
AIRFRAMES: tuple[str, ...] = tuple(sorted(p.stem for p in AIRFRAME_DIR.glob("*.yaml")))


def _unknown(name) -> ConfigError:
    return ConfigError(f"unknown airframe {name!r} (airframes: {', '.join(AIRFRAMES)})")


def airframe_path(name: str) -> Path:
    """The file of airframe ``name`` (one of AIRFRAMES); ConfigError listing them otherwise."""
    if not isinstance(name, str) or name not in AIRFRAMES:
        raise _unknown(name)
    return AIRFRAME_DIR / f"{name}.yaml"


@functools.cache
def _loaded(name: str):
    from quad_drake.params import QuadrotorParams

    return QuadrotorParams.from_yaml(airframe_path(name))


def load_airframe(name: str):
    """Airframe ``name``'s QuadrotorParams, validated (a new object on every call)."""
    airframe_path(name)
    return copy.deepcopy(_loaded(name))


def airframe_name(params) -> str | None:
    """The name of the airframe ``params`` equals field for field, or None (a custom vehicle)."""
    for name in AIRFRAMES:
        if _loaded(name) == params:
            return name
    return None
