"""Bounds on the work a run may ask for, so that no input runs for hours without a word.

Each limit caps a quantity the run cannot avoid computing. Scenario.validate
checks lower bounds of them before anything is planned (a scenario that
fails would only fail later, or run for hours); the planners check the
actual values before the work that grows with them.

* MAX_OBSTACLES: every exact clearance query compares each point with each
  obstacle (quad_drake.planning.world), and a flight's clearance check covers
  sample every 10 ms: at 1000 obstacles a 50 s flight is 5e6 point-obstacle
  pairs (measured: 1e7 pairs in 18 s on a loaded 2-core machine).
* MAX_FLIGHT_DURATION_S: reference plus hold. Any rest-to-rest reference
  over a distance D with |acceleration| <= a and |velocity| <= v lasts at
  least max(D / v, 2 sqrt(D / a)) (:func:`min_reference_duration`).
* MAX_CLEARANCE_SAMPLES: chords of a min-snap clearance check (duration /
  min_snap.clearance_period).
* MAX_LOG_SAMPLES: samples a flight logs (duration / output.log_period).

The grid's cell limit is quad_drake.planning.planner.MAX_GRID_CELLS.
"""

from __future__ import annotations

import math

from quad_drake.config import ConfigError

__all__ = [
    "MAX_OBSTACLES",
    "MAX_FLIGHT_DURATION_S",
    "MAX_CLEARANCE_SAMPLES",
    "MAX_LOG_SAMPLES",
    "MAX_SENSOR_RATE_HZ",
    "min_reference_duration",
    "check_obstacle_count",
    "check_reference_duration",
    "check_clearance_samples",
]

#: Obstacles (trees + boxes) of a world.
MAX_OBSTACLES = 1000
#: s, longest flight (reference + hold at the goal): longer than any battery lasts.
MAX_FLIGHT_DURATION_S = 3600.0
#: Chords of a min-snap trajectory's clearance check (0.01 s over 10^4 s).
MAX_CLEARANCE_SAMPLES = 1e6
#: Logged samples per flight (1-2.5 GB of logs and their copies); longer runs are
#: almost certainly a mistake in the scenario (a tiny speed or log period).
MAX_LOG_SAMPLES = 5e6
#: Hz, fastest sensor sampling: each sample is a discrete update that ends an integrator
#: step (MEMS IMUs sample at up to a few kHz, optical mocap at up to ~2 kHz).
MAX_SENSOR_RATE_HZ = 10000.0


def min_reference_duration(distance: float, speed: float, acceleration: float) -> float:
    """s, least duration of a rest-to-rest motion over ``distance`` [m].

    With |v| <= ``speed`` [m/s] it takes at least distance / speed; with
    |a| <= ``acceleration`` [m/s^2] at least 2 sqrt(distance / acceleration),
    the bang-bang motion (accelerate for half the time, brake for the other
    half covers a T^2 / 4).
    """
    return max(distance / speed, 2.0 * math.sqrt(distance / acceleration))


def check_obstacle_count(trees: int, boxes: int, *, name: str) -> None:
    """ConfigError naming ``name`` when trees + boxes exceed MAX_OBSTACLES."""
    if trees + boxes > MAX_OBSTACLES:
        raise ConfigError(
            f"{name}: {trees} trees and {boxes} boxes = {trees + boxes} obstacles, above the "
            f"limit of {MAX_OBSTACLES}: every clearance check compares each point of a path "
            f"with each obstacle"
        )


def check_reference_duration(duration: float, *, what: str, cause: str) -> None:
    """ConfigError when a reference of ``duration`` [s] exceeds MAX_FLIGHT_DURATION_S.

    ``what``: the reference ("the quintic reference"); ``cause``: the
    settings that make it that long ("trajectory.max_acceleration = ...").
    """
    if not duration <= MAX_FLIGHT_DURATION_S:
        raise ConfigError(
            f"{cause}: {what} would last {duration:.4g} s, above the limit of "
            f"{MAX_FLIGHT_DURATION_S:g} s of flight"
        )


def check_clearance_samples(
    samples: float, *, period: float, duration: float, name: str = "min_snap.clearance_period"
) -> None:
    """ConfigError when a clearance check needs more than MAX_CLEARANCE_SAMPLES chords."""
    if samples > MAX_CLEARANCE_SAMPLES:
        raise ConfigError(
            f"{name} = {period!r} s: checking the clearance of {duration:.4g} s of reference "
            f"takes {samples:.3g} samples, above the limit of {MAX_CLEARANCE_SAMPLES:.0e}: "
            f"use a longer period"
        )
