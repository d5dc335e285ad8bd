"""Recording at the integrator's steps (quad_drake.recording) against Drake's periodic loggers.

The interpolant is checked on polynomials it must reproduce exactly; the
recorder against LogVectorOutput on runs where both see the same steps
(fixed step, logging period a multiple of it), and against a tighter
simulation where the steps differ; and the point of it all: the
integrator's steps and the flight's metrics do not depend on log_period.
"""

import copy

import numpy as np
import pytest
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import DiagramBuilder

from quad_drake import mission
from quad_drake.controller import BacksteppingGains
from quad_drake.disturbances import Disturbances, MotorConfig, PushConfig, SensorNoiseConfig
from quad_drake.recording import piecewise_cubic
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import add_tracking_loop, sample_times, simulate, simulate_tracking
from quad_drake.trajectory import plan_quintic_trajectory

SIGNALS = ("state", "reference", "rotor_speeds", "thrust_and_torques", "attitude_reference")


def test_piecewise_cubic_reproduces_cubics_on_uneven_steps():
    rng = np.random.default_rng(3)
    times = np.cumsum(rng.uniform(0.01, 0.2, 40))
    coefficients = rng.normal(size=(3, 4))
    cubic = lambda t: np.vstack([np.polyval(c, t) for c in coefficients])  # noqa: E731
    at = np.sort(rng.uniform(times[0], times[-1], 200))
    assert np.allclose(piecewise_cubic(times, cubic(times), at), cubic(at), atol=1e-10)
    # The recorded points themselves come back unchanged.
    assert np.array_equal(piecewise_cubic(times, cubic(times), times), cubic(times))


def test_piecewise_cubic_does_not_cross_a_piece_boundary():
    # A kink at times[10] (a derivative jump): each side is a different cubic.
    times = np.linspace(0.0, 1.0, 21)
    kink = times[10]
    f = lambda t: np.where(t <= kink, t**3, kink**3 + 5.0 * (t - kink))[None]  # noqa: E731
    at = np.linspace(0.0, 1.0, 301)
    exact = piecewise_cubic(times, f(times), at, starts=np.array([10]))
    assert np.allclose(exact, f(at), atol=1e-12)
    # Without the boundary the cubics near the kink mix both sides.
    assert np.max(np.abs(piecewise_cubic(times, f(times), at) - f(at))) > 1e-3
    # Pieces of two and three points get a line and a parabola through them.
    short = piecewise_cubic(times, f(times), at, starts=np.array([1, 3, 10]))
    assert np.allclose(short, f(at), atol=2e-3)


def test_sample_times_end_with_the_end():
    assert np.allclose(sample_times(1.0, 0.25), [0, 0.25, 0.5, 0.75, 1.0])
    assert np.allclose(sample_times(1.1, 0.5), [0, 0.5, 1.0, 1.1])
    assert np.allclose(sample_times(0.3, 0.1), [0, 0.1, 0.2, 0.3])


@pytest.fixture(scope="module")
def short_flight():
    waypoints = np.array([[0.0, 0.0, 0.0], [2.0, 1.0, 1.5], [3.0, -1.0, 2.0]])
    return plan_quintic_trajectory(waypoints, average_speed=1.0, max_acceleration=2.0).position


def _both(trajectory, config, **options):
    steps = simulate_tracking(trajectory, config=config, recording="steps", **options)
    periodic = simulate_tracking(trajectory, config=config, recording="periodic", **options)
    return steps, periodic


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["modular", "fused"])
def test_same_steps_give_the_loggers_values(short_flight, backend):
    """Fixed 2 ms steps and 10 ms logging: the loggers end no step, so both see the same steps."""
    config = SimulatorConfig(
        integration_scheme="runge_kutta3", use_error_control=False, max_step_size=0.002
    )
    steps, periodic = _both(short_flight, config, backend=backend, log_period=0.01)
    _assert_same_samples(steps, periodic, SIGNALS)


def _assert_same_samples(steps, periodic, names):
    # The recorded logs also end at the final time, which the loggers may miss.
    n = len(periodic.time)
    assert len(steps.time) in (n, n + 1)
    assert np.allclose(steps.time[:n], periodic.time, rtol=0, atol=1e-12)
    for name in names:
        assert np.allclose(
            getattr(steps, name)[:, :n], getattr(periodic, name), rtol=0, atol=1e-9
        ), name


