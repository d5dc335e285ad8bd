"""Closed-loop wiring and simulation: trajectory source -> controller -> plant.

`add_tracking_loop` wires the loop into a DiagramBuilder (the mission adds
its visualization around it); `simulate` runs any such diagram with Drake's
error-controlled integrators, stops a diverging run with a clear error, and
returns what the loggers recorded.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from quad_drake.controller import BacksteppingGains, IntegralBacksteppingController
from quad_drake.params import QuadrotorParams
from quad_drake.plant import QuadrotorPlant

__all__ = ["TrackingLoop", "TrackingLogs", "SimulationError", "SimulationDiverged",
           "add_tracking_loop", "simulate", "simulate_tracking", "constant_reference",
           "with_hold"]


class SimulationError(RuntimeError):
    """The simulation stopped early; ``logs`` holds what was recorded until then."""

    def __init__(self, message: str, logs: "TrackingLogs"):
        super().__init__(message)
        self.logs = logs


class SimulationDiverged(SimulationError):
    """The closed loop left the physical envelope (see simulate)."""


@dataclass
class TrackingLoop:
    """The systems add_tracking_loop created (all named in the diagram)."""

    plant: QuadrotorPlant
    controller: IntegralBacksteppingController
    reference_source: TrajectorySource
    loggers: dict = field(default_factory=dict)


@dataclass
class TrackingLogs:
    """Logged signals, one column per sample (sample times in ``time`` [s])."""

    time: np.ndarray
    state: np.ndarray  # (12, N) plant state
    reference: np.ndarray  # (9, N) desired position, velocity, acceleration
    rotor_speeds: np.ndarray  # (4, N) commanded rotor speeds [rad/s]
    thrust_and_torques: np.ndarray  # (4, N) U1 [N], U2 [N], U3 [N], U4 [N m]
    attitude_reference: np.ndarray  # (3, N) desired roll, pitch, yaw [rad]

    @property
    def position_error(self) -> np.ndarray:
        """|p - p_d| [m] per sample."""
        return np.linalg.norm(self.state[:3] - self.reference[:3], axis=0)


def constant_reference(position, duration: float) -> PiecewisePolynomial:
    """A reference that holds ``position`` [m] (zero velocity) for ``duration`` [s]."""
    p = np.asarray(position, float).reshape(3, 1)
    return PiecewisePolynomial.ZeroOrderHold([0.0, float(duration)], np.hstack([p, p]))


def with_hold(position: PiecewisePolynomial, hold_time: float) -> PiecewisePolynomial:
    """``position`` followed by a constant segment at its end point for ``hold_time`` [s].

    Drake's PiecewisePolynomial clamps time past its end: position, velocity
    and acceleration keep their end values (zero velocity and acceleration
    for a rest-to-rest quintic) but so do jerk and snap, which are not zero
    at a quintic's end. The explicit hold makes every derivative zero there.
    """
    if hold_time <= 0:
        return position
    t_end = position.end_time()
    goal = position.value(t_end)
    hold = PiecewisePolynomial.ZeroOrderHold([t_end, t_end + hold_time], np.hstack([goal, goal]))
    reference = position.Clone()
    reference.ConcatenateInTime(hold)
    return reference


def _jerk_and_snap(trajectory: PiecewisePolynomial) -> PiecewisePolynomial:
    """Third derivative of ``trajectory``, then zero for good (see with_hold)."""
    jerk = trajectory.derivative(3)
    t_end = jerk.end_time()
    zero = np.zeros((jerk.rows(), 2))
    # Past its end a PiecewisePolynomial holds its last value: a zero segment
    # reaching far beyond any simulation makes the held value zero.
    jerk.ConcatenateInTime(PiecewisePolynomial.ZeroOrderHold([t_end, t_end + 1e9], zero))
    return jerk


def add_tracking_loop(builder: DiagramBuilder, *, trajectory: PiecewisePolynomial,
                      yaw: float = 0.0, params: QuadrotorParams | None = None,
                      gains: BacksteppingGains | None = None,
                      plant_params: QuadrotorParams | None = None,
                      model: str = "newton_euler", disturbance=None,
                      log_period: float = 0.01) -> TrackingLoop:
    """Adds reference source, controller, plant and loggers to ``builder``.

    trajectory: position reference (3 rows) [m]; its first and second
        derivatives feed the controller (and its third and fourth the flatness
        feed-forward when the gains use it). Past its end the reference holds
        its end values and jerk and snap are zero.
    yaw: constant yaw reference [rad].
    params: the controller's vehicle model; plant_params: the simulated
        vehicle (default: the same, i.e. no model mismatch).
    disturbance: constant 6-vector (world force [N], body torque [N m]) or None.
    log_period: logging period [s] of every LogVectorOutput.
    """
    params = params or QuadrotorParams()
    plant = builder.AddNamedSystem("plant", QuadrotorPlant(plant_params or params, model=model))
    ctrl = builder.AddNamedSystem("controller", IntegralBacksteppingController(params, gains))
    ref = builder.AddNamedSystem("trajectory_source",
                                 TrajectorySource(trajectory, output_derivative_order=2))
    yaw_src = builder.AddNamedSystem("yaw_reference", ConstantVectorSource([float(yaw)]))
    builder.Connect(plant.state_output_port, ctrl.state_input_port)
    builder.Connect(ref.get_output_port(), ctrl.reference_input_port)
    builder.Connect(yaw_src.get_output_port(), ctrl.yaw_reference_input_port)
    if ctrl.needs_jerk_snap:
        js = builder.AddNamedSystem("jerk_snap_source", TrajectorySource(
            _jerk_and_snap(trajectory), output_derivative_order=1))
        builder.Connect(js.get_output_port(), ctrl.reference_jerk_snap_input_port)
    if disturbance is not None:
        dist = builder.AddNamedSystem("disturbance", ConstantVectorSource(
            np.asarray(disturbance, float)))
        builder.Connect(dist.get_output_port(), plant.disturbance_input_port)
    builder.Connect(ctrl.rotor_speeds_output_port, plant.rotor_speeds_input_port)
    ports = {
        "state": plant.state_output_port,
        "reference": ref.get_output_port(),
        "rotor_speeds": ctrl.rotor_speeds_output_port,
        "thrust_and_torques": ctrl.thrust_and_torques_output_port,
        "attitude_reference": ctrl.attitude_reference_output_port,
    }
    loggers = {}
    for name, port in ports.items():
        logger = LogVectorOutput(port, builder, publish_period=log_period)
        logger.set_name(f"{name}_logger")
        loggers[name] = logger
    return TrackingLoop(plant=plant, controller=ctrl, reference_source=ref, loggers=loggers)


def _collect(loop: TrackingLoop, context) -> TrackingLogs:
    data = {name: logger.FindLog(context) for name, logger in loop.loggers.items()}
    return TrackingLogs(time=data["state"].sample_times().copy(),
                        **{name: log.data().copy() for name, log in data.items()})


def _divergence_monitor(plant, max_distance: float, max_speed: float, bounds):
    """A Simulator monitor that fails the run when the vehicle leaves the envelope."""
    def monitor(root_context):
        x = plant.GetMyContextFromRoot(root_context).get_continuous_state_vector().CopyToVector()
        reason = None
        if not np.all(np.isfinite(x)):
            reason = "the state is not finite (NaN or inf)"
        elif bounds is not None and (np.any(x[:3] < bounds[0]) or np.any(x[:3] > bounds[1])):
            reason = (f"the vehicle left the box {np.round(bounds[0], 3).tolist()} - "
                      f"{np.round(bounds[1], 3).tolist()} m at {np.round(x[:3], 3).tolist()}")
        elif np.linalg.norm(x[:3]) > max_distance:
            reason = f"the vehicle is {np.linalg.norm(x[:3]):.3g} m from the origin (> {max_distance:g} m)"
        elif np.linalg.norm(x[6:9]) > max_speed:
            reason = f"the speed is {np.linalg.norm(x[6:9]):.3g} m/s (> {max_speed:g} m/s)"
        elif abs(x[4]) > 0.5 * math.pi - 0.05:
            reason = f"the pitch reached {math.degrees(x[4]):.1f} deg (Euler singularity at 90 deg)"
        if reason is None:
            return EventStatus.Succeeded()
        # Failed(None, ...): passing the Python plant here crashes pydrake 1.51.1.
        return EventStatus.Failed(None, f"diverged at t = {root_context.get_time():.4f} s: {reason}")
    return monitor


def simulate(diagram, loop: TrackingLoop, *, duration: float,
             config: SimulatorConfig | None = None, initial_state=None,
             progress=None, max_distance: float = 1e3, max_speed: float = 100.0,
             bounds=None) -> tuple[TrackingLogs, dict]:
    """Simulates ``diagram`` (containing ``loop``) from t = 0 to ``duration`` [s].

    config: Drake SimulatorConfig (scheme, accuracy, max step); default RK3
        with error control at accuracy 1e-6 and max step 10 ms.
    initial_state: the plant's 12-state at t = 0 (default: at rest at the
        reference's start, level).
    progress: optional callback progress(t, duration), called every ~0.1 s of
        simulated time.
    Raises SimulationError when Drake stops the run, SimulationDiverged (a
    SimulationError) when the state stops being finite or leaves |p| <= max_distance [m], |v| <= max_speed [m/s],
    |pitch| < 90 deg, or the box ``bounds`` = (min, max) [m] when given.
    Returns (logs, stats) with stats: wall_time [s], steps, realtime_ratio.
    """
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration = {duration!r}: must be a finite number > 0")
    config = config or SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-6,
                                       max_step_size=0.01)
    simulator = Simulator(diagram)
    # ApplySimulatorConfig replaces the integrator, so it comes first.
    ApplySimulatorConfig(config, simulator)
    context = simulator.get_mutable_context()
    if initial_state is None:
        initial_state = np.zeros(12)
        initial_state[:3] = loop.reference_source.get_output_port().Eval(
            loop.reference_source.GetMyContextFromRoot(context))[:3]
    loop.plant.GetMyMutableContextFromRoot(context).SetContinuousState(
        np.asarray(initial_state, float))
    if bounds is not None:
        bounds = (np.asarray(bounds[0], float), np.asarray(bounds[1], float))
    simulator.set_monitor(_divergence_monitor(loop.plant, max_distance, max_speed, bounds))
    simulator.Initialize()
    start = time.perf_counter()
    try:
        if progress is None:
            simulator.AdvanceTo(duration)
        else:
            n = max(1, int(math.ceil(duration / 0.1)))
            for k in range(1, n + 1):
                simulator.AdvanceTo(min(duration, duration * k / n))
                progress(simulator.get_context().get_time(), duration)
    except RuntimeError as e:
        logs = _collect(loop, context)
        message = str(e)
        if "diverged at" in message:
            message = message[message.index("diverged at"):].rstrip('"')
            raise SimulationDiverged(f"simulation {message}", logs) from None
        # Anything else Drake stops on (e.g. error control asking for a step
        # below the minimum) is reported with the time it happened.
        raise SimulationError(
            f"simulation failed at t = {simulator.get_context().get_time():.4f} s "
            f"({config.integration_scheme}, accuracy {config.accuracy:g}): {message}",
            logs) from None
    wall = time.perf_counter() - start
    stats = {"wall_time": wall, "steps": simulator.get_integrator().get_num_steps_taken(),
             "realtime_ratio": duration / wall if wall > 0 else float("inf")}
    return _collect(loop, context), stats


def simulate_tracking(trajectory: PiecewisePolynomial, *, duration: float | None = None,
                      config: SimulatorConfig | None = None, initial_state=None,
                      **loop_options) -> TrackingLogs:
    """Builds the tracking loop alone (no visualization), simulates, returns its logs.

    loop_options go to add_tracking_loop (yaw, params, gains, plant_params,
    model, disturbance, log_period); duration defaults to the trajectory's end.
    """
    builder = DiagramBuilder()
    loop = add_tracking_loop(builder, trajectory=trajectory, **loop_options)
    diagram = builder.Build()
    diagram.set_name("tracking_loop")
    logs, _ = simulate(diagram, loop, duration=duration or trajectory.end_time(),
                       config=config, initial_state=initial_state)
    return logs
