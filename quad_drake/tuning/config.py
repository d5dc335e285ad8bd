"""TuningConfig: what the gain tuning tunes, how it scores a gain set, and its budget.

The default TuningConfig() is the configuration the shipped gains
(quad_drake/gains/tuned.yaml) come from; the cost it describes is documented
in quad_drake.tuning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from quad_drake.config import (
    ConfigError,
    check_finite,
    check_integer,
    check_nonnegative,
    check_positive,
)
from quad_drake.controller.gains import BacksteppingGains
from quad_drake.scenario import bundled_scenario_names

__all__ = [
    "PARAMETERS",
    "DEFAULT_TUNED",
    "DEFAULT_BOUNDS",
    "METHODS",
    "CostWeights",
    "Constraints",
    "TuningConfig",
]

#: The free parameters the tuner can move, each setting one or more (tied)
#: BacksteppingGains fields to the same value: the name says which.
PARAMETERS: dict[str, tuple[str, ...]] = {
    "c1=c3": ("c1", "c3"),  # roll = pitch angle error gain [1/s]
    "c2=c4": ("c2", "c4"),  # roll = pitch rate error gain [1/s]
    "lambda1=lambda2": ("lambda1", "lambda2"),  # roll = pitch integral gain [1/s^2]
    "c5": ("c5",),  # yaw angle error gain [1/s]
    "c6": ("c6",),  # yaw rate error gain [1/s]
    "lambda3": ("lambda3",),  # yaw integral gain [1/s^2]
    "c7": ("c7",),  # z position error gain [1/s]
    "c8": ("c8",),  # z velocity error gain [1/s]
    "lambda4": ("lambda4",),  # z integral gain [1/s^2]
    "c9=c11": ("c9", "c11"),  # x = y position error gain [1/s]
    "c10=c12": ("c10", "c12"),  # x = y velocity error gain [1/s]
    "lambda5=lambda6": ("lambda5", "lambda6"),  # x = y integral gain [1/s^2]
}

#: Tuned by default: the position pairs and integral gains (x = y tied), the
#: roll = pitch pair and the yaw pair. The attitude and yaw integral gains keep
#: their values (they only act against torque disturbances, which no flight of
#: the cost has).
DEFAULT_TUNED = (
    "c7",
    "c8",
    "lambda4",
    "c9=c11",
    "c10=c12",
    "lambda5=lambda6",
    "c1=c3",
    "c2=c4",
    "c5",
    "c6",
)

#: Default search box per parameter, (low, high) [1/s or 1/s^2]. Attitude
#: gains above ~60 1/s make the loop stiff (many more integrator steps) for
#: little gain; the position gains' upper bounds are far beyond what the
#: tilt and rotor limits let a 1 m step use.
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "c1=c3": (5.0, 60.0),
    "c2=c4": (5.0, 60.0),
    "lambda1=lambda2": (0.05, 20.0),
    "c5": (1.0, 30.0),
    "c6": (1.0, 30.0),
    "lambda3": (0.05, 20.0),
    "c7": (0.5, 20.0),
    "c8": (0.5, 20.0),
    "lambda4": (0.05, 20.0),
    "c9=c11": (0.5, 20.0),
    "c10=c12": (0.5, 20.0),
    "lambda5=lambda6": (0.05, 20.0),
}

#: scipy.optimize.minimize methods the tuner runs (derivative-free, with bounds).
METHODS = ("nelder-mead", "powell")


@dataclass
class CostWeights:
    """Weights of the cost's terms (quad_drake.tuning documents each term and its scale)."""

    mission_rms: float = 1.0  # per 0.1 mm of RMS position error on the paper mission
    mission_max: float = 1.0  # per 1 mm of max position error on the paper mission
    step_iae: float = 1.0  # per 1 s of IAE / step size, for each step flight
    overshoot: float = 10.0  # per percentage point of overshoot above the limit
    tilt: float = 10.0  # per degree of tilt above the tilt limit, per flight
    saturation: float = 10.0  # per percentage point of saturated samples above the limit
    collision: float = 10.0  # per cm of the mission's clearance below zero
    failure: float = 1e5  # per flight that diverged or stalled (times 2 - t_stop / duration)

    def validate(self, *, name: str = "weights") -> CostWeights:
        for f in fields(self):
            check_nonnegative(name, f.name, getattr(self, f.name))
        return self


