"""The IMU (quad_drake.sensors, docs/equations.md §13): its statistics from a long record.

The white noise and the bias random walk are identified the way an IMU is calibrated, by
the Allan deviation of a long still record (IEEE Std 952; Kalibr's "IMU Noise Model"):
ADEV(tau) = N / sqrt(tau) for a noise density N, K sqrt(tau / 3) for a random walk K. The
accelerometer's truth is the plant's specific force, checked from first principles.
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from quad_drake.config import ConfigError
from quad_drake.params import QuadrotorParams
from quad_drake.plant import QuadrotorPlant, plant_state_from_euler
from quad_drake.sensors import ImuConfig, ImuSensor

P = QuadrotorParams()
G = P.gravity


def _record(config: ImuConfig, count: int, *, force=(0.0, 0.0, G), rates=(0.0, 0.0, 0.0)):
    """``count`` samples (count, 6) of the IMU held still with these true inputs."""
    imu = ImuSensor(config)
    context = imu.CreateDefaultContext()
    imu.specific_force_input_port.FixValue(context, np.asarray(force, float))
    kinematics = np.zeros(18)
    kinematics[6:15] = np.eye(3).ravel()
    kinematics[15:18] = rates
    imu.kinematics_input_port.FixValue(context, kinematics)
    out = np.empty((count, 6))
    for k in range(count):
        update = imu.EvalUniquePeriodicDiscreteUpdate(context)
        context.SetDiscreteState(update.get_vector().CopyToVector())
        out[k] = imu.imu_output_port.Eval(context)
    return out


def _allan_deviation(y: np.ndarray, rate: float, m: int) -> float:
    """Overlapping Allan deviation of the rate samples y at tau = m / rate [s]."""
    tau = m / rate
    theta = np.concatenate([[0.0], np.cumsum(y)]) / rate
    d = theta[2 * m :] - 2 * theta[m:-m] + theta[: -2 * m]
    return math.sqrt(np.sum(d * d) / (2 * tau * tau * len(d)))


def test_white_noise_has_its_density_and_no_correlation():
    config = ImuConfig(enabled=True, accel_random_walk=0.0, gyro_random_walk=0.0, seed=3)
    y = _record(config, 40000)
    noise = y - np.array([0.0, 0.0, G, 0.0, 0.0, 0.0])
    rate = config.rate
    expected = np.array([config.accel_noise_density] * 3 + [config.gyro_noise_density] * 3)
    np.testing.assert_allclose(noise.std(axis=0), expected * math.sqrt(rate), rtol=0.02)
    assert np.all(np.abs(noise.mean(axis=0)) < 4 * expected * math.sqrt(rate / len(y)))
    # White: no correlation between successive samples or between axes.
    for axis in range(6):
        lag1 = np.corrcoef(noise[:-1, axis], noise[1:, axis])[0, 1]
        assert abs(lag1) < 4 / math.sqrt(len(y)), (axis, lag1)
    cross = np.corrcoef(noise.T)[np.triu_indices(6, 1)]
    assert np.all(np.abs(cross) < 4 / math.sqrt(len(y)))
    # Allan deviation N / sqrt(tau) at 0.05 s and 1 s.
    for m in (10, 200):
        for axis in (0, 5):
            got = _allan_deviation(noise[:, axis], rate, m)
            assert got == pytest.approx(expected[axis] / math.sqrt(m / rate), rel=0.08)


def test_bias_random_walk_has_its_allan_slope():
    config = ImuConfig(enabled=True, accel_noise_density=0.0, gyro_noise_density=0.0, seed=5)
    y = _record(config, 40000)  # 200 s
    drift = y - np.array([0.0, 0.0, G, 0.0, 0.0, 0.0])
    rate = config.rate
    steps = np.diff(drift, axis=0)
    expected = np.array([config.accel_random_walk] * 3 + [config.gyro_random_walk] * 3)
    np.testing.assert_allclose(steps.std(axis=0), expected / math.sqrt(rate), rtol=0.02)
    # Allan deviation K sqrt(tau / 3) at tau = 1 s (200 samples), over the six axes (each
    # estimate alone has ~10 % scatter at 200 s of record).
    ratios = [
        _allan_deviation(drift[:, a], rate, 200) / (expected[a] * math.sqrt(1.0 / 3))
        for a in range(6)
    ]
    assert np.mean(ratios) == pytest.approx(1.0, rel=0.1), ratios


def test_initial_bias_range_and_seed():
    config = ImuConfig(
        enabled=True,
        accel_initial_bias=[0.1, -0.2, 0.3],
        gyro_initial_bias=[0.01, 0.0, -0.02],
        accel_noise_density=0.0,
        gyro_noise_density=0.0,
        accel_random_walk=0.0,
        gyro_random_walk=0.0,
    )
    y = _record(config, 3, rates=(0.5, 0.0, 0.0))
    np.testing.assert_allclose(y[-1], [0.1, -0.2, G + 0.3, 0.51, 0.0, -0.02], atol=1e-12)
    clipped = _record(
        dataclasses.replace(config, accel_range=5.0, gyro_range=1.0),
        2,
        force=(0.0, 0.0, 100.0),
        rates=(-3.0, 0.0, 0.0),
    )
    assert clipped[-1, 2] == 5.0 and clipped[-1, 3] == -1.0
    a = _record(ImuConfig(seed=7), 50)
    np.testing.assert_array_equal(a, _record(ImuConfig(seed=7), 50))
    assert not np.array_equal(a, _record(ImuConfig(seed=8), 50))


def test_bad_config_names_the_field():
    with pytest.raises(ConfigError, match=r"imu.rate = 0"):
        ImuConfig(rate=0).validate()
    with pytest.raises(ConfigError, match=r"imu.rate = 1e\+300 Hz: at most 10000 Hz"):
        ImuConfig(rate=1e300).validate()
    with pytest.raises(ConfigError, match=r"imu.gyro_noise_density = -1"):
        ImuConfig(gyro_noise_density=-1).validate()
    with pytest.raises(ConfigError, match=r"imu.accel_initial_bias"):
        ImuConfig(accel_initial_bias=[0.0]).validate()


@pytest.mark.parametrize("model", ["newton_euler", "quaternion"])
def test_specific_force_is_thrust_and_disturbance_over_mass_in_the_body_frame(model):
    plant = QuadrotorPlant(P, model=model)
    rng = np.random.default_rng(1)
    for _ in range(5):
        x = np.zeros(12)
        x[3:6] = rng.uniform(-1.0, 1.0, 3)
        x[6:12] = rng.uniform(-2, 2, 6)
        context = plant.CreateDefaultContext()
        plant.SetFromEuler(context, x)
        w = rng.uniform(150, 250, 4)
        plant.rotor_speeds_input_port.FixValue(context, w)
        force = rng.normal(size=3)
        plant.disturbance_input_port.FixValue(context, np.r_[force, 0.0, 0.0, 0.0])
        R = np.array(plant.kinematics_output_port.Eval(context)[6:15]).reshape(3, 3).T
        # Gravity is not felt; the thrust is along b3 whatever the attitude.
        expected = np.array([0.0, 0.0, P.Kf * np.sum(w**2) / P.mass]) + R.T @ force / P.mass
        np.testing.assert_allclose(
            plant.specific_force_output_port.Eval(context), expected, atol=1e-12
        )
    free = plant.CreateDefaultContext()
    plant.rotor_speeds_input_port.FixValue(free, np.zeros(4))
    np.testing.assert_allclose(plant.specific_force_output_port.Eval(free), 0.0, atol=1e-15)


def test_in_a_diagram_the_imu_holds_sample_k_over_its_period():
    b = DiagramBuilder()
    plant = b.AddSystem(QuadrotorPlant(P, model="quaternion"))
    speeds = b.AddSystem(ConstantVectorSource(np.full(4, P.hover_rotor_speed() + 1.0)))
    config = ImuConfig(enabled=True, rate=100.0, seed=2)
    imu = b.AddSystem(ImuSensor(config))
    b.Connect(speeds.get_output_port(), plant.rotor_speeds_input_port)
    b.Connect(plant.specific_force_output_port, imu.specific_force_input_port)
    b.Connect(plant.kinematics_output_port, imu.kinematics_input_port)
    simulator = Simulator(b.Build())
    context = simulator.get_mutable_context()
    plant.SetFromEuler(
        plant.GetMyMutableContextFromRoot(context),
        plant_state_from_euler(np.zeros(12), "newton_euler"),
    )
    simulator.AdvanceTo(0.105)
    sample = imu.imu_output_port.Eval(imu.GetMyContextFromRoot(context))
    # Sample 10 (t = 0.1 s) is held until 0.11 s: climbing at constant thrust, level.
    thrust = 4 * P.Kf * (P.hover_rotor_speed() + 1.0) ** 2 / P.mass
    assert abs(sample[2] - thrust) < 6 * config.accel_noise_density * math.sqrt(100.0) + 0.01
    index = imu.GetMyContextFromRoot(context).get_discrete_state_vector().GetAtIndex(12)
    assert index == 11  # samples 0..10 taken
