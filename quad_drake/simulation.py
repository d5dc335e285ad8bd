"""Closed-loop wiring and simulation: trajectory source -> controller -> plant.

`add_tracking_loop` wires the loop into a DiagramBuilder (the mission adds
its visualization around it); `simulate` runs any such diagram with Drake's
error-controlled integrators, stops a diverging run with a clear error, and
returns what the loggers recorded.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import (
    ApplySimulatorConfig,
    Simulator,
    SimulatorConfig,
    SimulatorStatus,
)
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    LogVectorOutput,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from quad_drake.controller import BacksteppingGains, IntegralBacksteppingController
from quad_drake.controller.observer import ExternalAccelerationObserver, add_observer
from quad_drake.controller.rotor_loop import check_rotor_loop
from quad_drake.disturbances import Disturbances, MotorDynamics, PushForce, SensorNoise, WindForce
from quad_drake.estimation import ErrorStateEkf, EstimatorConfig
from quad_drake.kinds import BACKENDS
from quad_drake.params import QuadrotorParams
from quad_drake.plant import (
    KinematicsFromEuler,
    QuadrotorPlant,
    euler_states,
    plant_state_from_euler,
    state_size,
)
from quad_drake.recording import RECORDINGS, StepRecorder
from quad_drake.sensors import ImuSensor, MocapSensor, Sensors

__all__ = [
    "TrackingLoop",
    "TrackingLogs",
    "SimulationError",
    "SimulationDiverged",
    "MAX_DISTANCE",
    "MAX_SPEED",
    "MAX_PITCH",
    "reason_outside_envelope",
    "SimulationStalled",
    "add_tracking_loop",
    "simulate",
    "simulate_tracking",
    "constant_reference",
    "with_hold",
    "sample_times",
]


class SimulationError(RuntimeError):
    """The simulation stopped early; ``logs`` holds what was recorded until then."""

    def __init__(self, message: str, logs: TrackingLogs):
        super().__init__(message)
        self.logs = logs


class SimulationDiverged(SimulationError):
    """The closed loop left the physical envelope (see simulate)."""


class SimulationStalled(SimulationError):
    """The integrator's progress collapsed: a stiff (too high gain) or diverging loop."""


