"""The paper mission under each disturbance and model error: the documented table.

Each case changes one block of the bundled paper_forest.yaml scenario (the
motor-lag case flies paper_forest_motor_lag.yaml, whose gains are retuned
for the lag) and flies it with the default settings.

    python examples/disturbance_cases.py [--quick]

--quick flies two cases on the small random_forest.yaml mission (a smoke test).
"""

import argparse
import sys

from quad_drake import mission
from quad_drake.disturbances.cases import DISTURBANCE_CASES as CASES
from quad_drake.scenario import bundled_scenario_path, load_scenario


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="two cases on the small random_forest.yaml mission (a smoke test)",
    )
    args = parser.parse_args(argv)
    cases = list(CASES.items())[:2] if args.quick else CASES.items()
    if args.quick:
        print(
            f"quick smoke test: {len(cases)} of the {len(CASES)} cases on random_forest.yaml, "
            f"not the paper mission; not the documented table"
        )
    print("| case | max error | final error | min clearance | max tilt | rotors [rad/s] |")
    print("|---|---|---|---|---|---|")
    for name, (scenario_name, apply) in cases:
        if args.quick:
            scenario_name = "random_forest"
        scenario = load_scenario(bundled_scenario_path(scenario_name or "paper_forest"))
        apply(scenario)
        m = mission.fly(scenario).metrics
        print(
            f"| {name} | {100 * m['max_position_error_m']:.2f} cm | "
            f"{100 * m['final_position_error_m']:.3f} cm | {m['min_clearance_m']:.3f} m | "
            f"{m['max_tilt_deg']:.2f} deg | {m['rotor_speed_min_rad_s']:.1f}-"
            f"{m['rotor_speed_max_rad_s']:.1f} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
