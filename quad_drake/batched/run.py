"""Flying many missions as one batch: plan each, integrate them together, judge each alone."""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus

from quad_drake.batched.system import BatchedQuadrotorLoops, MissionArrays
from quad_drake.config import ConfigError
from quad_drake.controller.rotor_loop import check_rotor_loop
from quad_drake.disturbances.sensor import noise_samples
from quad_drake.disturbances.wind import air_velocity_samples
from quad_drake.fused.system import (
    initial_loop_state,
    loop_parameters,
    reads_crackle,
    reads_jerk_snap,
)
from quad_drake.limits import MAX_LOG_SAMPLES
from quad_drake.plant import euler_states, plant_state_from_euler, state_size
from quad_drake.recording import piecewise_cubic
from quad_drake.simulation import (
    MAX_DISTANCE,
    MAX_PITCH,
    MAX_SPEED,
    SimulationDiverged,
    TrackingLogs,
    Watchdog,
    reason_outside_envelope,
    sample_times,
    with_hold,
)

if TYPE_CHECKING:
    from quad_drake.mission import FlightResult

__all__ = ["BatchOutcome", "fly_batch", "DIVERGENCE_SLACK"]

#: Leaving the map by more than this [m] counts as divergence (as in mission.fly).
DIVERGENCE_SLACK = 5.0
_STALLED = "batch stalled at"


@dataclass
class BatchOutcome:
    """One mission of a batch: its FlightResult, or the error that stopped it."""

    result: FlightResult | None = None  # no diagram
    error: Exception | None = None


def _coefficients(reference) -> tuple[np.ndarray, np.ndarray]:
    segments = reference.get_number_of_segments()
    degree = max(reference.getSegmentPolynomialDegree(k) for k in range(segments))
    c = np.zeros((segments, 3, degree + 1))
    for k in range(segments):
        for row in range(3):
            values = reference.getPolynomial(k, row, 0).GetCoefficients()
            c[k, row, : len(values)] = values
    return np.asarray(reference.get_segment_times(), float), c


def _mission(scenario, reference) -> MissionArrays:
    for block in ("imu", "mocap"):
        if getattr(scenario, block).enabled:
            raise ConfigError(
                f"{block}.enabled = true: the batched backend does not carry "
                f"the sensors yet; fly this mission with backend fused or modular"
            )
    if (
        scenario.controller_choice.is_backstepping
        and scenario.controller.disturbance_observer_bandwidth > 0
    ):
        raise ConfigError(
            "controller.disturbance_observer_bandwidth = "
            f"{scenario.controller.disturbance_observer_bandwidth!r}: the batched "
            "backend does not carry the observer yet; fly this mission with "
            "backend fused or modular"
        )
    duration = reference.end_time()
    vehicle = scenario.vehicle
    plant = scenario.simulated_vehicle
    tau = scenario.motor.time_constant if scenario.motor.is_active else 0.0
    peer = (
        None
        if scenario.controller_choice.is_backstepping
        else scenario.controller_choice.build(vehicle)
    )
    check_rotor_loop(scenario.controller, vehicle, tau, peer)
    parameters = loop_parameters(
        vehicle, scenario.controller, plant, scenario.plant_model, tau, peer
    )
    breaks, coefficients = _coefficients(reference)
    air_period, air = 1.0, np.zeros((3, 0))
    if scenario.wind.acts_on(plant):
        air_period, air = air_velocity_samples(scenario.wind, duration)
    push = scenario.push
    start, end = push.edges if push.is_active else (0.0, 0.0)
    sensor = scenario.sensor_noise
    noise = np.zeros((0, 12))
    if sensor.is_active:
        noise = noise_samples(sensor, int(math.floor(duration / sensor.period)) + 2)
    return MissionArrays(
        # The plant's 12 are set by fly_batch.
        x0=initial_loop_state(parameters, plant.hover_rotor_speed()),
        end_time=duration,
        breaks=breaks,
        coefficients=coefficients,
        yaw=float(scenario.yaw),
        parameters=parameters,
        constant=np.asarray(scenario.disturbance.as_vector(), float),
        wind_k=float(scenario.wind.drag_coefficient) if scenario.wind.is_active else 0.0,
        air=air,
        air_period=float(air_period),
        push_force=np.asarray(push.force, float) if push.is_active else np.zeros(3),
        push_start=float(start),
        push_end=float(end),
        bias=np.asarray(sensor.bias, float) if sensor.is_active else np.zeros(12),
        noise=noise,
        noise_period=float(sensor.period) if sensor.is_active else 1.0,
        needs_jerk_snap=reads_jerk_snap(scenario.controller, peer),
        needs_crackle=reads_crackle(scenario.controller, peer),
    )