@dataclass
class Constraints:
    """Limits the cost's penalties enforce (a penalty is zero exactly when its limit holds)."""

    max_overshoot: float = 0.10  # [-] of the step size, on every step flight
    # [-] of the 10 ms samples with a rotor at its speed limit: on each step
    # flight (the default gains saturate 2.0-2.4 % of a 10 s step, at its start)
    # and on the paper mission (the default gains never saturate there).
    max_step_saturated_fraction: float = 0.05
    max_mission_saturated_fraction: float = 0.0
    # Tilt: every flight's max tilt must stay within the tuned gains'
    # tilt_limit_deg (the attitude-reference solver's limit on the command);
    # on the combined-step flights within tilt_limit_deg + this slack [deg]
    # (the flight envelope allows 3 deg: quad_drake.envelope.StepOutcome.holds).
    combined_tilt_slack_deg: float = 1.0

    def validate(self, *, name: str = "constraints") -> Constraints:
        for key in (
            "max_overshoot",
            "max_step_saturated_fraction",
            "max_mission_saturated_fraction",
        ):
            value = getattr(self, key)
            check_nonnegative(name, key, value)
            if value > 1:
                raise ConfigError(f"{name}.{key} = {value!r}: must be a fraction in [0, 1]")
        check_nonnegative(name, "combined_tilt_slack_deg", self.combined_tilt_slack_deg)
        return self


