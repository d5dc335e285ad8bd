"""The error-state EKF (quad_drake.estimation, docs/equations.md §15) on the project's IMU and
mocap, flying the tracking loop on the true state: consistency (NEES against chi-square
bounds), accuracy against the raw mocap, bias learning, dropouts and latency, bad configs.

The truth is the plant's kinematics output logged at every IMU tick; each estimate is paired
with the truth at the time it is of (its estimate_time output); estimated_state, carried to
the time it is read at, with the truth logged at that time. Attitude errors are computed
with SciPy's rotations (independent of the filter's quaternion helpers).
"""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput
from scipy.spatial.transform import Rotation
from scipy.stats import chi2
from sim_helpers import quintic_move

from quad_drake.config import ConfigError
from quad_drake.estimation import ErrorStateEkf, EstimatorConfig
from quad_drake.sensors import ImuConfig, MocapConfig, Sensors
from quad_drake.simulation import add_tracking_loop

START = np.array([0.0, 0.0, 1.0])
BURN_IN = 2.0  # s: the filter's start from its initial covariance is not judged
#: One independent sample per second: the NEES's 1/e autocorrelation time measured on these
#: flights is 0.46 s (attitude error 1.3 s, velocity 0.36 s, position 0.25 s).
DECORRELATION = 1.0  # s


def fly(duration, imu, mocap, estimator=None):
    """The tracking loop (controller on the true state) on a 2.2 m quintic move (3 s, then a
    hold), with the sensors and the EKF; returns the logs at every IMU tick."""
    estimator = estimator or EstimatorConfig(enabled=True)
    builder = DiagramBuilder()
    loop = add_tracking_loop(
        builder,
        trajectory=quintic_move(START, [2, 1, 2], 3.0, duration),
        sensors=Sensors(imu, mocap),
        recording="periodic",
        log_period=0.1,
    )
    x0 = np.concatenate([START, np.zeros(9)])
    ekf = builder.AddNamedSystem(
        "ekf", ErrorStateEkf(estimator, imu, mocap, loop.plant.params.gravity, x0)
    )
    builder.Connect(loop.imu.imu_output_port, ekf.imu_input_port)
    builder.Connect(loop.mocap.mocap_output_port, ekf.mocap_input_port)
    ports = {
        "estimate": ekf.estimate_output_port,
        "time": ekf.estimate_time_output_port,
        "P": ekf.covariance_output_port,
        "estimated_state": ekf.estimated_state_output_port,
        "kinematics": loop.plant.kinematics_output_port,
        "state": loop.plant.state_output_port,
    }
    loggers = {n: LogVectorOutput(p, builder, 1.0 / imu.rate) for n, p in ports.items()}
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(
        SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-6, max_step_size=0.01),
        simulator,
    )
    context = simulator.get_mutable_context()
    loop.plant.SetFromEuler(loop.plant.GetMyMutableContextFromRoot(context), x0)
    simulator.AdvanceTo(duration)
    logs = {n: lg.FindLog(context).data() for n, lg in loggers.items()}
    t = loggers["kinematics"].FindLog(context).sample_times()
    # Logged at t (before that instant's updates), an estimate is of estimate_time <= t.
    at = np.searchsorted(t, logs["time"][0] - 1e-9)
    assert np.allclose(t[at], logs["time"][0], atol=1e-9)
    logs["truth"] = logs["kinematics"][:, at]
    # estimated_state is carried to the time it is read at: the truth logged with it.
    logs["true_state"] = logs["state"]
    logs["true_state_then"] = logs["state"][:, at]  # the rates are the latest sample's
    logs["t"] = logs["time"][0]
    logs["counters"] = ekf.counters(ekf.GetMyContextFromRoot(context))
    imu_x = loop.imu.GetMyContextFromRoot(context).get_discrete_state(0).CopyToVector()
    logs["true_biases"] = imu_x[6:12]  # the IMU's own biases at the end
    logs["duration"] = duration
    return logs