@dataclass
class TrackingLoop:
    """The systems add_tracking_loop created (all named in the diagram)."""

    plant: QuadrotorPlant
    controller: IntegralBacksteppingController
    reference_source: TrajectorySource  # or a PlannedTrajectorySource (online planning)
    # name -> the output port each logged signal comes from ("state": the plant's).
    log_ports: dict = field(default_factory=dict)
    log_period: float = 0.01  # s, the period the logs are sampled at
    # name -> LogVectorOutput, with recording="periodic" only (see add_tracking_loop).
    loggers: dict = field(default_factory=dict)
    # (system, f) computing logged signals at many points at once (StepRecorder's batch).
    batch_sampler: tuple | None = None
    # The output port the controller's state input reads: the plant's state,
    # or the sensor's measured_state with sensor noise.
    controller_state_port: object = None
    wind: WindForce | None = None  # the wind's drag, when configured
    push: PushForce | None = None  # the force pulse, when configured
    sensor: SensorNoise | None = None  # between plant and controller, when configured
    motor: MotorDynamics | None = None  # between controller and plant, when configured
    imu: ImuSensor | None = None  # fed by the plant, logged, when configured
    mocap: MocapSensor | None = None  # fed by the plant, logged, when configured
    # Between the reference source and the controller, with a disturbance observer.
    observer: ExternalAccelerationObserver | None = None
    # Fed by the IMU and the mocap; the controller reads it (estimator.feeds_controller).
    estimator: ErrorStateEkf | None = None

    @property
    def reference_port(self):
        """The reference source's position, velocity, acceleration output (9)."""
        return (
            getattr(self.reference_source, "reference_output_port", None)
            or self.reference_source.get_output_port()
        )

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Times [s] the integrator must stop at (the push's edges) for simulate()."""
        return self.push.edges if self.push is not None else ()


@dataclass
class TrackingLogs:
    """Logged signals, one column per sample (sample times in ``time`` [s])."""

    time: np.ndarray
    state: np.ndarray  # (12, N) plant state
    reference: np.ndarray  # (9, N) desired position, velocity, acceleration
    rotor_speeds: np.ndarray  # (4, N) commanded rotor speeds [rad/s]
    thrust_and_torques: np.ndarray  # (4, N) U1 [N], U2 [N], U3 [N], U4 [N m]
    attitude_reference: np.ndarray  # (3, N) desired roll, pitch, yaw [rad]
    actual_rotor_speeds: np.ndarray | None = None  # (4, N) with motor lag [rad/s]
    measured_state: np.ndarray | None = None  # (12, N) with sensor noise: what the controller saw
    imu: np.ndarray | None = None  # (6, N) with an IMU: accelerometer [m/s^2], gyroscope [rad/s]
    mocap: np.ndarray | None = None  # (8, N) with mocap: position [m], quaternion, valid
    estimated_state: np.ndarray | None = None  # (12, N) with the estimator: its Euler 12-state
    # times [s] -> the same flight's TrackingLogs at those times (recording="steps").
    sampler: Callable[[np.ndarray], TrackingLogs] | None = field(
        default=None, repr=False, compare=False
    )

    def resampled(self, period: float) -> TrackingLogs:
        """The same flight sampled every ``period`` [s] (see sample_times).

        Only a flight recorded at its integrator's steps (add_tracking_loop's
        recording="steps") can be resampled; its samples at any period come
        from the same simulation.
        """
        if self.sampler is None:
            raise ValueError("these logs came from periodic loggers and cannot be resampled")
        return self.sampler(sample_times(float(self.time[-1]), period))

    @property
    def tilt_deg(self) -> np.ndarray:
        """Angle between body z and world z [deg] per sample: acos(cos roll cos pitch)."""
        return np.degrees(
            np.arccos(np.clip(np.cos(self.state[3]) * np.cos(self.state[4]), -1.0, 1.0))
        )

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


def add_tracking_loop(
    builder: DiagramBuilder,
    *,
    trajectory: PiecewisePolynomial | None,
    yaw: float = 0.0,
    params: QuadrotorParams | None = None,
    gains: BacksteppingGains | None = None,
    plant_params: QuadrotorParams | None = None,
    model: str = "newton_euler",
    disturbance=None,
    disturbances: Disturbances | None = None,
    log_period: float = 0.01,
    backend: str = "modular",
    recording: str = "steps",
    controller=None,
    aero: bool = False,
    sensors: Sensors | None = None,
    estimator: EstimatorConfig | None = None,
    reference_source=None,
) -> TrackingLoop:
    """Adds reference source, controller, plant and loggers to ``builder``.

    trajectory: position reference (3 rows) [m]; its first and second
        derivatives feed the controller (and its third and fourth the flatness
        feed-forward when the gains use it). Past its end the reference holds
        its end values and jerk and snap are zero. None with ``reference_source``.
    reference_source: instead of a fixed trajectory, a system with the outputs
        reference_output_port (9), jerk_snap_output_port (6), crackle_output_port (3),
        and the attributes start_position [m] and duration [s] (the longest it plays:
        the gusts are drawn for it), e.g. the online planner's PlannedTrajectorySource.
    yaw: constant yaw reference [rad].
    params: the controller's vehicle model; plant_params: the simulated
        vehicle (default: the same, i.e. no model mismatch).
    gains: the backstepping controller's; with rotor_speed_loop it reads the motor lag's
        speeds (the lag must be on: ConfigError otherwise) and the reference's crackle;
        with disturbance_observer_bandwidth > 0 an ExternalAccelerationObserver sits
        between the reference source and the controller (docs/equations.md §14, §16).
    sensors: the IMU and mocap (quad_drake.sensors) the vehicle carries, fed by the
        plant and logged ("imu", "mocap").
    estimator: the error-state EKF (quad_drake.estimation) on the IMU and mocap, when
        enabled (both sensors must be): the controller flies on its estimated_state
        (unless feeds_controller is false: then it runs alongside), logged
        ("estimated_state"); the filter starts at rest at the trajectory's start.
    aero: whether the simulated vehicle's aerodynamic coefficients act
        (docs/equations.md §11; the scenario's ``aero.enabled``); off, the
        plant flies plant_params.without_aero(), the ideal rotors of §1.3.
    disturbance: constant 6-vector (world force [N], body torque [N m]) or None.
    disturbances: wind, push, sensor noise and motor lag (quad_drake.disturbances);
        only the active ones add systems. The wind's gusts are drawn for the
        trajectory's duration (then held); the wind and the push add to
        ``disturbance`` (an Adder), or, when the simulated vehicle has aerodynamic
        coefficients (QuadrotorParams.has_aero), the wind's velocity feeds the plant's
        wind_velocity input and acts through them; the sensor sits between the plant's state
        and the controller, the motor between the controller's rotor speeds
        and the plant's, starting at the plant's hover speed. Loggers keep the
        true state and the commanded rotor speeds; "actual_rotor_speeds" (with
        the motor) and "measured_state" (with the sensor) are logged too.
        simulate() must stop at ``TrackingLoop.breakpoints`` for the push to
        be exact.
    log_period: period [s] the logs are sampled at.
    recording: "steps" (default): nothing in the diagram cuts the
        integrator's steps; simulate() records every step the integrator
        takes and samples the logs afterwards (quad_drake.recording).
        "periodic": a LogVectorOutput per signal, publishing every
        log_period (each publish ends a step).
    backend: "modular" (plant and controller as the systems of Fig. 1) or
        "fused" (one quad_drake.fused.FusedQuadrotorLoop, which is both
        ``loop.plant`` and ``loop.controller`` and holds the motor lag;
        "batched" flies one mission as "fused").
    controller: a controller system to use instead of the integral
        backstepping one built from ``params`` and ``gains``: with the fused
        backend an LqrController or GeometricController (float), whose laws
        the fused loop compiles in; with the modular one any system with the
        ports IntegralBacksteppingController has, as
        attributes: state_input_port, reference_input_port,
        yaw_reference_input_port, reference_jerk_snap_input_port (or None),
        rotor_speeds_output_port, thrust_and_torques_output_port,
        attitude_reference_output_port, and a ``needs_jerk_snap`` property.
    """
    params = params or QuadrotorParams()
    plant_params = plant_params or params
    if not aero:
        plant_params = plant_params.without_aero()
    disturbances = (disturbances or Disturbances()).validate()
    fused = backend in ("fused", "batched")  # one mission of a batch is the fused loop
    if fused:
        from quad_drake.fused import FusedQuadrotorLoop

        plant = ctrl = builder.AddNamedSystem(
            "fused_loop",
            FusedQuadrotorLoop(
                params,
                gains,
                plant_params=plant_params,
                model=model,
                motor_time_constant=disturbances.motor.time_constant,
                controller=controller,
            ),
        )
    elif backend == "modular":
        plant = builder.AddNamedSystem("plant", QuadrotorPlant(plant_params, model=model))
        ctrl = builder.AddNamedSystem(
            "controller",
            controller if controller is not None else IntegralBacksteppingController(params, gains),
        )
    else:
        raise ValueError(f"backend = {backend!r}: valid backends are {', '.join(BACKENDS)}")
    if recording not in RECORDINGS:
        raise ValueError(f"recording = {recording!r}: valid recordings are {', '.join(RECORDINGS)}")
    if reference_source is None:
        assert trajectory is not None  # None only with a reference_source
        ref = builder.AddNamedSystem(
            "trajectory_source", TrajectorySource(trajectory, output_derivative_order=2)
        )
        start_position = trajectory.value(trajectory.start_time()).ravel()
        reference_end = trajectory.end_time()
    else:
        ref = builder.AddNamedSystem("trajectory_source", reference_source)
        start_position, reference_end = reference_source.start_position, reference_source.duration
    yaw_src = builder.AddNamedSystem("yaw_reference", ConstantVectorSource([float(yaw)]))
    loop = TrackingLoop(
        plant=plant,
        controller=ctrl,
        reference_source=ref,
        controller_state_port=plant.state_output_port,
        log_period=float(log_period),
    )
    if disturbances.sensor_noise.is_active:
        loop.sensor = builder.AddNamedSystem("sensor_noise", SensorNoise(disturbances.sensor_noise))
        builder.Connect(plant.state_output_port, loop.sensor.state_input_port)
        loop.controller_state_port = loop.sensor.measured_state_output_port
    sensors = (sensors or Sensors()).validate()
    if sensors.imu.enabled:
        loop.imu = builder.AddNamedSystem("imu", ImuSensor(sensors.imu))
        builder.Connect(plant.specific_force_output_port, loop.imu.specific_force_input_port)
        builder.Connect(plant.kinematics_output_port, loop.imu.kinematics_input_port)
    if sensors.mocap.enabled:
        loop.mocap = builder.AddNamedSystem("mocap", MocapSensor(sensors.mocap))
        builder.Connect(plant.kinematics_output_port, loop.mocap.kinematics_input_port)
    estimator = (estimator or EstimatorConfig()).validate()
    estimator.check_inputs(loop.imu is not None, loop.mocap is not None, loop.sensor is not None)
    if estimator.enabled:
        # It starts where simulate() starts by default: at rest at the reference's start.
        start = np.zeros(12)
        start[:3] = start_position
        loop.estimator = builder.AddNamedSystem(
            "estimator",
            ErrorStateEkf(estimator, sensors.imu, sensors.mocap, plant_params.gravity, start),
        )
        assert loop.imu is not None and loop.mocap is not None  # check_inputs: it reads both
        builder.Connect(loop.imu.imu_output_port, loop.estimator.imu_input_port)
        builder.Connect(loop.mocap.mocap_output_port, loop.estimator.mocap_input_port)
        if estimator.feeds_controller:
            loop.controller_state_port = loop.estimator.estimated_state_output_port
    measured = loop.controller_state_port is not plant.state_output_port
    if not fused and getattr(ctrl, "reads_kinematics", False):
        kinematics = plant.kinematics_output_port
        if measured:
            # A sensor or the estimator gives the Euler 12-state: its kinematics view is the
            # controller's.
            converter = builder.AddNamedSystem("measured_kinematics", KinematicsFromEuler())
            builder.Connect(loop.controller_state_port, converter.state_input_port)
            kinematics = converter.kinematics_output_port
        builder.Connect(kinematics, ctrl.state_input_port)
    elif not fused:
        builder.Connect(loop.controller_state_port, ctrl.state_input_port)
    elif measured:
        builder.Connect(loop.controller_state_port, ctrl.measured_state_input_port)
    bandwidth = (gains or BacksteppingGains()).disturbance_observer_bandwidth
    loop.observer, reference = add_observer(
        builder,
        params,
        bandwidth if controller is None else 0.0,
        loop.reference_port,
        # The estimator's bias-corrected accelerometer, or an ideal one: the plant's.
        loop.estimator.specific_force_output_port
        if loop.estimator is not None and estimator.feeds_controller
        else plant.specific_force_output_port,
        loop.controller_state_port,
    )
    builder.Connect(reference, ctrl.reference_input_port)
    builder.Connect(yaw_src.get_output_port(), ctrl.yaw_reference_input_port)
    needs_crackle = getattr(ctrl, "needs_crackle", False)
    jerk_snap = (
        _jerk_and_snap(trajectory)
        if (ctrl.needs_jerk_snap or needs_crackle) and reference_source is None
        else None
    )
    if reference_source is not None:
        if ctrl.needs_jerk_snap:
            builder.Connect(ref.jerk_snap_output_port, ctrl.reference_jerk_snap_input_port)
        if needs_crackle:
            builder.Connect(ref.crackle_output_port, ctrl.reference_crackle_input_port)
    elif ctrl.needs_jerk_snap:
        js = builder.AddNamedSystem(
            "jerk_snap_source", TrajectorySource(jerk_snap, output_derivative_order=1)
        )
        builder.Connect(js.get_output_port(), ctrl.reference_jerk_snap_input_port)
    if needs_crackle and jerk_snap is not None:  # no reference_source
        crackle = builder.AddNamedSystem(
            "crackle_source", TrajectorySource(jerk_snap.derivative(2), output_derivative_order=0)
        )
        builder.Connect(crackle.get_output_port(), ctrl.reference_crackle_input_port)
    forces = []
    if disturbance is not None:
        forces.append(
            builder.AddNamedSystem(
                "disturbance", ConstantVectorSource(np.asarray(disturbance, float))
            ).get_output_port()
        )
    if disturbances.wind.acts_on(plant_params):
        loop.wind = builder.AddNamedSystem("wind", WindForce(disturbances.wind, reference_end))
        builder.Connect(plant.state_output_port, loop.wind.state_input_port)
        if plant_params.has_aero:
            # The vehicle's aerodynamics see the air: no drag of the wind block's own.
            builder.Connect(loop.wind.wind_velocity_output_port, plant.wind_velocity_input_port)
        else:
            forces.append(loop.wind.disturbance_output_port)
    if disturbances.push.is_active:
        loop.push = builder.AddNamedSystem("push", PushForce(disturbances.push))
        forces.append(loop.push.disturbance_output_port)
    if len(forces) > 1:
        total = builder.AddNamedSystem("disturbance_sum", Adder(len(forces), 6))
        for i, port in enumerate(forces):
            builder.Connect(port, total.get_input_port(i))
        forces = [total.get_output_port()]
    if forces:
        builder.Connect(forces[0], plant.disturbance_input_port)
    rotor_speeds = ctrl.rotor_speeds_output_port
    if disturbances.motor.is_active and not fused:
        loop.motor = builder.AddNamedSystem(
            "motor_dynamics",
            MotorDynamics(disturbances.motor.time_constant, plant.hover_rotor_speeds()),
        )
        builder.Connect(rotor_speeds, loop.motor.rotor_speed_commands_input_port)
        rotor_speeds = loop.motor.rotor_speeds_output_port
    if loop.observer is not None:
        builder.Connect(
            plant.actual_rotor_speeds_output_port
            if fused and disturbances.motor.is_active
            else rotor_speeds,
            loop.observer.rotor_speeds_input_port,
        )
    measured_speeds = getattr(ctrl, "measured_rotor_speeds_input_port", None)
    if measured_speeds is not None and not fused:
        check_rotor_loop(
            ctrl.gains,
            ctrl.params,
            disturbances.motor.time_constant if disturbances.motor.is_active else 0.0,
        )
        builder.Connect(rotor_speeds, measured_speeds)
    if not fused:
        builder.Connect(rotor_speeds, plant.rotor_speeds_input_port)
    ports = {
        "state": plant.state_output_port,
        "reference": loop.reference_port,
        "rotor_speeds": ctrl.rotor_speeds_output_port,
        "thrust_and_torques": ctrl.thrust_and_torques_output_port,
        "attitude_reference": ctrl.attitude_reference_output_port,
    }
    if loop.motor is not None:
        ports["actual_rotor_speeds"] = loop.motor.rotor_speeds_output_port
    elif fused and disturbances.motor.is_active:
        ports["actual_rotor_speeds"] = plant.actual_rotor_speeds_output_port
    if loop.sensor is not None:
        ports["measured_state"] = loop.sensor.measured_state_output_port
    if loop.imu is not None:
        ports["imu"] = loop.imu.imu_output_port
    if loop.mocap is not None:
        ports["mocap"] = loop.mocap.mocap_output_port
    if loop.estimator is not None:
        ports["estimated_state"] = loop.estimator.estimated_state_output_port
    loop.log_ports = ports
    if (
        fused
        and loop.wind is None
        and loop.push is None
        and loop.sensor is None
        and loop.imu is None
        and loop.mocap is None
        and loop.observer is None
        and reference_source is None
    ):
        # Every logged input is then a function of time: one compiled pass samples them.
        loop.batch_sampler = (plant, plant.output_sampler(trajectory, jerk_snap, yaw, disturbance))
    if recording == "periodic":
        for name, port in ports.items():
            logger = LogVectorOutput(port, builder, publish_period=log_period)
            logger.set_name(f"{name}_logger")
            loop.loggers[name] = logger
    return loop


def sample_times(end: float, period: float) -> np.ndarray:
    """0, period, 2 period, ... up to ``end`` [s], and ``end`` itself."""
    count = int(math.floor(end / period * (1 + 1e-12)))
    times = period * np.arange(count + 1)
    if end - times[-1] > 1e-9 * max(1.0, end):
        times = np.append(times, end)
    return times


def _collect(loop: TrackingLoop, context, recorder: StepRecorder | None) -> TrackingLogs:
    if recorder is None:
        data = {name: logger.FindLog(context) for name, logger in loop.loggers.items()}
        return TrackingLogs(
            time=data["state"].sample_times().copy(),
            **{name: log.data().copy() for name, log in data.items()},
        )
    # A context of its own: the simulator's keeps the final state for the caller.
    snapshot = context.Clone()

    def sampler(times):
        return TrackingLogs(**recorder.sample(times, snapshot), sampler=sampler)

    return sampler(sample_times(recorder.end_time, loop.log_period))


#: Markers the monitor puts in front of its message, so that simulate() can
#: tell its own failures from the ones Drake raises.
_DIVERGED, _STALLED = "diverged at", "stalled at"


@dataclass(frozen=True)
class Watchdog:
    """Limits on the integrator's progress, checked after every step.

    A loop whose gains are far too high for the integrator (stiff) or that is
    diverging makes error control shrink the step without bound, and the run
    crawls. Two tests stop it:

    - deterministic: the last ``step_window`` steps advanced the simulation
      by less than step_window / ``max_steps_per_sim_second`` seconds, or
      ``small_steps`` steps in a row were shorter than ``min_step_size`` [s]
      (one short step is normal before a stop time). These depend only on
      the integrator, so a campaign gives the same verdict on any machine.
    - wall time: once ``grace_wall_time`` [s] have passed, the last
      ``window_wall_time`` [s] of wall time spent more than
      ``max_wall_per_sim_second`` seconds per simulated second (a loop whose
      steps are few but each very slow).

    Gains of 1e6 (steps of ~10 us) trip the first after 300 steps, well
    within a second of wall time. The paper mission takes ~160 steps and ~0.15 s of wall time per
    simulated second; 100 Hz sensor noise ~2000 steps per simulated second.
    """

    max_steps_per_sim_second: float = 2e4
    step_window: int = 300
    min_step_size: float = 1e-7
    small_steps: int = 100
    max_wall_per_sim_second: float = 40.0
    grace_wall_time: float = 2.0
    window_wall_time: float = 2.0


#: The physical envelope a flight must stay in (simulate's defaults): |p| [m], |v| [m/s],
#: |pitch| [rad] (the Euler angles' singularity is at 90 deg).
MAX_DISTANCE, MAX_SPEED, MAX_PITCH = 1e3, 100.0, 0.5 * math.pi - 0.05


def reason_outside_envelope(x, max_distance, max_speed, bounds):
    """Why the 12-state x is outside the envelope (None inside it): one sentence."""
    if not np.all(np.isfinite(x)):
        return "the state is not finite (NaN or inf)"
    if bounds is not None and (np.any(x[:3] < bounds[0]) or np.any(x[:3] > bounds[1])):
        return (
            f"the vehicle left the box {np.round(bounds[0], 3).tolist()} - "
            f"{np.round(bounds[1], 3).tolist()} m at {np.round(x[:3], 3).tolist()}"
        )
    if np.linalg.norm(x[:3]) > max_distance:
        return (
            f"the vehicle is {np.linalg.norm(x[:3]):.3g} m from the origin (> {max_distance:g} m)"
        )
    if np.linalg.norm(x[6:9]) > max_speed:
        return f"the speed is {np.linalg.norm(x[6:9]):.3g} m/s (> {max_speed:g} m/s)"
    if abs(x[4]) > MAX_PITCH:
        return f"the pitch reached {math.degrees(x[4]):.1f} deg (Euler singularity at 90 deg)"
    return None


def _monitor(
    plant,
    max_distance: float,
    max_speed: float,
    bounds,
    watchdog: Watchdog | None,
    recorder: StepRecorder | None,
    progress=None,
    duration: float = math.inf,
    finished=None,
):
    """A Simulator monitor that records the step (with a recorder), reports progress
    every 0.1 s of simulated time, and fails the run when the vehicle leaves the
    envelope or the integrator stalls (see Watchdog)."""
    clock = time.perf_counter
    succeeded = EventStatus.Succeeded()
    # The envelope test on plain floats: it runs after every step, and numpy's
    # per-call overhead on a 12-vector would cost more than the step of a fused loop.
    lo = tuple(bounds[0]) if bounds is not None else (-math.inf,) * 3
    hi = tuple(bounds[1]) if bounds is not None else (math.inf,) * 3
    max_distance2, max_speed2 = max_distance**2, max_speed**2
    # The quaternion plant has no singular pitch; its velocity follows the quaternion.
    quaternion = plant.model == "quaternion"
    max_pitch = MAX_PITCH
    n, velocity = state_size(plant.model), 7 if quaternion else 6

    def inside(x) -> bool:
        px, py, pz = x[:3]
        vx, vy, vz = x[velocity : velocity + 3]
        return (
            math.isfinite(sum(x))
            and lo[0] <= px <= hi[0]
            and lo[1] <= py <= hi[1]
            and lo[2] <= pz <= hi[2]
            and px * px + py * py + pz * pz <= max_distance2
            and vx * vx + vy * vy + vz * vz <= max_speed2
            and (quaternion or abs(x[4]) <= max_pitch)
        )

    # Watchdog bookkeeping, updated once per step: the previous step's time,
    # short steps in a row, the steps and start time of the current step
    # window, and the (wall, simulated) time at the start of the wall window.
    started = clock()
    previous, small, count, window_start = None, 0, 0, None
    next_report = min(0.1, duration) if progress is not None else math.inf
    wall_start, wall_sim_start = started, None

    def stalled(t, message):
        return EventStatus.Failed(
            None,
            (
                f"{_STALLED} t = {t:.4f} s: {message}; the gains are likely too high "
                f"for the integrator (a stiff loop), or the loop is diverging"
            ),
        )

    def monitor(root_context):
        nonlocal previous, small, count, window_start, wall_start, wall_sim_start, next_report
        t = root_context.get_time()
        if recorder is not None:
            root_state = root_context.get_continuous_state_vector().CopyToVector()
            x = root_state[recorder.state_slice(root_context)]
        else:
            x = (
                plant.GetMyContextFromRoot(root_context)
                .get_continuous_state_vector()
                .CopyToVector()
            )
        if not inside(x[:n].tolist()):
            euler = (
                x[:12]
                if not quaternion or not np.all(np.isfinite(x[:n]))
                else euler_states(x[:n, None], plant.model)[:, 0]
            )
            reason = reason_outside_envelope(euler, max_distance, max_speed, bounds)
            if recorder is not None and recorder.empty and np.all(np.isfinite(root_state)):
                # A start outside the envelope: its logs hold that one state.
                recorder.record(root_context, root_state)
            # Failed(None, ...): passing the Python plant here crashes pydrake 1.51.1.
            return EventStatus.Failed(None, f"{_DIVERGED} t = {t:.4f} s: {reason}")
        if recorder is not None:
            # After the envelope test: the equations may raise on a state that left it.
            recorder.record(root_context, root_state)
        if t >= next_report:
            progress(min(t, duration), duration)
            # Reported from here, not by stopping the integrator at each 0.1 s.
            next_report = (
                math.inf if t >= duration else min(0.1 * (math.floor(t / 0.1) + 1), duration)
            )
        if finished is not None and finished(root_context):
            return EventStatus.ReachedTermination(None, "finished")
        if watchdog is None:
            return succeeded
        if previous is None:
            previous = window_start = wall_sim_start = t
            return succeeded
        step, previous = t - previous, t
        small = small + 1 if step < watchdog.min_step_size else 0
        if small >= watchdog.small_steps:
            return stalled(
                t,
                f"{small} steps in a row were shorter than "
                f"{watchdog.min_step_size:g} s (last {step:.2g} s)",
            )
        count += 1
        if count == watchdog.step_window:
            span, count, window_start = t - window_start, 0, t
            if span * watchdog.max_steps_per_sim_second < watchdog.step_window:
                return stalled(
                    t,
                    f"{watchdog.step_window} steps advanced the simulation by "
                    f"{span:.3g} s (mean step {span / watchdog.step_window:.2g} s)",
                )
        now = clock()
        wall = now - wall_start
        if wall < watchdog.window_wall_time or now - started < watchdog.grace_wall_time:
            return succeeded
        if wall > watchdog.max_wall_per_sim_second * (t - wall_sim_start):
            return stalled(
                t,
                f"{wall:.1f} s of wall time advanced the simulation by {t - wall_sim_start:.3g} s",
            )
        wall_start, wall_sim_start = now, t
        return succeeded

    return monitor


def simulate(
    diagram,
    loop: TrackingLoop,
    *,
    duration: float,
    config: SimulatorConfig | None = None,
    initial_state=None,
    progress=None,
    max_distance: float = MAX_DISTANCE,
    max_speed: float = MAX_SPEED,
    bounds=None,
    breakpoints=(),
    watchdog: Watchdog | None = Watchdog(),
    finished: Callable | None = None,
) -> tuple[TrackingLogs, dict]:
    """Simulates ``diagram`` (containing ``loop``) from t = 0 to ``duration`` [s].

    config: Drake SimulatorConfig (scheme, accuracy, max step); default RK3
        with error control at accuracy 1e-6 and max step 10 ms.
    initial_state: the Euler 12-state at t = 0 (default: at rest at the
        reference's start, level); a quaternion plant starts at the same attitude.
    progress: optional callback progress(t, duration), called every ~0.1 s of
        simulated time.
    breakpoints: times [s] the integrator must stop at, e.g. the edges of a
        force pulse, so that no step straddles a discontinuity of an input.
    watchdog: limits on the integrator's progress (None: no limits).
    finished: finished(root_context) -> True ends the run early, after the step it is
        checked at (e.g. an online mission that has arrived and held).
    Raises SimulationError when Drake stops the run, SimulationDiverged (a
    SimulationError) when the state stops being finite or leaves |p| <= max_distance [m], |v| <= max_speed [m/s],
    |pitch| < 90 deg (the Euler plants only), or the box ``bounds`` = (min, max) [m] when given, and
    SimulationStalled (a SimulationError) when the watchdog's limits are hit.
    Every error carries the logs recorded until then.
    Returns (logs, stats) with stats: wall_time [s] (simulation and sampling),
    steps, realtime_ratio, and context (the simulator's final root context).
    Without periodic loggers in ``loop`` (add_tracking_loop's recording="steps")
    every step is recorded and the logs are sampled every ``loop.log_period``
    afterwards (quad_drake.recording); logs.resampled(period) samples the same
    flight at another period.
    """
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration = {duration!r}: must be a finite number > 0")
    config = config or SimulatorConfig(
        integration_scheme="runge_kutta3", accuracy=1e-6, max_step_size=0.01
    )
    simulator = Simulator(diagram)
    # ApplySimulatorConfig replaces the integrator, so it comes first.
    ApplySimulatorConfig(config, simulator)
    context = simulator.get_mutable_context()
    if initial_state is None:
        initial_state = np.zeros(12)
        initial_state[:3] = loop.reference_port.Eval(
            loop.reference_source.GetMyContextFromRoot(context)
        )[:3]
    plant_context = loop.plant.GetMyMutableContextFromRoot(context)
    # The plant's state comes first; a fused loop's integrals follow it.
    x0 = plant_context.get_continuous_state_vector().CopyToVector()
    plant_state = plant_state_from_euler(initial_state, loop.plant.model)
    x0[: plant_state.size] = plant_state
    plant_context.SetContinuousState(x0)
    if bounds is not None:
        bounds = (np.asarray(bounds[0], float), np.asarray(bounds[1], float))
    # Without periodic loggers every step the integrator takes is recorded.
    model = loop.plant.model
    recorder = (
        None
        if loop.loggers
        else StepRecorder(
            diagram,
            {name: port for name, port in loop.log_ports.items() if name != "state"},
            state_system=loop.plant,
            batch=loop.batch_sampler,
            state_size=state_size(model),
            state_view=(lambda states: euler_states(states, model))
            if model == "quaternion"
            else None,
        )
    )
    simulator.set_monitor(
        _monitor(
            loop.plant,
            max_distance,
            max_speed,
            bounds,
            watchdog,
            recorder,
            progress,
            duration,
            finished,
        )
    )
    # The integrator stops at the breakpoints only.
    stops = {duration} | {float(t) for t in breakpoints if 0 < t < duration}
    start = time.perf_counter()
    try:
        # Inside the try: the monitor already judges the initial state.
        simulator.Initialize()
        for stop in sorted(stops):
            status = simulator.AdvanceTo(stop)
            if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
                break
    except RuntimeError as e:
        logs = _collect(loop, context, recorder)
        message = str(e)
        for marker, error in ((_DIVERGED, SimulationDiverged), (_STALLED, SimulationStalled)):
            if marker in message:
                message = message[message.index(marker) :].rstrip('"')
                raise error(f"simulation {message}", logs) from None
        # Anything else Drake stops on (e.g. error control asking for a step
        # below the minimum) is reported with the time it happened.
        raise SimulationError(
            f"simulation failed at t = {simulator.get_context().get_time():.4f} s "
            f"({config.integration_scheme}, accuracy {config.accuracy:g}): {message}",
            logs,
        ) from None
    except (ValueError, ZeroDivisionError, OverflowError) as e:
        # Python arithmetic in a system's callback (a peer's or a user's system) raises
        # where the compiled laws return NaN: a state that overflowed inside a step of a
        # diverging loop.
        raise SimulationDiverged(
            f"simulation diverged at t = {simulator.get_context().get_time():.4f} s: a "
            f"non-finite value reached the equations ({type(e).__name__}: {e})",
            _collect(loop, context, recorder),
        ) from None
    logs = _collect(loop, context, recorder)
    # Sampling the recorded steps is part of the run's cost.
    wall = time.perf_counter() - start
    simulated = context.get_time()  # below duration when ``finished`` ended the run
    stats = {
        "wall_time": wall,
        "steps": simulator.get_integrator().get_num_steps_taken(),
        "realtime_ratio": simulated / wall if wall > 0 else float("inf"),
        "context": context,
    }
    return logs, stats


def simulate_tracking(
    trajectory: PiecewisePolynomial,
    *,
    duration: float | None = None,
    config: SimulatorConfig | None = None,
    initial_state=None,
    **loop_options,
) -> TrackingLogs:
    """Builds the tracking loop alone (no visualization), simulates, returns its logs.

    loop_options go to add_tracking_loop (yaw, params, gains, plant_params,
    model, disturbance, disturbances, log_period); duration defaults to the
    trajectory's end. The integrator stops at the loop's breakpoints (a push's edges).
    """
    builder = DiagramBuilder()
    loop = add_tracking_loop(builder, trajectory=trajectory, **loop_options)
    diagram = builder.Build()
    diagram.set_name("tracking_loop")
    logs, _ = simulate(
        diagram,
        loop,
        duration=duration or trajectory.end_time(),
        config=config,
        initial_state=initial_state,
        breakpoints=loop.breakpoints,
    )
    return logs
