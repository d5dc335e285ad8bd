"""Disturbances and model error: gusts, wind drag, push, sensor noise, model error, motor lag.

Checked against first principles or formulas written out here: the Dryden
spectra and autocorrelations of MIL-HDBK-1797, the drag law, the momentum
change of an impulse, the force balance of a hovering vehicle in wind, the
first-order step response, and the characteristic polynomials of the
closed loop with the motor lag.
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize

from quad_drake import mission
from quad_drake.analysis import label_modes, linearize_closed_loop_at_hover
from quad_drake.config import ConfigError
from quad_drake.controller import BacksteppingGains
from quad_drake.disturbances import (
    Disturbances,
    GustConfig,
    ModelErrorConfig,
    MotorConfig,
    MotorDynamics,
    PushConfig,
    PushForce,
    SensorNoiseConfig,
    WindConfig,
    WindForce,
)
from quad_drake.disturbances.sensor import noise_sample
from quad_drake.disturbances.wind import (
    _discretize,
    drag_force_bound,
    dryden_state_space,
    gust_history,
    max_air_speed,
)
from quad_drake.params import QuadrotorParams
from quad_drake.plant import QuadrotorPlant
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import add_tracking_loop, constant_reference, simulate_tracking

FAST = SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-4, max_step_size=0.05)
OS4_MOTOR_TAU = 0.1196  # s, 1 / 8.36 rad/s


def hover_state(z=1.0):
    x0 = np.zeros(12)
    x0[2] = z
    return x0


# ---- Dryden gusts ----------------------------------------------------------


def dryden_psd_shape(component, omega, L, V):
    """MIL-HDBK-1797 Dryden spectra up to a constant factor."""
    if component == "u":
        return 1.0 / (1.0 + (L * omega / V) ** 2)
    return (1.0 + 12.0 * (L * omega / V) ** 2) / (1.0 + 4.0 * (L * omega / V) ** 2) ** 2


@pytest.mark.parametrize("component", ["u", "v", "w"])
def test_dryden_filters_have_the_spectrum_and_variance(component):
    sigma, L, V = 1.3, 7.0, 4.0
    A, B, C = dryden_state_space(component, sigma, L, V)
    omega = np.logspace(-2, 2, 9) * V / L
    gain2 = [abs((C @ np.linalg.solve(1j * w * np.eye(len(A)) - A, B)).item()) ** 2 for w in omega]
    ratio = np.array(gain2) / dryden_psd_shape(component, omega, L, V)
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-9)
    # Stationary variance sigma^2, and the exact discretisation keeps it at any period.
    P = np.linalg.solve(
        np.kron(np.eye(len(A)), A) + np.kron(A, np.eye(len(A))), -(B @ B.T).ravel()
    ).reshape(A.shape)
    assert (C @ P @ C.T).item() == pytest.approx(sigma**2, rel=1e-12)
    for h in (0.01, 0.5, 5.0):
        Ad, Qd = _discretize(A, B, h)
        np.testing.assert_allclose(Ad @ P @ Ad.T + Qd, P, rtol=1e-9, atol=1e-12)


def autocorrelation(x, lag):
    x = x - x.mean()
    return float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x) * len(x) / (len(x) - lag))


def test_gust_samples_have_the_dryden_variance_and_autocorrelation():
    # Mean wind along +y: u is world +y, v (90 deg to its left) is world -x, w is z.
    V, sigma, L, h, D = 10.0, (1.5, 1.0, 0.7), (5.0, 4.0, 3.0), 0.05, 4000.0
    config = WindConfig(
        mean_velocity=[0.0, V, 0.0],
        gusts=GustConfig(intensity=list(sigma), length_scale=list(L), sample_period=h, seed=3),
    )
    _, gusts = gust_history(config, D)
    u, v, w = gusts[1], -gusts[0], gusts[2]
    # MIL-F-8785C autocorrelations, written with MIL-HDBK-1797's L_v = L / 2:
    # R_u = exp(-V t / L_u), R_v = (1 - V t / (4 L_v)) exp(-V t / (2 L_v)).
    rho = {
        "u": lambda t: np.exp(-V * t / L[0]),
        "v": lambda t: (1 - V * t / (4 * L[1])) * np.exp(-V * t / (2 * L[1])),
        "w": lambda t: (1 - V * t / (4 * L[2])) * np.exp(-V * t / (2 * L[2])),
    }
    tau = np.arange(0.0, 60.0, h)
    for name, x, s in (("u", u, sigma[0]), ("v", v, sigma[1]), ("w", w, sigma[2])):
        # Standard error of a sample variance over D seconds of a Gaussian
        # process: sigma^2 sqrt(2 int rho^2 dt / D); allow 5 of them.
        tol = 5 * math.sqrt(2 * 2 * np.trapezoid(rho[name](tau) ** 2, tau) / D)
        assert np.var(x) == pytest.approx(s**2, rel=tol), name
    for t in (0.25, 0.5, 1.0):  # V t / L_u = 0.5, 1, 2
        assert autocorrelation(u, round(t / h)) == pytest.approx(rho["u"](t), abs=0.04)
    for t in (0.4, 0.8, 1.6):  # 1.6 s: the lateral autocorrelation's zero
        assert autocorrelation(v, round(t / h)) == pytest.approx(rho["v"](t), abs=0.04)
    assert abs(np.corrcoef(u, v)[0, 1]) < 0.05 and abs(np.corrcoef(u, w)[0, 1]) < 0.05


def test_gusts_are_seeded_and_a_longer_history_starts_with_a_shorter_one():
    def draw(seed, duration=20.0, intensity=(1.0, 0.8, 0.5)):
        return gust_history(
            WindConfig(
                mean_velocity=[3.0, 0.0, 0.0],
                gusts=GustConfig(intensity=list(intensity), seed=seed),
            ),
            duration,
        )[1]

    a = draw(1)
    assert np.array_equal(a, draw(1))
    assert not np.allclose(a, draw(2))
    np.testing.assert_array_equal(draw(1, duration=50.0)[:, : a.shape[1]], a)
    u_only = draw(1, intensity=(1.0, 0.0, 0.0))
    np.testing.assert_array_equal(u_only[0], a[0])  # each component has its own stream
    assert not np.any(u_only[1:])
    assert not np.any(draw(1, intensity=(0.0, 0.0, 0.0)))


# ---- wind force --------------------------------------------------------------


def test_wind_force_is_the_drag_of_the_relative_wind():
    k, mean = 0.045, np.array([3.0, -4.0, 1.0])
    config = WindConfig(
        mean_velocity=mean.tolist(),
        drag_coefficient=k,
        gusts=GustConfig(intensity=[1.0, 0.5, 0.3], seed=4),
    )
    wind = WindForce(config, duration=10.0)
    times, gusts = gust_history(config, 10.0)
    context = wind.CreateDefaultContext()
    v = np.array([0.5, 1.0, -0.2])
    state = np.zeros(12)
    state[6:9] = v
    wind.state_input_port.FixValue(context, state)
    for t in (0.0, 1.234, 7.5):
        context.SetTime(t)
        air = mean + [np.interp(t, times, g) for g in gusts]
        rel = air - v
        expected = k * math.sqrt(rel @ rel) * rel
        np.testing.assert_allclose(
            wind.disturbance_output_port.Eval(context),
            [*expected, 0.0, 0.0, 0.0],
            rtol=1e-12,
            atol=1e-15,
        )


@pytest.mark.slow
def test_hovering_vehicle_in_1_N_of_wind_tilts_to_balance_it():
    params = QuadrotorParams()
    k = 0.045
    speed = math.sqrt(1.0 / k)  # k |v|^2 = 1 N on the vehicle at rest
    logs = simulate_tracking(
        constant_reference([0.0, 0.0, 1.0], 30.0),
        initial_state=hover_state(),
        config=FAST,
        disturbances=Disturbances(
            wind=WindConfig(mean_velocity=[speed, 0.0, 0.0], drag_coefficient=k)
        ),
    )
    weight = params.mass * params.gravity
    # At rest: thrust (sin(pitch) U1 = -F along x, cos(pitch) U1 = m g) balances drag and weight.
    assert logs.thrust_and_torques[0, -1] == pytest.approx(math.hypot(weight, 1.0), abs=1e-4)
    assert logs.state[4, -1] == pytest.approx(-math.atan2(1.0, weight), abs=1e-4)
    assert logs.position_error[-1] < 1e-3


@pytest.mark.slow
def test_drag_force_bound_holds_on_a_gusty_flight():
    k, dt = 0.045, 0.01
    config = WindConfig(
        mean_velocity=[4.0, 2.0, 0.0],
        drag_coefficient=k,
        gusts=GustConfig(intensity=[1.5, 1.5, 0.8], seed=5),
    )
    # Logged at 1 ms; the bound sees only every 10th sample (a 10 ms log), so
    # it must also cover the drag between the samples it was given.
    logs = simulate_tracking(
        constant_reference([0.0, 0.0, 1.0], 10.0),
        initial_state=hover_state(),
        config=FAST,
        disturbances=Disturbances(wind=config),
        log_period=0.001,
    )
    w_max = max_air_speed(config, 10.0)
    v = logs.state[6:9]
    sampled = float(np.max(np.linalg.norm(v[:, ::10], axis=0)))
    bound = drag_force_bound(k, w_max, sampled, 30.0, 0.53, dt)
    times, gusts = gust_history(config, 10.0)
    air = np.array(config.mean_velocity)[:, None] + [np.interp(logs.time, times, g) for g in gusts]
    actual = float(np.max(k * np.sum((air - v) ** 2, axis=0)))
    assert actual <= bound <= k * (w_max + np.max(np.linalg.norm(v, axis=0)) + 1.0) ** 2
    assert drag_force_bound(k, 3.0, 2.0, 30.0, 0.53, 0.0) == pytest.approx(k * 25.0)


# ---- push ----------------------------------------------------------------------


def test_push_changes_the_momentum_by_the_impulse():
    """A hovering plant (thrust = weight, no controller): only the pulse acts."""
    impulse = np.array([0.3, -0.2, 0.1])
    config = PushConfig(impulse=impulse.tolist(), time=0.523, duration=0.0371)
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", QuadrotorPlant())
    rotors = b.AddSystem(ConstantVectorSource(plant.hover_rotor_speeds()))
    push = b.AddNamedSystem("push", PushForce(config))
    b.Connect(rotors.get_output_port(), plant.rotor_speeds_input_port)
    b.Connect(push.disturbance_output_port, plant.disturbance_input_port)
    simulator = Simulator(b.Build())
    # Error-controlled steps up to 0.1 s, longer than the pulse.
    ApplySimulatorConfig(
        SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-4, max_step_size=0.1),
        simulator,
    )
    end = 1.0
    for t in (*push.edges, end):
        simulator.AdvanceTo(t)
    x = plant.GetMyContextFromRoot(simulator.get_context()).get_continuous_state_vector()
    x = x.CopyToVector()
    m = plant.params.mass
    np.testing.assert_allclose(m * x[6:9], impulse, atol=1e-12)
    # The velocity ramps up during the pulse: x(end) = (J / m) (end - t0 - duration / 2).
    np.testing.assert_allclose(
        x[:3], impulse / m * (end - config.time - config.duration / 2), atol=1e-12
    )
    np.testing.assert_allclose(x[3:6], 0.0, atol=1e-15)


def test_tracking_loop_exposes_the_push_edges_and_sums_the_forces():
    b = DiagramBuilder()
    push = PushConfig(impulse=[0.1, 0.0, 0.0], time=2.0, duration=0.1)
    loop = add_tracking_loop(
        b,
        trajectory=constant_reference([0, 0, 1], 5.0),
        disturbance=[0.1, 0, 0, 0, 0, 0],
        disturbances=Disturbances(push=push, wind=WindConfig(mean_velocity=[1.0, 0.0, 0.0])),
    )
    assert loop.breakpoints == (2.0, 2.1)
    names = {s.get_name() for s in b.Build().GetSystems()}
    assert {"disturbance", "wind", "push", "disturbance_sum"} <= names
    assert (
        add_tracking_loop(
            DiagramBuilder(), trajectory=constant_reference([0, 0, 1], 5.0)
        ).breakpoints
        == ()
    )


# ---- sensor noise ----------------------------------------------------------

SENSOR = SensorNoiseConfig(
    seed=7,
    period=0.005,
    position_std=0.01,
    attitude_std=0.002,
    velocity_std=0.02,
    rate_std=0.01,
    position_bias=[0.01, 0.0, -0.02],
    attitude_bias=[0.0, 0.003, 0.0],
    velocity_bias=[0.0, 0.0, 0.05],
    rate_bias=[0.001, 0.0, 0.0],
)


@pytest.mark.slow
def test_controller_sees_state_plus_bias_plus_held_noise_and_logs_keep_the_truth():
    def run():
        return simulate_tracking(
            constant_reference([0.0, 0.0, 1.0], 2.0),
            initial_state=hover_state(),
            config=FAST,
            disturbances=Disturbances(sensor_noise=SENSOR),
        )

    logs = run()
    noise = logs.measured_state - logs.state - np.asarray(SENSOR.bias)[:, None]
    # A log sample at t = k period is published before that instant's update:
    # it shows the sample held over the step that ended there, k - 1.
    k = np.round(logs.time / SENSOR.period).astype(int)
    expected = np.column_stack([noise_sample(SENSOR, max(i - 1, 0)) for i in k])
    np.testing.assert_allclose(noise, expected, atol=1e-12)
    # The noise itself: zero mean, the configured std, uncorrelated between samples.
    for group, rows in (
        ("position", slice(0, 3)),
        ("attitude", slice(3, 6)),
        ("velocity", slice(6, 9)),
        ("rate", slice(9, 12)),
    ):
        samples = np.stack([noise_sample(SENSOR, i)[rows] for i in range(2000)])
        std = getattr(SENSOR, f"{group}_std")
        # 6000 draws: the sample std's standard error is std / sqrt(2 n) = 0.9 %.
        assert samples.std() == pytest.approx(std, rel=0.05), group
        assert abs(samples.mean()) < 5 * std / math.sqrt(samples.size)
        lag1 = np.corrcoef(samples[:-1].ravel(), samples[1:].ravel())[0, 1]
        assert abs(lag1) < 0.05
    # Seeded: the same run again (a fresh Context) is identical.
    again = run()
    np.testing.assert_array_equal(again.measured_state, logs.measured_state)
    np.testing.assert_array_equal(again.state, logs.state)


def test_sensor_noise_seed_changes_the_noise():
    other = dataclasses.replace(SENSOR, seed=8)
    assert not np.allclose(noise_sample(SENSOR, 5), noise_sample(other, 5))
    np.testing.assert_array_equal(noise_sample(SENSOR, 5), noise_sample(SENSOR, 5))


# ---- model error -----------------------------------------------------------


def _with_backend(path, backend):
    scenario = load_scenario(path)
    scenario.backend = backend
    return scenario


def test_model_error_scales_the_plant_and_leaves_the_controller_nominal(tmp_path):
    factors = dict(mass=1.15, Ixx=1.3, Iyy=1.25, Izz=1.2, Kf=0.95, Km=1.1, Jr=2.0)
    nominal = QuadrotorParams()
    scaled = ModelErrorConfig(**factors).apply(nominal)
    for name, f in factors.items():
        assert getattr(scaled, name) == pytest.approx(getattr(nominal, name) * f)
    assert scaled.arm_length == nominal.arm_length
    path = tmp_path / "open.yaml"
    path.write_text(
        "world: {bounds: {min: [-1, -1, 0], max: [4, 4, 3]}}\n"
        "start: [0, 0, 0]\ngoal: [3, 2, 1]\n"
        "model_error: {mass: 1.15, Ixx: 1.3, Iyy: 1.25, Izz: 1.2, Kf: 0.95, "
        "Km: 1.1, Jr: 2.0}\nbackend: modular\n"
    )
    built = mission.build_mission_diagram(load_scenario(path))
    assert built.loop.plant.params == scaled
    assert built.loop.controller.params == nominal
    fused = mission.build_mission_diagram(_with_backend(path, "fused"))
    assert (fused.loop.plant.plant_params, fused.loop.plant.params) == (scaled, nominal)


def test_heavier_plant_needs_more_thrust_at_hover():
    plant = ModelErrorConfig(mass=1.15).apply(QuadrotorParams())
    logs = simulate_tracking(
        constant_reference([0.0, 0.0, 1.0], 20.0),
        initial_state=hover_state(),
        config=FAST,
        plant_params=plant,
    )
    assert logs.thrust_and_torques[0, -1] == pytest.approx(plant.mass * plant.gravity, rel=1e-4)
    assert logs.position_error[-1] < 5e-3  # the z integral is still settling


# ---- motor lag -------------------------------------------------------------


def test_motor_step_response_is_first_order():
    tau, command = OS4_MOTOR_TAU, 150.0
    motor = MotorDynamics(tau)
    assert not motor.HasDirectFeedthrough(0, 0)
    context = motor.CreateDefaultContext()
    motor.rotor_speed_commands_input_port.FixValue(context, np.full(4, command))
    simulator = Simulator(motor, context)
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    for t in (0.05, tau, 0.3, 0.6):
        simulator.AdvanceTo(t)
        np.testing.assert_allclose(
            motor.rotor_speeds_output_port.Eval(context),
            command * (1 - math.exp(-t / tau)),
            rtol=1e-8,
        )
    # Linearizes (AutoDiffXd) at an equilibrium: A = -I / tau, B = I / tau.
    context.SetContinuousState(np.full(4, command))
    lin = Linearize(motor, context)
    np.testing.assert_allclose(lin.A(), -np.eye(4) / tau, rtol=1e-12)
    np.testing.assert_allclose(lin.B(), np.eye(4) / tau, rtol=1e-12)


def test_motor_starts_at_the_plant_hover_speed_in_the_loop():
    b = DiagramBuilder()
    loop = add_tracking_loop(
        b,
        trajectory=constant_reference([0, 0, 1], 1.0),
        disturbances=Disturbances(motor=MotorConfig(time_constant=0.05)),
    )
    context = loop.motor.CreateDefaultContext()
    np.testing.assert_allclose(
        loop.motor.rotor_speeds_output_port.Eval(context), loop.plant.hover_rotor_speeds()
    )
    logs = simulate_tracking(
        constant_reference([0.0, 0.0, 1.0], 1.0),
        config=FAST,
        initial_state=hover_state(),
        disturbances=Disturbances(motor=MotorConfig(time_constant=0.05)),
    )
    assert logs.actual_rotor_speeds.shape == logs.rotor_speeds.shape
    assert logs.position_error.max() < 1e-9  # started in equilibrium, stays there


def motor_lag_gains() -> BacksteppingGains:
    return load_scenario(bundled_scenario_path("paper_forest_motor_lag")).controller


def characteristic_roots(gains, axis, outer=None, tau=OS4_MOTOR_TAU):
    """Closed-loop roots of one channel with the lag 1 / (tau s + 1) (equations.md §2.1).

    The inner loop is s^2 y = u (delayed), u = K_P e + K_D de + K_I int e with
    K_D = c_a + c_b, K_P = c_a c_b + 1 + lambda, K_I = lambda c_b and no rate
    feed-forward at hover: D(s) = tau s^4 + s^3 + K_D s^2 + K_P s + K_I. With
    an outer position loop (x over pitch, y over roll) the channel's
    polynomial is s^3 D(s) + (K_P s + K_I)(K_D' s^2 + K_P' s + K_I').
    """

    def pid(ca, cb, lam):
        return ca + cb, ca * cb + 1 + lam, lam * cb

    kd, kp, ki = pid(*gains.channel(axis))
    inner = np.poly1d([tau, 1.0, kd, kp, ki])
    if outer is None:
        return inner.r
    kd2, kp2, ki2 = pid(*gains.channel(outer))
    return (np.poly1d([1, 0, 0, 0]) * inner + np.poly1d([kp, ki]) * np.poly1d([kd2, kp2, ki2])).r


def test_motor_lag_gains_are_stable_at_hover_and_the_defaults_are_not():
    gains = motor_lag_gains()
    lin = linearize_closed_loop_at_hover(gains=gains, motor_time_constant=OS4_MOTOR_TAU)
    assert len(lin.state_names) == 22
    ev, labels = label_modes(lin)
    assert ev.real.max() < -0.5
    expected = {
        "x-pitch": characteristic_roots(gains, "pitch", "x"),
        "y-roll": characteristic_roots(gains, "roll", "y"),
        "z": characteristic_roots(gains, "z"),
        "yaw": characteristic_roots(gains, "yaw"),
    }
    for channel, roots in expected.items():
        got = np.sort_complex(
            np.array([e for e, lab in zip(ev, labels) if lab.startswith(channel)])
        )
        np.testing.assert_allclose(got, np.sort_complex(roots), rtol=1e-6, atol=1e-6)
    default = linearize_closed_loop_at_hover(motor_time_constant=OS4_MOTOR_TAU)
    assert np.linalg.eigvals(default.A).real.max() > 1.0  # c = 25 with the lag: unstable


def test_motor_lag_scenario_is_the_paper_forest():
    lag = load_scenario(bundled_scenario_path("paper_forest_motor_lag"))
    paper = load_scenario(bundled_scenario_path("paper_forest"))
    for key in ("world", "start", "goal", "yaw", "planner", "trajectory", "vehicle"):
        assert getattr(lag, key) == getattr(paper, key), key
    assert lag.motor.time_constant == OS4_MOTOR_TAU


@pytest.mark.slow
def test_paper_mission_with_motor_lag_and_its_gains():
    m = mission.fly(load_scenario(bundled_scenario_path("paper_forest_motor_lag"))).metrics
    assert m["min_clearance_m"] > 0 and not m["collision"]
    assert m["final_position_error_m"] < 0.01
    assert m["max_position_error_m"] < 0.1


# ---- the mission in wind ---------------------------------------------------


@pytest.mark.slow
def test_paper_mission_in_1_N_of_wind_with_gusts():
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    k = scenario.wind.drag_coefficient
    scenario.wind = WindConfig(
        mean_velocity=[math.sqrt(1.0 / k), 0.0, 0.0],
        gusts=GustConfig(intensity=[0.3, 0.3, 0.15], seed=1),
    )
    m = mission.fly(scenario).metrics
    assert m["min_clearance_m"] > 0 and not m["collision"]
    assert m["final_position_error_m"] < 0.01
    calm = (
        (scenario.vehicle.max_thrust() / scenario.vehicle.mass + scenario.vehicle.gravity)
        * scenario.output.log_period**2
        / 8
    )
    assert m["clearance_chord_bound_m"] > calm  # the wind's drag is in the bound


# ---- scenario blocks ---------------------------------------------------------


@pytest.mark.slow
def test_default_scenario_adds_no_disturbance_system():
    assert not Disturbances().is_active and not ModelErrorConfig().is_active
    names = {
        s.get_name()
        for s in mission.build_mission_diagram(
            load_scenario(bundled_scenario_path("paper_forest"))
        ).diagram.GetSystems()
    }
    assert not names & {
        "wind",
        "push",
        "sensor_noise",
        "motor_dynamics",
        "disturbance_sum",
        "disturbance",
    }


@pytest.mark.parametrize(
    "text, message",
    [
        ("wind: {gusts: {intensity: [1, -1, 0]}}", r"wind.gusts.intensity\[1\] = -1"),
        ("wind: {speed: 3}", r"unknown field 'wind.speed'"),
        ("wind: {mean_velocity: [1, 2]}", r"wind.mean_velocity = \[1.0, 2.0\]"),
        ("push: {impulse: [1, 0, 0], duration: 0}", r"push.duration = 0"),
        ("sensor_noise: {seed: -1}", r"sensor_noise.seed = -1"),
        ("sensor_noise: {period: 0}", r"sensor_noise.period = 0"),
        ("model_error: {mass: 0}", r"model_error.mass = 0"),
        ("model_error: {Izz: 3}", r"model_error makes the plant invalid: .*Izz"),
        ("motor: {time_constant: -0.1}", r"motor.time_constant = -0.1"),
    ],
)
def test_bad_disturbance_blocks_name_the_field(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text("world: {}\n" + text + "\n")
    with pytest.raises(ConfigError, match=message):
        load_scenario(path)