def errors(logs):
    """The 9-dim error (position, velocity, attitude as a body-frame rotation vector) and
    its NEES against P's 9 x 9 block, at each logged estimate."""
    truth, est = logs["truth"], logs["estimate"]
    R_true = Rotation.from_matrix(
        np.stack([truth[6:15, i].reshape(3, 3).T for i in range(truth.shape[1])])
    )
    R_est = Rotation.from_quat(np.stack([est[[7, 8, 9, 6], i] for i in range(est.shape[1])]))
    e = np.vstack(
        [truth[0:3] - est[0:3], truth[3:6] - est[3:6], (R_est.inv() * R_true).as_rotvec().T]
    )
    nees = np.array(
        [
            e[:, i] @ np.linalg.solve(logs["P"][:, i].reshape(15, 15)[:9, :9], e[:, i])
            for i in range(e.shape[1])
        ]
    )
    return e, nees


def nees_bounds(duration):
    """The two-sided 99 % bounds of the time-averaged NEES: chi2(9 N) / N, N independent
    samples (one per DECORRELATION)."""
    n = int((duration - BURN_IN) / DECORRELATION)
    return chi2.ppf(0.005, 9 * n) / n, chi2.ppf(0.995, 9 * n) / n


@pytest.fixture(scope="module")
def flight():
    return fly(12.0, ImuConfig(enabled=True, seed=0), MocapConfig(enabled=True, seed=100))


def test_nees_is_within_its_chi_square_bounds(flight):
    e, nees = errors(flight)
    judged = flight["t"] >= BURN_IN
    low, high = nees_bounds(flight["duration"])
    assert low < nees[judged].mean() < high, (nees[judged].mean(), low, high)
    # and per sample: the 95 % bound of chi2(9) holds for most samples (correlated, so not
    # exactly 95 %: measured 0.82-0.95 over seeds 0-2)
    inside = np.mean(nees[judged] < chi2.ppf(0.95, 9))
    assert 0.75 < inside < 0.995, inside


def test_estimate_beats_the_raw_mocap(flight):
    e, _ = errors(flight)
    judged = flight["t"] >= BURN_IN
    rms = np.sqrt(np.mean(e[:, judged] ** 2, axis=1))
    mocap = MocapConfig()
    # Raw mocap: position_std per axis; measured here 0.51 mm (3 axes) against 1.73 mm.
    assert np.linalg.norm(rms[0:3]) < 0.5 * math.sqrt(3) * mocap.position_std
    # Attitude: measured 0.97 mrad against the mocap's 8.7 mrad (3 axes).
    assert np.linalg.norm(rms[6:9]) < 0.3 * math.sqrt(3) * mocap.attitude_std
    # Velocity (not measured at all): a few mm/s at speeds up to 1.2 m/s.
    assert np.linalg.norm(rms[3:6]) < 0.01


def test_estimated_state_is_the_plants_euler_view(flight):
    """The controllers' view: angles and Euler rates as the plant's `state` output gives
    them (sign conventions of laws/rotation.py), within the estimate's accuracy."""
    x, truth = flight["estimated_state"], flight["true_state"]
    judged = flight["t"] >= BURN_IN
    assert np.max(np.abs(x[0:3, judged] - truth[0:3, judged])) < 3e-3  # m
    assert np.max(np.abs(x[3:6, judged] - truth[3:6, judged])) < 5e-3  # rad
    assert np.max(np.abs(x[6:9, judged] - truth[6:9, judged])) < 0.02  # m/s
    # Rates: the gyro's white noise (1.7e-4 rad/s/sqrt(Hz) x sqrt(200 Hz) = 2.4e-3 rad/s per
    # sample) and the bias error.
    then = flight["true_state_then"]
    rate_rms = np.sqrt(np.mean((x[9:12, judged] - then[9:12, judged]) ** 2, axis=1))
    assert np.all(rate_rms < 4e-3), rate_rms


