"""Flight envelope: combined position and yaw steps from hover.

A step is the hardest thing a constant reference can ask: the vehicle hovers
at ``hover``, level, with zero integrals, and the reference jumps by
``position_step`` [m] and ``yaw_step`` [rad] at t = 0. ``fly_combined_step``
flies one; ``envelope_rows`` sweeps step sizes, yaw steps and directions and
reports, per (size, yaw) cell, the worst case. The envelope table of
docs/results.md comes from ``examples/flight_envelope.py``, which calls it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

from quad_drake.controller import BacksteppingGains
from quad_drake.controller.attitude import wrap_angle
from quad_drake.controller.select import ControllerChoice
from quad_drake.disturbances import Disturbances, MotorConfig
from quad_drake.params import QuadrotorParams
from quad_drake.simulation import (
    SimulationError,
    TrackingLogs,
    constant_reference,
    simulate_tracking,
)

__all__ = ["StepOutcome", "fly_combined_step", "envelope_rows", "ENVELOPE_DIRECTIONS"]

#: Unit directions the envelope sweep tries for every step size: the axes,
#: horizontal and vertical diagonals, and the space diagonals up and down.
ENVELOPE_DIRECTIONS = tuple(
    np.asarray(d, float) / np.linalg.norm(d)
    for d in (
        (1, 0, 0),
        (0, 1, 0),
        (0, 0, 1),
        (0, 0, -1),
        (1, 1, 0),
        (-1, 1, 0),
        (1, 0, 1),
        (1, 1, 1),
        (1, -1, -1),
    )
)


@dataclass
class StepOutcome:
    """What a combined step did (angles in deg, lengths in m)."""

    position_step: tuple[float, float, float]
    yaw_step_deg: float
    max_tilt_deg: float
    final_position_error_m: float
    final_yaw_error_deg: float
    failure: str | None  # why the simulation stopped early, or None
    logs: TrackingLogs

    def holds(
        self,
        *,
        tilt_limit_deg: float,
        tilt_slack_deg: float = 3.0,
        position_tolerance_m: float = 0.01,
        yaw_tolerance_deg: float = 1.0,
    ) -> bool:
        """Converged within the tolerances, and the tilt stayed within limit + slack."""
        return (
            self.failure is None
            and self.max_tilt_deg <= tilt_limit_deg + tilt_slack_deg
            and self.final_position_error_m < position_tolerance_m
            and self.final_yaw_error_deg < yaw_tolerance_deg
        )


def fly_combined_step(
    position_step,
    yaw_step: float,
    *,
    params: QuadrotorParams | None = None,
    gains: BacksteppingGains | None = None,
    duration: float = 20.0,
    hover=(0.0, 0.0, 5.0),
    config: SimulatorConfig | None = None,
    log_period: float = 0.01,
    controller: ControllerChoice | None = None,
    motor_time_constant: float = 0.0,
    backend: str = "modular",
) -> StepOutcome:
    """From hover at ``hover`` [m], yaw 0, step the reference by ``position_step``
    [m] and ``yaw_step`` [rad]; fly ``duration`` [s] (RK3, accuracy 1e-4 by default).

    controller: a peer controller to fly instead of the integral backstepping
    one with ``gains`` (quad_drake.controller.select); motor_time_constant [s] > 0:
    the rotors lag the commands by it (starting at the hover speed); backend: the
    tracking loop's (add_tracking_loop).

    The final errors are those of the last logged sample. A run the
    simulation stops (divergence, stall) has ``failure`` set and the errors
    of its last sample.
    """
    hover = np.asarray(hover, float)
    target = hover + np.asarray(position_step, float)
    x0 = np.zeros(12)
    x0[:3] = hover
    config = config or SimulatorConfig(
        integration_scheme="runge_kutta3", accuracy=1e-4, max_step_size=0.05
    )
    failure = None
    peer = (
        controller.build(params or QuadrotorParams())
        if controller is not None and not controller.is_backstepping
        else None
    )
    disturbances = Disturbances(motor=MotorConfig(time_constant=motor_time_constant))
    try:
        logs = simulate_tracking(
            constant_reference(target, duration),
            duration=duration,
            yaw=yaw_step,
            params=params,
            gains=gains,
            initial_state=x0,
            config=config,
            log_period=log_period,
            controller=peer,
            disturbances=disturbances,
            backend=backend,
        )
    except SimulationError as e:
        logs, failure = e.logs, str(e)
    final = logs.state[:, -1]
    yaw_error = wrap_angle(final[5] - yaw_step)
    return StepOutcome(
        position_step=cast("tuple[float, float, float]", tuple(float(v) for v in position_step)),
        yaw_step_deg=math.degrees(yaw_step),
        max_tilt_deg=float(logs.tilt_deg.max()),
        final_position_error_m=float(np.linalg.norm(final[:3] - target)),
        final_yaw_error_deg=abs(math.degrees(yaw_error)),
        failure=failure,
        logs=logs,
    )


def _cell(args):
    size, yaw_deg, direction, gains, duration, controller, params, config, tau, backend = args
    out = fly_combined_step(
        size * direction,
        math.radians(yaw_deg),
        params=params,
        gains=gains,
        duration=duration,
        controller=controller,
        config=config,
        motor_time_constant=tau,
        backend=backend,
    )
    out.logs = None  # the sweep keeps only the figures (and pickles small)
    return out


def envelope_rows(
    gains: BacksteppingGains,
    *,
    sizes,
    yaw_steps_deg,
    directions=ENVELOPE_DIRECTIONS,
    duration: float = 20.0,
    workers: int = 1,
    controller: ControllerChoice | None = None,
    params: QuadrotorParams | None = None,
    config: SimulatorConfig | None = None,
    motor_time_constant: float = 0.0,
    backend: str = "modular",
) -> list[dict]:
    """The worst case over ``directions`` for every (step size [m], yaw step [deg]).

    controller: a peer controller flown instead of the backstepping one with
    ``gains`` (the tilt is still judged against ``gains.tilt_limit_deg``);
    params: the vehicle (default OS4), e.g. an airframe of quad_drake.airframes;
    config: the integrator (default fly_combined_step's); motor_time_constant [s],
    backend: as fly_combined_step's.

    Each row: size_m, yaw_deg, holds (every direction held, see
    StepOutcome.holds with the gains' tilt limit), max_tilt_deg,
    max_final_position_error_m, max_final_yaw_error_deg, failures (count).
    ``workers`` > 1 flies the cells in that many processes.
    """
    jobs = [
        (s, y, d, gains, duration, controller, params, config, motor_time_constant, backend)
        for s in sizes
        for y in yaw_steps_deg
        for d in directions
    ]
    if workers > 1:
        import multiprocessing

        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            outcomes = pool.map(_cell, jobs)
    else:
        outcomes = [_cell(job) for job in jobs]
    rows = []
    per_cell = len(directions)
    for k in range(0, len(outcomes), per_cell):
        cell = outcomes[k : k + per_cell]
        size, yaw = jobs[k][0], jobs[k][1]
        rows.append(
            {
                "size_m": size,
                "yaw_deg": yaw,
                "holds": all(o.holds(tilt_limit_deg=gains.tilt_limit_deg) for o in cell),
                "max_tilt_deg": max(o.max_tilt_deg for o in cell),
                "max_final_position_error_m": max(o.final_position_error_m for o in cell),
                "max_final_yaw_error_deg": max(o.final_yaw_error_deg for o in cell),
                "failures": sum(o.failure is not None for o in cell),
            }
        )
    return rows