@dataclass
class TuningConfig:
    """A gain tuning run: what is tuned, within which bounds, the cost and the budget.

    The search runs in log-gain space from ``start``'s gains, with
    scipy.optimize.minimize (``method``), until ``max_evaluations`` cost
    evaluations have been made (each one flies the paper mission and the
    step flights); the best gain set evaluated is the result. ``seed``
    orients the initial simplex (Nelder-Mead) or the initial direction set
    (Powell): the same config gives the same gains and cost.
    """

    seed: int = 0  # numpy Generator seed of the initial search directions
    max_evaluations: int = 120  # cost evaluations (flight sets), the start included
    method: str = "nelder-mead"  # one of METHODS
    tuned: list[str] = field(default_factory=lambda: list(DEFAULT_TUNED))  # PARAMETERS keys
    # (low, high) per tuned parameter; parameters missing here use DEFAULT_BOUNDS.
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    initial_step: float = 0.5  # initial simplex / direction length in log-gain (x1.65)
    start: BacksteppingGains = field(default_factory=BacksteppingGains)  # start and fixed gains
    # The bundled mission flown by the cost; None: the vehicle's own paper forest
    # (quad_drake.airframes.missions: paper_forest scaled to its size; paper_forest itself
    # for OS4 and without a vehicle).
    scenario: str | None = None
    # The identified airframe (quad_drake.airframes.AIRFRAMES) every flight flies instead
    # of the scenario's vehicle; None: the scenario's own (OS4 for paper_forest).
    vehicle: str | None = None

    @property
    def mission(self) -> str:
        """The bundled scenario the cost flies (``scenario``, or the vehicle's own)."""
        if self.scenario is not None:
            return self.scenario
        if self.vehicle is None:
            return "paper_forest"
        from quad_drake.airframes.missions import mission_name

        return mission_name(self.vehicle)

    step_duration: float = 10.0  # s, each step flight
    position_step: float = 1.0  # m, the x and z steps from hover at (0, 0, 2) m
    yaw_step_deg: float = 45.0  # deg, the yaw step (flown when a yaw gain is tuned)
    # Combined steps from the same hover, step_duration each: (direction, size [m],
    # yaw step [deg]); the position reference jumps by size x direction / |direction|
    # and the yaw reference to the yaw step. They guard the flight envelope
    # (quad_drake.envelope): only their tilt (and failure) is scored. The first two
    # are where the gains tuned without them tilted most with a 30 deg yaw step
    # (43.9 deg at 2 m along x, 51.0 deg at 4 m along (1, -1, -1)); the third is
    # where the gains tuned with those two alone tilted most with a 90 deg yaw step
    # (38.9 deg at 4 m along x).
    combined_steps: list[tuple[tuple[float, float, float], float, float]] = field(
        default_factory=lambda: [
            ((1.0, 0.0, 0.0), 2.0, 30.0),
            ((1.0, -1.0, -1.0), 4.0, 30.0),
            ((1.0, 0.0, 0.0), 4.0, 90.0),
        ]
    )
    weights: CostWeights = field(default_factory=CostWeights)
    constraints: Constraints = field(default_factory=Constraints)

    def validate(self, *, name: str = "TuningConfig") -> TuningConfig:
        """Raises ConfigError naming the first bad field; returns self."""
        check_integer(name, "seed", self.seed)
        check_integer(name, "max_evaluations", self.max_evaluations, minimum=1)
        if self.method not in METHODS:
            raise ConfigError(
                f"{name}.method = {self.method!r}: valid methods are {', '.join(METHODS)}"
            )
        if not self.tuned:
            raise ConfigError(
                f"{name}.tuned = {self.tuned!r}: name at least one of {', '.join(PARAMETERS)}"
            )
        for key in self.tuned:
            if key not in PARAMETERS:
                raise ConfigError(
                    f"{name}.tuned: {key!r} is not a tunable parameter "
                    f"(valid: {', '.join(PARAMETERS)})"
                )
        if len(set(self.tuned)) != len(self.tuned):
            raise ConfigError(f"{name}.tuned = {self.tuned!r}: a parameter is named twice")
        for key, bound in self.bounds.items():
            if key not in PARAMETERS:
                raise ConfigError(
                    f"{name}.bounds: {key!r} is not a tunable parameter "
                    f"(valid: {', '.join(PARAMETERS)})"
                )
            if len(bound) != 2:
                raise ConfigError(f"{name}.bounds[{key!r}] = {bound!r}: must be (low, high)")
            check_positive(f"{name}.bounds[{key!r}]", "low", bound[0])
            check_finite(f"{name}.bounds[{key!r}]", "high", bound[1])
            if not bound[0] < bound[1]:
                raise ConfigError(f"{name}.bounds[{key!r}] = {tuple(bound)!r}: low must be < high")
        check_positive(name, "initial_step", self.initial_step)
        try:
            self.start.validate()
        except ConfigError as e:
            raise ConfigError(f"{name}.start: {e}") from None
        for key in self.tuned:
            low, high = self.bounds_of(key)
            value = getattr(self.start, PARAMETERS[key][0])
            if not low <= value <= high:
                raise ConfigError(
                    f"{name}.start.{PARAMETERS[key][0]} = {value!r}: outside "
                    f"the bounds of {key!r} ({low:g}, {high:g})"
                )
        if self.vehicle is not None:
            from quad_drake.airframes import AIRFRAMES

            if self.vehicle not in AIRFRAMES:
                raise ConfigError(
                    f"{name}.vehicle = {self.vehicle!r}: unknown airframe "
                    f"(airframes: {', '.join(AIRFRAMES)})"
                )
        if self.mission not in bundled_scenario_names():
            raise ConfigError(
                f"{name}.scenario = {self.mission!r}: not a bundled scenario "
                f"(have: {', '.join(bundled_scenario_names())})"
            )
        check_positive(name, "step_duration", self.step_duration)
        check_positive(name, "position_step", self.position_step)
        check_positive(name, "yaw_step_deg", self.yaw_step_deg)
        if self.yaw_step_deg >= 180:
            raise ConfigError(f"{name}.yaw_step_deg = {self.yaw_step_deg!r}: must be < 180")
        for k, step in enumerate(self.combined_steps):
            label = f"{name}.combined_steps[{k}]"
            try:
                given, size, yaw_deg = step
                direction = [float(v) for v in given]
            except (TypeError, ValueError):
                raise ConfigError(
                    f"{label} = {step!r}: must be ((dx, dy, dz), size_m, yaw_step_deg)"
                ) from None
            if (
                len(direction) != 3
                or not all(math.isfinite(v) for v in direction)
                or not any(direction)
            ):
                raise ConfigError(
                    f"{label} = {step!r}: the direction must be 3 finite numbers, not all zero"
                )
            check_positive(label, "size", size)
            check_finite(label, "yaw_step_deg", yaw_deg)
            if abs(yaw_deg) >= 180:
                raise ConfigError(f"{label}.yaw_step_deg = {yaw_deg!r}: must be within (-180, 180)")
        self.weights.validate(name=f"{name}.weights")
        self.constraints.validate(name=f"{name}.constraints")
        return self

    def bounds_of(self, key: str) -> tuple[float, float]:
        """(low, high) of parameter ``key`` [1/s or 1/s^2]."""
        low, high = self.bounds.get(key, DEFAULT_BOUNDS[key])
        return float(low), float(high)

    @property
    def flies_yaw_step(self) -> bool:
        """Whether the cost flies the yaw step (it scores only the yaw gains)."""
        return any(k in self.tuned for k in ("c5", "c6", "lambda3"))
