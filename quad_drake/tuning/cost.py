"""The tuning cost of a gain set: the terms and penalties documented in quad_drake.tuning.

cost_breakdown is a pure function of the flights' figures (testable on
hand-made numbers); evaluate_gains flies the flights and applies it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.tuning.config import Constraints, CostWeights, TuningConfig
from quad_drake.tuning.flights import COMBINED_PREFIX, FlightFigures, TuningFlights, known

__all__ = [
    "RMS_SCALE",
    "MAX_SCALE",
    "IAE_SCALE",
    "OVERSHOOT_SCALE",
    "TILT_SCALE",
    "SATURATION_SCALE",
    "CLEARANCE_SCALE",
    "Evaluation",
    "cost_breakdown",
    "evaluate_gains",
    "make_flights",
    "PENALTY_KINDS",
]

# The scales that make each term a number (see quad_drake.tuning).
RMS_SCALE = 1e-4  # m: mission RMS error of 0.1 mm costs weights.mission_rms
MAX_SCALE = 1e-3  # m: mission max error of 1 mm costs weights.mission_max
IAE_SCALE = 1.0  # s: IAE / step size of 1 s costs weights.step_iae
OVERSHOOT_SCALE = 0.01  # one percentage point of overshoot above the limit
TILT_SCALE = 1.0  # deg above the tilt limit
SATURATION_SCALE = 0.01  # one percentage point of saturated samples above the limit
CLEARANCE_SCALE = 0.01  # m (1 cm) of clearance below zero

#: Suffixes of the penalty terms in a breakdown (every other term is performance).
PENALTY_KINDS = ("overshoot", "tilt", "saturation", "collision", "failure")


def _hinge(value: float, limit: float) -> float:
    """How far ``value`` exceeds ``limit`` (0 when within it)."""
    return max(0.0, value - limit)


def cost_breakdown(
    figures: dict[str, FlightFigures],
    *,
    tilt_limit_deg: float,
    weights: CostWeights | None = None,
    constraints: Constraints | None = None,
) -> dict[str, float]:
    """The cost's terms for the flights' figures: name -> value (their sum is the cost).

    Keys are "<flight>_<term>": mission_rms, mission_max, <step>_iae for the
    performance terms, and <flight>_overshoot, _tilt, _saturation,
    mission_collision and <flight>_failure for the penalties, each zero
    exactly when its constraint holds. A combined-step flight ("combined<k>")
    has only its _tilt (limit tilt_limit_deg + constraints.combined_tilt_slack_deg)
    and _failure terms. A failed flight contributes its
    failure term only: weights.failure x (2 - stop_time / duration), finite
    and larger the earlier it stopped.
    """
    w = weights or CostWeights()
    c = constraints or Constraints()
    terms: dict[str, float] = {}
    for name, f in figures.items():
        mission = name == "mission"
        combined = name.startswith(COMBINED_PREFIX)
        if combined:
            keys = ["tilt", "failure"]
        else:
            keys = (
                (["rms", "max"] if mission else ["iae", "overshoot"])
                + ["tilt", "saturation"]
                + (["collision"] if mission else [])
                + ["failure"]
            )
        for key in keys:
            terms[f"{name}_{key}"] = 0.0
        if f.failed:
            terms[f"{name}_failure"] = w.failure * (2.0 - min(1.0, known(f.stop_time) / f.duration))
            continue
        if combined:
            terms[f"{name}_tilt"] = (
                w.tilt
                * _hinge(known(f.max_tilt_deg), tilt_limit_deg + c.combined_tilt_slack_deg)
                / TILT_SCALE
            )
            continue
        if mission:
            terms["mission_rms"] = w.mission_rms * known(f.rms_error_m) / RMS_SCALE
            terms["mission_max"] = w.mission_max * known(f.max_error_m) / MAX_SCALE
            if f.min_clearance_m is not None:
                terms["mission_collision"] = (
                    w.collision * _hinge(-f.min_clearance_m, 0.0) / CLEARANCE_SCALE
                )
            saturation_limit = c.max_mission_saturated_fraction
        else:
            terms[f"{name}_iae"] = w.step_iae * known(f.iae) / IAE_SCALE
            terms[f"{name}_overshoot"] = (
                w.overshoot * _hinge(known(f.overshoot), c.max_overshoot) / OVERSHOOT_SCALE
            )
            saturation_limit = c.max_step_saturated_fraction
        terms[f"{name}_tilt"] = w.tilt * _hinge(known(f.max_tilt_deg), tilt_limit_deg) / TILT_SCALE
        terms[f"{name}_saturation"] = (
            w.saturation * _hinge(known(f.saturated_fraction), saturation_limit) / SATURATION_SCALE
        )
    return terms


@dataclass
class Evaluation:
    """One gain set's cost, its terms and the flights' figures."""

    gains: BacksteppingGains
    cost: float
    breakdown: dict[str, float]
    figures: dict[str, FlightFigures]

    @property
    def penalty(self) -> float:
        """The penalties' sum (0 when every constraint holds)."""
        return sum(v for k, v in self.breakdown.items() if k.endswith(PENALTY_KINDS))

    @property
    def feasible(self) -> bool:
        """Whether every constraint holds (no penalty, no failed flight)."""
        return self.penalty == 0.0


def make_flights(config: TuningConfig) -> TuningFlights:
    """The flights ``config``'s cost flies (plans the mission: ~0.5 s)."""
    return TuningFlights(
        scenario=config.mission,
        vehicle=config.vehicle,
        step_duration=config.step_duration,
        position_step=config.position_step,
        yaw_step=math.radians(config.yaw_step_deg),
        yaw_step_flown=config.flies_yaw_step,
        combined_steps=config.combined_steps,
    )


def evaluate_gains(
    gains: BacksteppingGains,
    config: TuningConfig | None = None,
    *,
    flights: TuningFlights | None = None,
) -> Evaluation:
    """Flies ``gains`` on ``config``'s flights and returns its cost (quad_drake.tuning).

    flights: reuse a TuningFlights made by make_flights(config) (saves the planning).
    """
    config = (config or TuningConfig()).validate()
    flights = flights or make_flights(config)
    figures = flights.fly_all(gains)
    breakdown = cost_breakdown(
        figures,
        tilt_limit_deg=gains.tilt_limit_deg,
        weights=config.weights,
        constraints=config.constraints,
    )
    return Evaluation(
        gains=gains, cost=float(sum(breakdown.values())), breakdown=breakdown, figures=figures
    )
