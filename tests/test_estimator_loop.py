"""The controllers fly on the estimator (docs/equations.md §15): the scenario's `estimator:`
block, its wiring on the modular and fused backends, and what it costs in tracking."""

import numpy as np
import pytest
from pydrake.systems.analysis import SimulatorConfig
from scenario_texts import HOP

from quad_drake import mission
from quad_drake.config import ConfigError
from quad_drake.disturbances import SensorNoiseConfig
from quad_drake.estimation import EstimatorConfig
from quad_drake.scenario import load_scenario
from quad_drake.sensors.config import ImuConfig, MocapConfig

FIXED_STEP = SimulatorConfig(
    integration_scheme="runge_kutta3", use_error_control=False, max_step_size=0.005
)


def _hop(tmp_path, backend="fused", feeds_controller=True, **extra):
    path = tmp_path / "hop.yaml"
    path.write_text(HOP)
    s = load_scenario(path)
    s.imu, s.mocap = ImuConfig(enabled=True, seed=3), MocapConfig(enabled=True, seed=4)
    s.estimator = EstimatorConfig(enabled=True, feeds_controller=feeds_controller)
    s.backend = backend
    for key, value in extra.items():
        setattr(s, key, value)
    return s.validate()


def test_the_controller_flies_on_the_estimate(tmp_path):
    on = mission.fly(_hop(tmp_path))
    beside = mission.fly(_hop(tmp_path, feeds_controller=False))
    for result in (on, beside):
        logs = result.logs
        assert logs.estimated_state is not None
        error = np.linalg.norm(logs.estimated_state[:3] - logs.state[:3], axis=0)
        assert np.sqrt(np.mean(error**2)) < 1e-3  # m; the mocap alone: 1.7 mm RMS
    # On the true state the hop is the ideal one; on the estimate it differs, slightly.
    difference = np.abs(on.logs.state[:3] - beside.logs.state[:3]).max()
    assert 1e-5 < difference < 5e-3
    assert on.metrics["max_position_error_m"] < 0.01
    assert beside.metrics["max_position_error_m"] < on.metrics["max_position_error_m"]


def test_modular_and_fused_fly_the_same_estimate(tmp_path):
    flights = {}
    for backend in ("modular", "fused"):
        flights[backend] = mission.fly(_hop(tmp_path, backend, simulator=FIXED_STEP)).logs
    np.testing.assert_allclose(flights["fused"].state, flights["modular"].state, atol=1e-9)
    np.testing.assert_allclose(
        flights["fused"].estimated_state, flights["modular"].estimated_state, atol=1e-9
    )


@pytest.mark.parametrize(
    "change, message",
    [
        ({"imu": ImuConfig(enabled=False)}, "estimator.enabled = true needs imu.enabled"),
        ({"mocap": MocapConfig(enabled=False)}, "needs imu.enabled and mocap.enabled"),
        ({"sensor_noise": SensorNoiseConfig(position_std=0.01)}, "estimator.feeds_controller"),
    ],
)
def test_an_estimator_without_its_sensors_or_beside_sensor_noise_is_refused(
    tmp_path, change, message
):
    with pytest.raises(ConfigError, match=message):
        _hop(tmp_path, **change)
