"""What each real effect costs on the paper mission, for the old and the new controller.

The documented "Control under real conditions" table. Conditions, each adding to the last:

- ideal: instant rotors, the true state;
- lag: OS4's 0.1196 s motor lag;
- lag + noise + gusts: Dryden gusts (0.75, 0.75, 0.375 m/s), a vehicle 5 % heavier than
  its model, and the controller reading the true state plus Gaussian noise (the
  sensor_noise block: 2 mm, 0.1 deg, 1 cm/s, 0.5 deg/s per axis at 100 Hz);
- + estimator: the same, but the controller flies on the error-state EKF fed by the IMU
  and the mocap (their default noise: 1 mm, 5 mrad, 10 ms latency) instead of the noisy
  true state.

Old controller: the lag-limited gains of paper_forest_motor_lag.yaml (on ideal rotors the
default gains of paper_forest.yaml). New: the motor-aware gains (gains/motor_aware.yaml: the
rotor-speed loop and the drag-aware observer; on ideal rotors there is no motor to model,
so the same gains without the rotor-speed loop).

    python examples/real_conditions.py [--quick]

--quick flies the first two conditions only (a few seconds).
"""

import argparse
import dataclasses
import sys

from quad_drake.disturbances import (
    GustConfig,
    ModelErrorConfig,
    MotorConfig,
    SensorNoiseConfig,
    WindConfig,
)
from quad_drake.estimation import EstimatorConfig
from quad_drake.mission import fly
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.sensors.config import ImuConfig, MocapConfig

CONDITIONS = ("ideal", "lag", "lag + noise + gusts", "+ estimator")
NOISE = SensorNoiseConfig(
    period=0.01,
    position_std=0.002,
    attitude_std=0.001745,
    velocity_std=0.01,
    rate_std=0.008727,
    seed=1,
)


def scenario(controller: str, condition: str):
    """The paper mission under ``condition`` with the ``controller`` ("old" or "new")."""
    lagged = "paper_forest_motor_lag" if controller == "old" else "paper_forest_motor_aware"
    s = load_scenario(bundled_scenario_path(lagged))
    if condition == "ideal":
        s.motor = MotorConfig(time_constant=0.0)
        s.controller = (
            load_scenario(bundled_scenario_path("paper_forest")).controller
            if controller == "old"
            else dataclasses.replace(s.controller, rotor_speed_loop=False)
        )
    if condition in CONDITIONS[2:]:
        s.wind = WindConfig(gusts=GustConfig(intensity=[0.75, 0.75, 0.375], seed=1))
        s.model_error = ModelErrorConfig(mass=1.05)
        s.sensor_noise = NOISE
    if condition == "+ estimator":
        s.sensor_noise = SensorNoiseConfig()
        s.imu, s.mocap = ImuConfig(enabled=True, seed=1), MocapConfig(enabled=True, seed=1)
        s.estimator = EstimatorConfig(enabled=True)
    return s.validate()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="ideal and lag only")
    args = parser.parse_args(argv)
    print("| condition | old: max / RMS error [cm] | new: max / RMS error [cm] |")
    print("|---|---|---|")
    for condition in CONDITIONS[:2] if args.quick else CONDITIONS:
        cells = []
        for controller in ("old", "new"):
            m = fly(scenario(controller, condition)).metrics
            cells.append(
                f"{100 * m['max_position_error_m']:.2f} / {100 * m['rms_position_error_m']:.2f}"
            )
        print(f"| {condition} | {cells[0]} | {cells[1]} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