def test_biases_are_learned():
    accel_bias, gyro_bias = [0.15, -0.1, 0.2], [0.01, -0.02, 0.015]  # m/s^2, rad/s
    logs = fly(
        8.0,
        ImuConfig(enabled=True, seed=5, accel_initial_bias=accel_bias, gyro_initial_bias=gyro_bias),
        MocapConfig(enabled=True, seed=105),
    )
    est = logs["estimate"][10:16, -1]
    sd = np.sqrt(logs["P"][:, -1].reshape(15, 15).diagonal()[9:15])
    true = logs["true_biases"]  # the biases have walked a little from their initial values
    error = est - true
    # Within 4 of the filter's own standard deviations, and absolutely: 0.01 m/s^2 and
    # 1 mrad/s (from 0.1-0.2 m/s^2 and 10-20 mrad/s unknown at the start).
    assert np.all(np.abs(error) < 4 * sd), (error, sd)
    assert np.all(np.abs(error[0:3]) < 0.01), error
    assert np.all(np.abs(error[3:6]) < 1e-3), error


def test_dropouts_and_latency_stay_consistent():
    duration = 10.0
    logs = fly(
        duration,
        ImuConfig(enabled=True, seed=7),
        MocapConfig(enabled=True, seed=107, dropout=0.2, latency=0.03),
    )
    c = logs["counters"]
    fixes = duration * 100
    assert abs(c["lost"] - 0.2 * fixes) < 4 * math.sqrt(fixes * 0.2 * 0.8) + 4
    assert c["rejected"] == 0
    e, nees = errors(logs)
    judged = logs["t"] >= BURN_IN
    low, high = nees_bounds(duration)
    assert low < nees[judged].mean() < high, (nees[judged].mean(), low, high)
    rms = np.sqrt(np.mean(e[:, judged] ** 2, axis=1))
    assert np.linalg.norm(rms[0:3]) < math.sqrt(3) * MocapConfig().position_std


def test_dead_reckoning_follows_the_plant():
    """Without mocap fixes (all lost) and with a perfect IMU the filter integrates the
    plant's motion: the second-order increments keep the drift to millimetres in 3 s."""
    imu = ImuConfig(
        enabled=True,
        accel_noise_density=0.0,
        gyro_noise_density=0.0,
        accel_random_walk=0.0,
        gyro_random_walk=0.0,
    )
    est = EstimatorConfig(enabled=True, position_std=1e-3, attitude_std=5e-3)
    logs = fly(3.0, imu, MocapConfig(enabled=True, dropout=0.999999), est)
    assert logs["counters"]["fused"] == 0
    e, _ = errors(logs)
    assert np.max(np.abs(e[0:3])) < 3e-3  # m, after a 2.2 m move
    assert np.max(np.abs(e[3:6])) < 3e-3  # m/s
    # rad: most of it from the first step, which has no earlier sample to extrapolate with
    # (1.3e-4 rad while the controller tilts the vehicle from rest)
    assert np.max(np.abs(e[6:9])) < 4e-4


@pytest.mark.parametrize(
    "field, value",
    [
        ("initial_position_std", 0.0),
        ("initial_velocity_std", -1.0),
        ("initial_attitude_std", math.nan),
        ("initial_accel_bias_std", "x"),
        ("initial_gyro_bias_std", math.inf),
        ("accel_noise_density", -1e-3),
        ("gyro_random_walk", math.nan),
        ("position_std", -1.0),
        ("innovation_gate", -1.0),
        ("enabled", 1),
    ],
)
def test_bad_config_names_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        EstimatorConfig(**{field: value}).validate()


def test_a_perfect_mocap_without_override_is_refused():
    with pytest.raises(ConfigError, match="position_std"):
        ErrorStateEkf(
            EstimatorConfig(), ImuConfig(), MocapConfig(position_std=0.0), 9.81, np.zeros(12)
        )
    with pytest.raises(ConfigError, match="initial_state"):
        ErrorStateEkf(EstimatorConfig(), ImuConfig(), MocapConfig(), 9.81, np.zeros(11))