class _Record:
    """The batch after every integrator step: time, state and discrete state."""

    def __init__(self):
        self.times, self.states, self.held = [], [], []

    def arrays(self) -> tuple[np.ndarray, ...]:
        """(times (S,), states (S, N n), discrete states (S, 2 N))."""
        return np.array(self.times), np.array(self.states), np.array(self.held)

    def add(self, t, x, held):
        if self.times and t == self.times[-1]:
            # The same instant again (a stop time): keep the latest reading.
            self.times.pop(), self.states.pop(), self.held.pop()
        self.times.append(t)
        self.states.append(x)
        self.held.append(held)


@njit(cache=True)
def _first_outside(x, n, active, lo, hi, max_distance, max_speed, max_pitch, quaternion):
    """The first active mission whose plant state left the envelope (simulation.
    reason_outside_envelope's tests, on the batch's state x), or -1. The limits are
    arguments: numba's cache would keep module constants from an older source."""
    for i in range(active.shape[0]):
        if active[i] == 0:
            continue
        b = i * n
        d2, v2 = 0.0, 0.0
        # The quaternion plant (13 states, velocity after the quaternion) has no singular
        # pitch.
        velocity = b + (7 if quaternion else 6)
        for j in range(13 if quaternion else 12):
            if not math.isfinite(x[b + j]):
                return i
        for j in range(3):
            if x[b + j] < lo[i, j] or x[b + j] > hi[i, j]:
                return i
            d2 += x[b + j] * x[b + j]
            v2 += x[velocity + j] * x[velocity + j]
        if (
            d2 > max_distance**2
            or v2 > max_speed**2
            or (not quaternion and abs(x[b + 4]) > max_pitch)
        ):
            return i
    return -1


