"""The bundled realistic campaign (campaign_random_forests.yaml): what every run flies.

Its figures (200 runs) are measured by `quad-drake campaign` and quoted in the
documentation (docs/results.md); here, that each drawn run is what the file says: the motor-aware controller on the
estimator, the IMU and the mocap, gusts, a mass error and OS4's lag, judged at 2 cm.
"""

from campaign_runs import drawn_runs

from quad_drake.controller import BacksteppingGains


def test_every_run_flies_the_motor_aware_controller_on_the_estimator():
    campaign, drawn = drawn_runs("campaign_random_forests", 20)
    assert campaign.config.runs >= 200
    assert campaign.config.success.max_final_error_m == 0.02
    assert campaign.config.backend == "fused"
    motor_aware = BacksteppingGains.yaml_preset("motor_aware")
    for s in drawn:
        assert s.controller == motor_aware
        assert s.controller.rotor_speed_loop and s.controller.disturbance_observer_bandwidth > 0
        assert s.motor.time_constant == 0.1196
        assert s.imu.enabled and s.mocap.enabled
        assert s.estimator.enabled and s.estimator.feeds_controller
        assert not s.sensor_noise.is_active  # the estimate is all the controller knows
        assert 0.95 <= s.model_error.mass <= 1.05 and s.model_error.mass != 1.0
        assert min(s.wind.gusts.intensity) >= 0.25 and s.wind.gusts.is_active
        assert 15 <= s.forest.tree_count <= 30
    # Each run has its own forest, gusts and sensor noise.
    for seeds in (
        {s.forest.seed for s in drawn},
        {s.wind.gusts.seed for s in drawn},
        {s.imu.seed for s in drawn},
        {s.mocap.seed for s in drawn},
    ):
        assert len(seeds) == len(drawn)
