"""The flights the tuning cost scores a gain set on, and their figures.

The paper mission (planned once, flown with each gain set) and step responses
from hover, all with the fused backend (quad_drake.fused) and the scenario's
simulator settings. The watchdog keeps only its deterministic limits, so a
gain set gets the same verdict on a loaded machine as on an idle one.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from quad_drake.controller.attitude import wrap_angle
from quad_drake.controller.gains import BacksteppingGains
from quad_drake.mission import build_mission_diagram, compute_metrics, plan_mission
from quad_drake.params import QuadrotorParams
from quad_drake.scenario import ResolvedScenario, bundled_scenario_path, load_scenario
from quad_drake.simulation import (
    SimulationError,
    Watchdog,
    add_tracking_loop,
    constant_reference,
    simulate,
)

__all__ = [
    "HOVER",
    "STEP_AXES",
    "COMBINED_PREFIX",
    "FlightFigures",
    "TuningFlights",
    "saturated_fraction",
    "step_figures",
]

#: m, where every step flight starts, at rest and level, and its reference before the step.
HOVER = (0.0, 0.0, 2.0)
#: Step flights: name -> index of the stepped state (x, z position; yaw).
STEP_AXES = {"x_step": 0, "z_step": 2, "yaw_step": 5}
#: Names of the combined-step flights: "combined1", "combined2", ... (TuningConfig.combined_steps
#: order).
COMBINED_PREFIX = "combined"
#: m: a flight leaving the box of its reference +- this counts as diverged
#: (the slack fly() gives the mission beyond its map).
SLACK = 5.0
#: The watchdog without its wall-time test: the verdict depends on the integrator only.
DETERMINISTIC_WATCHDOG = Watchdog(max_wall_per_sim_second=math.inf)


@dataclass
class FlightFigures:
    """What the cost reads from one flight (None where a figure does not apply)."""

    name: str  # "mission", "x_step", "z_step", "yaw_step" or "combined<k>"
    duration: float  # s, simulated time asked for
    failed: bool = False  # diverged or stalled (SimulationError)
    stop_time: float | None = None  # s, when a failed flight stopped
    reason: str | None = None  # the SimulationError message
    max_tilt_deg: float | None = None  # deg, max angle between body z and world z
    saturated_fraction: float | None = None  # [-] of samples with a rotor at a limit
    # Step flights: the stepped coordinate's overshoot [-] of the step size and
    # IAE / step size [s] (position steps: of |p - p_d|; yaw step: of |yaw - yaw_d|).
    overshoot: float | None = None
    iae: float | None = None
    # The mission: compute_metrics' figures [m].
    max_error_m: float | None = None
    rms_error_m: float | None = None
    min_clearance_m: float | None = None
    # Combined steps: the final sample's |p - p_d| [m] and |yaw - yaw_d| [deg]
    # (reported, not scored).
    final_position_error_m: float | None = None
    final_yaw_error_deg: float | None = None


def known(figure: float | None) -> float:
    """A FlightFigures figure its flight has (its kind's, or a failed flight's stop_time)."""
    assert figure is not None, "a figure this flight does not have"
    return figure


def saturated_fraction(rotor_speeds: np.ndarray, params: QuadrotorParams) -> float:
    """Fraction of samples with a commanded rotor speed at a limit (compute_metrics' rule)."""
    w = np.asarray(rotor_speeds)
    at_limit = np.any(
        (w <= params.min_rotor_speed + 1e-9) | (w >= params.max_rotor_speed - 1e-9), axis=0
    )
    return float(np.mean(at_limit))


def step_figures(
    name: str,
    time: np.ndarray,
    state: np.ndarray,
    reference: np.ndarray,
    yaw_reference: float,
    size: float,
) -> dict:
    """Overshoot [-] and IAE / size [s] of a step flight from its 10 ms samples.

    state (12, N), reference (9, N): the logs; size: the step [m or rad]
    along STEP_AXES[name], from the first sample's value.
    """
    index = STEP_AXES[name]
    signal = state[index] - state[index, 0]
    if index < 3:
        error = np.linalg.norm(state[:3] - reference[:3], axis=0)
    else:
        error = np.abs(state[5] - yaw_reference)
    return {
        "overshoot": float((signal.max() - size) / size),
        "iae": float(np.trapezoid(error, time) / size),
    }


class TuningFlights:
    """Flies a gain set on the cost's flights; the mission is planned once, here.

    scenario: a bundled scenario name (e.g. "paper_forest"); it is flown
    with backend "fused" and the gains under test as its controller.
    vehicle: an airframe name (quad_drake.airframes) every flight flies instead of the
    scenario's vehicle; None: the scenario's.
    """

    def __init__(
        self,
        *,
        scenario: str = "paper_forest",
        vehicle: str | None = None,
        step_duration: float = 10.0,
        position_step: float = 1.0,
        yaw_step: float = math.radians(45.0),
        yaw_step_flown: bool = True,
        combined_steps=(),
    ):
        base = load_scenario(bundled_scenario_path(scenario))
        base.backend = "fused"
        if vehicle is not None:
            base.vehicle = QuadrotorParams.airframe(vehicle)
        self.scenario: ResolvedScenario = base.resolved()
        plan, trajectory = plan_mission(self.scenario)
        assert plan is not None and trajectory is not None  # a bundled offline mission
        self.plan, self.trajectory = plan, trajectory
        self.step_duration = float(step_duration)
        self.steps = {"x_step": position_step, "z_step": position_step}
        if yaw_step_flown:
            self.steps["yaw_step"] = yaw_step
        # combined_steps: ((dx, dy, dz), size [m], yaw step [deg]) each;
        # self.combined: name -> (position step [m] as a 3-vector, yaw step [rad])
        self.combined: dict[str, tuple[np.ndarray, float]] = {}
        for k, (direction, size, yaw_deg) in enumerate(combined_steps):
            direction = np.asarray(direction, float)
            self.combined[f"{COMBINED_PREFIX}{k + 1}"] = (
                float(size) * direction / np.linalg.norm(direction),
                math.radians(yaw_deg),
            )

    @property
    def names(self) -> tuple[str, ...]:
        """The flights, in the order fly_all flies them."""
        return ("mission", *self.steps, *self.combined)

    def fly_all(self, gains: BacksteppingGains) -> dict[str, FlightFigures]:
        """Every flight's figures for ``gains`` (validated)."""
        gains.validate()
        figures = {"mission": self.fly_mission(gains)}
        for name in self.steps:
            figures[name] = self.fly_step(name, gains)
        for name in self.combined:
            figures[name] = self.fly_combined(name, gains)
        return figures

    def fly_mission(self, gains: BacksteppingGains) -> FlightFigures:
        """The paper mission with ``gains``: as mission.fly() flies it, without replanning."""
        scenario = copy.copy(self.scenario)
        scenario.controller = gains
        mission = build_mission_diagram(scenario, plan=self.plan, trajectory=self.trajectory)
        x0 = np.zeros(12)
        x0[:3] = scenario.start
        x0[5] = scenario.yaw
        bounds = (
            np.asarray(scenario.world.bounds.min) - SLACK,
            np.asarray(scenario.world.bounds.max) + SLACK,
        )
        figures = FlightFigures(name="mission", duration=mission.duration)
        try:
            logs, stats = simulate(
                mission.diagram,
                mission.loop,
                duration=mission.duration,
                config=scenario.simulator,
                initial_state=x0,
                bounds=bounds,
                breakpoints=mission.loop.breakpoints,
                watchdog=DETERMINISTIC_WATCHDOG,
            )
        except SimulationError as e:
            return _failed(figures, e)
        m = compute_metrics(scenario, self.plan, self.trajectory, logs, stats)
        figures.max_tilt_deg = m["max_tilt_deg"]
        figures.saturated_fraction = m["saturated_fraction"]
        figures.max_error_m = m["max_position_error_m"]
        figures.rms_error_m = m["rms_position_error_m"]
        figures.min_clearance_m = m["min_clearance_m"]
        return figures

    def fly_step(self, name: str, gains: BacksteppingGains) -> FlightFigures:
        """A step from rest at HOVER: +size along x or z [m], or the yaw reference to size [rad]."""
        size = self.steps[name]
        index = STEP_AXES[name]
        goal = np.array(HOVER, float)
        yaw = 0.0
        if index < 3:
            goal[index] += size
        else:
            yaw = size
        figures, logs = self._fly_step_figures(name, goal, yaw, gains)
        if logs is not None:
            step = step_figures(name, logs.time, logs.state, logs.reference, yaw, size)
            figures.overshoot, figures.iae = step["overshoot"], step["iae"]
        return figures

    def fly_combined(self, name: str, gains: BacksteppingGains) -> FlightFigures:
        """A combined step from rest at HOVER: the position reference jumps by
        self.combined[name][0] [m] and the yaw reference to self.combined[name][1] [rad]."""
        step, yaw = self.combined[name]
        goal = np.asarray(HOVER, float) + step
        figures, logs = self._fly_step_figures(name, goal, yaw, gains)
        if logs is not None:
            final = logs.state[:, -1]
            figures.final_position_error_m = float(np.linalg.norm(final[:3] - goal))
            figures.final_yaw_error_deg = abs(math.degrees(wrap_angle(final[5] - yaw)))
        return figures

    def _fly_step_figures(self, name: str, goal: np.ndarray, yaw: float, gains: BacksteppingGains):
        """(figures, logs) of a flight from HOVER to (goal, yaw) with its tilt and saturation
        filled in; logs is None when the flight failed (figures then say so)."""
        figures = FlightFigures(name=name, duration=self.step_duration)
        try:
            logs = self._fly_from_hover(goal, yaw, gains)
        except SimulationError as e:
            return _failed(figures, e), None
        figures.max_tilt_deg = float(logs.tilt_deg.max())
        figures.saturated_fraction = saturated_fraction(logs.rotor_speeds, self.scenario.vehicle)
        return figures, logs

    def _fly_from_hover(self, goal: np.ndarray, yaw: float, gains: BacksteppingGains):
        """Logs of step_duration s from rest, level, yaw 0 at HOVER towards the constant
        reference (goal [m], yaw [rad]); raises SimulationError if it diverges or stalls."""
        start = np.zeros(12)
        start[:3] = HOVER
        builder = DiagramBuilder()
        loop = add_tracking_loop(
            builder,
            trajectory=constant_reference(goal, self.step_duration),
            yaw=yaw,
            params=self.scenario.vehicle,
            gains=gains,
            plant_params=self.scenario.simulated_vehicle,
            aero=self.scenario.aero.enabled,
            model=self.scenario.plant_model,
            backend="fused",
        )
        diagram = builder.Build()
        logs, _ = simulate(
            diagram,
            loop,
            duration=self.step_duration,
            config=self.scenario.simulator,
            initial_state=start,
            bounds=(np.minimum(start[:3], goal) - SLACK, np.maximum(start[:3], goal) + SLACK),
            watchdog=DETERMINISTIC_WATCHDOG,
        )
        return logs


def _failed(figures: FlightFigures, error: SimulationError) -> FlightFigures:
    figures.failed = True
    times = error.logs.time if error.logs is not None else np.zeros(0)
    figures.stop_time = float(times[-1]) if len(times) else 0.0
    figures.reason = str(error)
    return figures