def _simulate(system: BatchedQuadrotorLoops, config, bounds):
    """Integrates the batch; returns (record, {mission: (time, reason)} for the failed ones,
    steps, whether the batch stopped (its steps stalled, or Drake stopped it) before every
    mission ended)."""
    builder = DiagramBuilder()
    builder.AddSystem(system)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(config, simulator)
    context = simulator.get_mutable_context()
    sub = system.GetMyMutableContextFromRoot(context)
    record, failed = _Record(), {}
    n, ends = system.n, np.array([m.end_time for m in system.missions])
    lo, hi = bounds
    model = system.plant_model

    watchdog = Watchdog()
    # previous step's time [s] (None before the first), step counts, window start [s]
    steps: dict[str, Any] = {"previous": None, "small": 0, "count": 0, "window_start": 0.0}

    def stalled(t) -> bool:
        """simulation.Watchdog's deterministic tests on the batch's steps."""
        if steps["previous"] is None:
            steps["previous"] = steps["window_start"] = t
            return False
        step, steps["previous"] = t - steps["previous"], t
        steps["small"] = steps["small"] + 1 if step < watchdog.min_step_size else 0
        if steps["small"] >= watchdog.small_steps:
            return True
        steps["count"] += 1
        if steps["count"] == watchdog.step_window:
            span, steps["count"], steps["window_start"] = t - steps["window_start"], 0, t
            return span * watchdog.max_steps_per_sim_second < watchdog.step_window
        return False

    def monitor(root_context):
        t = root_context.get_time()
        c = system.GetMyContextFromRoot(root_context)
        x = c.get_continuous_state_vector().CopyToVector()
        record.add(t, x, c.get_discrete_state(system.held_group).CopyToVector())
        if (
            _first_outside(
                x,
                n,
                system.active,
                lo,
                hi,
                MAX_DISTANCE,
                MAX_SPEED,
                MAX_PITCH,
                model == "quaternion",
            )
            >= 0
        ):
            plant = euler_states(x.reshape(system.count, n)[:, : state_size(model)].T, model).T
            for i in range(system.count):
                reason = reason_outside_envelope(plant[i], MAX_DISTANCE, MAX_SPEED, (lo[i], hi[i]))
                if system.active[i] and reason is not None:
                    system.active[i] = 0
                    failed[i] = (t, reason)
        if stalled(t):
            return EventStatus.Failed(None, f"{_STALLED} t = {t:.4f} s")
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    simulator.Initialize()
    stops = sorted(
        {float(e) for e in ends}
        | {
            float(t)
            for m in system.missions
            for t in (m.push_start, m.push_end)
            if m.push_end > m.push_start and 0 < t < m.end_time
        }
    )
    for stop in stops:
        if not np.any(system.active):
            break
        try:
            simulator.AdvanceTo(stop)
        except RuntimeError:
            # The batch's steps stalled (a mission too stiff for the integrator), or Drake
            # stopped it (error control below its minimum step): one mission's trouble. The
            # ones still flying are flown again alone, each to its own verdict (_fly_group).
            return record, failed, simulator.get_num_steps_taken(), True
        finished = (ends <= stop) & (system.active == 1)
        if np.any(finished):
            system.active[finished] = 0
            # The derivative cached for this state still moves the finished missions.
            sub.SetContinuousState(sub.get_continuous_state_vector().CopyToVector())
    return record, failed, simulator.get_num_steps_taken(), False


def _logs(system, i, recorded, end, log_period) -> TrackingLogs:
    all_times, all_states, all_held = recorded
    keep = all_times <= end + 1e-12
    times = all_times[keep]
    n = system.n
    states = all_states[keep, i * n : (i + 1) * n].T
    held = all_held[keep][:, [i, system.count + i]].T
    changes = np.nonzero(np.any(held[:, 1:] != held[:, :-1], axis=0))[0]

    def sampler(at):
        x = piecewise_cubic(times, states, at, changes)
        # The discrete state recorded at the end of the step that reaches a time.
        step_end = np.searchsorted(times, at, side="left")
        return TrackingLogs(
            **system.mission_signals(i, at, x, held[0, step_end], held[1, step_end]),
            sampler=sampler,
        )

    return sampler(sample_times(float(times[-1]), log_period))


