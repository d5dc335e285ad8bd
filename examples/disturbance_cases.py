"""The paper mission under each disturbance and model error: the README's table.

Each case changes one block of the bundled paper_forest.yaml scenario (the
motor-lag case flies paper_forest_motor_lag.yaml, whose gains are retuned
for the lag) and flies it with the default settings.

    python examples/disturbance_cases.py [--quick]

--quick flies two cases on the small random_forest.yaml mission (a smoke test).
"""

import argparse
import math
import sys

from quad_drake import mission
from quad_drake.scenario import bundled_scenario_path, load_scenario


def _wind_1n(direction):
    """1 N of drag on the hovering vehicle along ``direction`` (a unit vector), plus light gusts."""
    def apply(s):
        speed = math.sqrt(1.0 / s.wind.drag_coefficient)
        s.wind.mean_velocity = [speed * d for d in direction]
        s.wind.gusts.intensity = [0.3, 0.3, 0.15]
        s.wind.gusts.seed = 1
    return apply


def _push(s):
    s.push.impulse, s.push.time = [0.2, 0.0, 0.0], 10.0


def _model_error(s):
    for key, factor in (("mass", 1.15), ("Ixx", 1.3), ("Iyy", 1.3), ("Izz", 1.3),
                        ("Kf", 0.95), ("Km", 1.05), ("Jr", 1.2)):
        setattr(s.model_error, key, factor)


def _sensor_noise(s):
    s.sensor_noise.position_std, s.sensor_noise.attitude_std = 0.002, 0.001745
    s.sensor_noise.velocity_std, s.sensor_noise.rate_std = 0.01, 0.008727
    s.sensor_noise.period, s.sensor_noise.seed = 0.01, 1


CASES = {
    "none": (None, lambda s: None),
    "1 N wind from +x, gusts 0.3/0.3/0.15 m/s": (None, _wind_1n((1.0, 0.0, 0.0))),
    "1 N wind from -y, gusts 0.3/0.3/0.15 m/s": (None, _wind_1n((0.0, -1.0, 0.0))),
    "push 0.2 N s along x at 10 s": (None, _push),
    "mass x1.15, inertias x1.3, Kf x0.95, Km x1.05, Jr x1.2": (None, _model_error),
    "sensor noise 2 mm, 0.1 deg, 1 cm/s, 0.5 deg/s at 100 Hz": (None, _sensor_noise),
    "motor lag 0.1196 s (retuned gains)": ("paper_forest_motor_lag", lambda s: None),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="two cases on the small random_forest.yaml mission (a smoke test)")
    args = parser.parse_args(argv)
    print("| case | max error | final error | min clearance | max tilt | rotors [rad/s] |")
    print("|---|---|---|---|---|---|")
    cases = list(CASES.items())[:2] if args.quick else CASES.items()
    for name, (scenario_name, apply) in cases:
        if args.quick:
            scenario_name = "random_forest"
        scenario = load_scenario(bundled_scenario_path(scenario_name or "paper_forest"))
        apply(scenario)
        m = mission.fly(scenario).metrics
        print(f"| {name} | {100 * m['max_position_error_m']:.2f} cm | "
              f"{100 * m['final_position_error_m']:.3f} cm | {m['min_clearance_m']:.3f} m | "
              f"{m['max_tilt_deg']:.2f} deg | {m['rotor_speed_min_rad_s']:.1f}-"
              f"{m['rotor_speed_max_rad_s']:.1f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