@pytest.mark.slow
def test_sensor_noise_and_push_sample_the_discrete_state_like_the_loggers(short_flight):
    """Discrete state (sensor samples, the push's on/off) is taken as the loggers see it."""
    config = SimulatorConfig(
        integration_scheme="runge_kutta3", use_error_control=False, max_step_size=0.002
    )
    disturbances = Disturbances(
        sensor_noise=SensorNoiseConfig(position_std=0.01, attitude_std=0.002, period=0.02, seed=2),
        push=PushConfig(impulse=[0.6, 0.0, 0.0], time=1.0, duration=0.3),
    )
    steps, periodic = _both(short_flight, config, disturbances=disturbances, log_period=0.01)
    _assert_same_samples(steps, periodic, SIGNALS + ("measured_state",))


@pytest.mark.slow
def test_error_controlled_samples_are_as_accurate_as_the_loggers(short_flight):
    """With error control (steps up to 50 ms) the samples between steps are as
    close to a 0.5 ms fixed-step solution as the loggers' samples, whose steps
    the loggers cut to 10 ms: the interpolation adds nothing measurable."""
    loose = SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-4, max_step_size=0.05)
    tight = SimulatorConfig(
        integration_scheme="runge_kutta3", use_error_control=False, max_step_size=5e-4
    )
    reference = simulate_tracking(short_flight, config=tight, recording="periodic", log_period=0.01)
    n = len(reference.time)
    errors = {}
    for recording in ("steps", "periodic"):
        logs = simulate_tracking(short_flight, config=loose, recording=recording, log_period=0.01)
        errors[recording] = [
            np.max(np.abs(getattr(logs, name)[:, :n] - getattr(reference, name)))
            for name in ("state", "rotor_speeds")
        ]
    print("max |state error|, |rotor speed error|:", errors)
    assert errors["steps"][0] < 1e-2  # the angular rates' error: 3.9e-3 rad/s
    for recorded, logged in zip(errors["steps"], errors["periodic"]):
        assert recorded <= 1.5 * logged


@pytest.mark.slow
@pytest.mark.parametrize("attitude_derivatives", ["flatness", "filter"])
def test_fused_batch_sampling_equals_the_ports(short_flight, attitude_derivatives):
    """The fused loop's compiled sampler gives what its output ports give, point by point."""
    logs = {}
    for batch in (True, False):
        builder = DiagramBuilder()
        loop = add_tracking_loop(
            builder,
            trajectory=short_flight,
            yaw=0.3,
            backend="fused",
            gains=BacksteppingGains(attitude_derivatives=attitude_derivatives),
            disturbance=[0.3, -0.2, 0.1, 1e-3, 0.0, -1e-3],
            disturbances=Disturbances(motor=MotorConfig(time_constant=0.02)),
            log_period=0.01,
        )
        assert loop.batch_sampler is not None
        if not batch:
            loop.batch_sampler = None
        diagram = builder.Build()
        logs[batch], _ = simulate(diagram, loop, duration=short_flight.end_time())
    for name in SIGNALS + ("actual_rotor_speeds",):
        assert np.allclose(
            getattr(logs[True], name), getattr(logs[False], name), rtol=0, atol=1e-10
        ), name


@pytest.fixture(scope="module")
def paper():
    return load_scenario(bundled_scenario_path("paper_forest"))


@pytest.mark.slow
def test_metrics_and_steps_do_not_depend_on_log_period(paper):
    results = {}
    for period in (0.01, 1.0):
        scenario = copy.deepcopy(paper)
        scenario.backend = "fused"
        scenario.output.log_period = period
        results[period] = mission.fly(scenario)
    fine, coarse = results[0.01], results[1.0]
    assert fine.stats["steps"] == coarse.stats["steps"]
    assert len(coarse.logs.time) == 39 and coarse.logs.time[-1] == fine.logs.time[-1]
    timing = {"wall_time_s", "sim_to_wall_ratio", "planning_time_s"}
    assert {k: v for k, v in fine.metrics.items() if k not in timing} == {
        k: v for k, v in coarse.metrics.items() if k not in timing
    }
    # The coarse logs are the fine ones at the shared times.
    assert np.allclose(coarse.logs.state[:, :-1], fine.logs.state[:, ::100], atol=1e-12)


@pytest.mark.slow
def test_periodic_loggers_cut_the_steps(paper):
    """What recording at the steps saves on the paper mission."""
    counts = {}
    for recording in ("steps", "periodic"):
        scenario = copy.deepcopy(paper)
        scenario.backend = "fused"
        scenario.output.recording = recording
        counts[recording] = mission.fly(scenario).stats["steps"]
    assert counts["periodic"] >= 3750 > counts["steps"], counts
    print(counts)