def fly_batch(scenarios, *, plans=None) -> list[BatchOutcome]:
    """Flies ``scenarios`` (resolved or not) together; one BatchOutcome per scenario, in order.

    Each mission is planned (mission.plan_mission) and flown with its own
    forest, trajectory, vehicle, gains, disturbances and end time, as
    mission.fly would fly it with backend fused, but integrated in one
    BatchedQuadrotorLoops with the first scenario's simulator settings
    (every scenario of a batch must share them, and the state layout:
    derivative mode and motor lag). A mission that leaves the envelope
    (mission.fly's: non-finite, 5 m outside the map, pitch at the Euler
    singularity) stops there with a SimulationDiverged; the others go on. When the
    batch's steps stall (simulation.Watchdog's step tests: a mission too stiff for the
    integrator), the missions still flying are flown again alone, each with its watchdog.
    plans: (plan, trajectory) per scenario, when already planned.
    """
    from quad_drake.mission import FlightResult, _initial_state, compute_metrics, plan_mission

    start = time.perf_counter()
    outcomes = [BatchOutcome() for _ in scenarios]
    flying = []
    for k, scenario in enumerate(scenarios):
        try:
            scenario = scenario.resolved()
            plan, trajectory = plan_mission(scenario) if plans is None else plans[k]
            # Offline missions only: the campaign flies an online one alone.
            assert trajectory is not None
            reference = with_hold(trajectory.position, scenario.hold_time)
            samples = reference.end_time() / scenario.output.log_period
            if samples > MAX_LOG_SAMPLES:
                raise ConfigError(
                    f"the run would log {samples:.3g} samples (> "
                    f"{MAX_LOG_SAMPLES:.0e}) at output.log_period = "
                    f"{scenario.output.log_period!r} s"
                )
            mission = _mission(scenario, reference)
            plant_state = plant_state_from_euler(_initial_state(scenario), scenario.plant_model)
            mission.x0[: plant_state.size] = plant_state
            flying.append((k, scenario, plan, trajectory, mission))
        except Exception as e:  # noqa: BLE001 - one mission's error is its outcome
            outcomes[k].error = e
    groups: dict[tuple, list] = {}
    for entry in flying:
        scenario, mission = entry[1], entry[4]
        config = scenario.simulator
        key = (
            mission.x0.size,
            scenario.plant_model,
            config.integration_scheme,
            config.accuracy,
            config.max_step_size,
            config.use_error_control,
        )
        groups.setdefault(key, []).append(entry)
    for entries in groups.values():
        _fly_group(entries, outcomes, compute_metrics, FlightResult)
    wall = time.perf_counter() - start
    for outcome in outcomes:
        if outcome.result is not None:
            outcome.result.stats["batch_wall_time"] = wall
    return outcomes


def _alone(scenario, plan, trajectory) -> BatchOutcome:
    """A mission of a stopped batch, flown alone with the fused loop (and its own watchdog)."""
    from quad_drake.mission import fly

    try:
        return BatchOutcome(
            result=fly(
                dataclasses.replace(scenario, backend="fused"), plan=plan, trajectory=trajectory
            )
        )
    except Exception as e:  # noqa: BLE001 - one mission's error is its outcome
        return BatchOutcome(error=e)


def _fly_group(entries, outcomes, compute_metrics, FlightResult):
    start = time.perf_counter()
    try:
        system = BatchedQuadrotorLoops([entry[4] for entry in entries])
    except Exception as e:  # noqa: BLE001 - the missions' outcome, not the campaign's end
        for entry in entries:
            outcomes[entry[0]].error = e
        return
    lo = np.array([np.asarray(e[1].world.bounds.min) - DIVERGENCE_SLACK for e in entries])
    hi = np.array([np.asarray(e[1].world.bounds.max) + DIVERGENCE_SLACK for e in entries])
    record, failed, steps, stopped = _simulate(system, entries[0][1].simulator, (lo, hi))
    wall = time.perf_counter() - start
    recorded = record.arrays()
    for i, (k, scenario, plan, trajectory, mission) in enumerate(entries):
        if stopped and system.active[i] and i not in failed:
            outcomes[k] = _alone(scenario, plan, trajectory)
            continue
        try:
            end = failed[i][0] if i in failed else mission.end_time
            logs = _logs(system, i, recorded, end, scenario.output.log_period)
            if i in failed:
                raise SimulationDiverged(
                    f"simulation diverged at t = {failed[i][0]:.4f} s: {failed[i][1]}", logs
                )
            stats = {
                "wall_time": wall / len(entries),
                "steps": steps,
                "realtime_ratio": mission.end_time * len(entries) / wall,
            }
            metrics = compute_metrics(scenario, plan, trajectory, logs, stats)
            outcomes[k].result = FlightResult(
                scenario=scenario,
                plan=plan,
                trajectory=trajectory,
                logs=logs,
                metrics=metrics,
                stats=stats,
            )
        except Exception as e:  # noqa: BLE001 - one mission's error is its outcome
            outcomes[k].error = e
