"""The mocap pose source (quad_drake.sensors.MocapSensor, docs/equations.md §13.2): noise,
latency, rate and dropouts, identified from long records."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quad_drake.config import ConfigError
from quad_drake.sensors import MocapConfig, MocapSensor


def _kinematics(position, R):
    k = np.zeros(18)
    k[0:3] = position
    k[6:15] = np.asarray(R).T.ravel()  # the rotation's columns
    return k


def _run(config, inputs):
    """The output (N, 8) after each periodic update, input k fixed before update k."""
    mocap = MocapSensor(config)
    context = mocap.CreateDefaultContext()
    out = np.empty((len(inputs), 8))
    for k, kinematics in enumerate(inputs):
        mocap.kinematics_input_port.FixValue(context, kinematics)
        update = mocap.EvalUniquePeriodicDiscreteUpdate(context)
        context.SetDiscreteState(update.get_vector().CopyToVector())
        out[k] = mocap.mocap_output_port.Eval(context)
    return out


def test_noise_has_its_standard_deviations_and_no_correlation():
    config = MocapConfig(enabled=True, latency=0.0, position_std=2e-3, attitude_std=0.01, seed=4)
    R = Rotation.from_euler("ZYX", [0.7, -0.3, 0.2]).as_matrix()
    p = np.array([1.0, -2.0, 3.0])
    n = 20000
    out = _run(config, [_kinematics(p, R)] * n)
    assert np.all(out[:, 7] == 1.0)
    position_noise = out[:, :3] - p
    np.testing.assert_allclose(position_noise.std(axis=0), 2e-3, rtol=0.03)
    measured = Rotation.from_quat(np.c_[out[:, 4:7], out[:, 3]])  # scalar last
    error = (Rotation.from_matrix(R).inv() * measured).as_rotvec()  # body-frame error
    np.testing.assert_allclose(error.std(axis=0), 0.01, rtol=0.03)
    assert np.all(np.abs(error.mean(axis=0)) < 4 * 0.01 / math.sqrt(n))
    np.testing.assert_allclose(np.linalg.norm(out[:, 3:7], axis=1), 1.0, atol=1e-12)
    both = np.c_[position_noise, error]
    correlation = np.corrcoef(both.T)[np.triu_indices(6, 1)]
    assert np.all(np.abs(correlation) < 4 / math.sqrt(n))
    lag1 = [np.corrcoef(both[:-1, i], both[1:, i])[0, 1] for i in range(6)]
    assert np.all(np.abs(lag1) < 4 / math.sqrt(n))


@pytest.mark.parametrize("latency,rate", [(0.0, 100.0), (0.03, 100.0), (0.012, 250.0)])
def test_latency_delivers_the_pose_of_latency_ago(latency, rate):
    config = MocapConfig(
        enabled=True, rate=rate, latency=latency, position_std=0.0, attitude_std=0.0
    )
    delay = round(latency * rate)
    inputs = [_kinematics([0.01 * k, 0.0, 0.0], np.eye(3)) for k in range(40)]
    out = _run(config, inputs)
    assert np.all(out[:delay, 7] == 0.0)  # nothing has arrived yet
    for k in range(delay, 40):
        assert out[k, 0] == pytest.approx(0.01 * (k - delay), abs=1e-15)
        assert out[k, 7] == 1.0


def test_dropouts_hold_the_last_pose_at_their_rate():
    config = MocapConfig(
        enabled=True, latency=0.0, dropout=0.2, position_std=0.0, attitude_std=0.0, seed=9
    )
    n = 10000
    inputs = [_kinematics([0.001 * k, 0.0, 0.0], np.eye(3)) for k in range(n)]
    out = _run(config, inputs)
    lost = out[:, 7] == 0.0
    # Binomial: 2000 expected, standard deviation 40.
    assert abs(lost.sum() - 0.2 * n) < 4 * math.sqrt(n * 0.2 * 0.8)
    for k in np.nonzero(lost)[0]:
        if k > 0:
            assert out[k, 0] == out[k - 1, 0]  # held
    arrived = ~lost
    np.testing.assert_allclose(out[arrived, 0], 0.001 * np.nonzero(arrived)[0], atol=1e-15)
    # Independent losses: a loss follows a loss as often as anything else.
    follows = np.mean(lost[1:][lost[:-1]])
    assert abs(follows - 0.2) < 4 * math.sqrt(0.2 * 0.8 / lost.sum())


def test_same_seed_same_record():
    inputs = [_kinematics([0.0, 0.0, 1.0], np.eye(3))] * 30
    a = _run(MocapConfig(seed=1, dropout=0.3), inputs)
    np.testing.assert_array_equal(a, _run(MocapConfig(seed=1, dropout=0.3), inputs))
    assert not np.array_equal(a, _run(MocapConfig(seed=2, dropout=0.3), inputs))


def test_bad_config_names_the_field():
    with pytest.raises(ConfigError, match=r"mocap.dropout = 1.0"):
        MocapConfig(dropout=1.0).validate()
    with pytest.raises(ConfigError, match=r"mocap.latency = -0.1"):
        MocapConfig(latency=-0.1).validate()
    with pytest.raises(ConfigError, match=r"mocap.rate = 0"):
        MocapConfig(rate=0).validate()


def test_a_mission_carries_and_logs_both_sensors_on_both_backends(tmp_path):
    import dataclasses

    from scenario_texts import ONE_TRUNK

    from quad_drake.batched import fly_batch
    from quad_drake.mission import fly
    from quad_drake.scenario import load_scenario
    from quad_drake.sensors import ImuConfig

    path = tmp_path / "one_trunk.yaml"
    path.write_text(ONE_TRUNK + "hold_time: 0.5\n")
    base = load_scenario(path)
    carried = dataclasses.replace(
        base, imu=ImuConfig(enabled=True, seed=3), mocap=MocapConfig(enabled=True, seed=4)
    )
    flights = {b: fly(dataclasses.replace(carried, backend=b)) for b in ("modular", "fused")}
    bare = fly(dataclasses.replace(base, backend="fused"))
    for result in flights.values():
        logs = result.logs
        assert logs.imu.shape == (6, logs.time.size) and logs.mocap.shape == (8, logs.time.size)
        # Nothing reads them: the flight is the bare one (to the integrator's tolerance; the
        # sensors' samples end steps).
        assert result.metrics["max_position_error_m"] == pytest.approx(
            bare.metrics["max_position_error_m"], abs=1e-5
        )
        taken = logs.time >= 0.05  # after the first samples
        # A gentle flight: the accelerometer's z near g, the mocap's position that of 10 ms
        # before (at most a few cm at these speeds).
        assert np.all(np.abs(logs.imu[2, taken] - 9.806) < 3.0)
        lag = np.abs(logs.mocap[:3, taken] - logs.state[:3, taken])
        assert np.max(lag) < 0.06 and np.all(logs.mocap[7, taken] == 1.0)
    np.testing.assert_allclose(flights["fused"].logs.imu, flights["modular"].logs.imu, atol=1e-6)
    np.testing.assert_allclose(
        flights["fused"].logs.mocap, flights["modular"].logs.mocap, atol=1e-6
    )
    outcome = fly_batch([carried])[0]
    assert isinstance(outcome.error, ConfigError) and "imu.enabled" in str(outcome.error)
