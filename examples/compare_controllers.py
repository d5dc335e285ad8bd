"""Measure the control-law variants: the documented controller table comes from this script.

On the single 20 s quintic (0,0,0) -> (25,18,10) of equations.md §6 (then 10 s
of hover) and on the paper forest mission, for: the paper-faithful law, and
the full law with the desired-angle derivatives set to zero, from the command
filter, or from the flatness feed-forward.

    python examples/compare_controllers.py [--quick]
"""

import argparse
import sys

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

from quad_drake import BacksteppingGains, mission
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import simulate_tracking, with_hold
from quad_drake.trajectory import plan_quintic_trajectory

VARIANTS = {
    "paper_faithful": dict(paper_faithful=True),
    "full law, derivatives zero": dict(attitude_derivatives="zero"),
    "full law, command filter": dict(attitude_derivatives="filter"),
    "full law, flatness (default)": dict(attitude_derivatives="flatness"),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 s of the quintic only")
    args = parser.parse_args(argv)
    # One segment of exactly 20 s: average speed = length / 20 s, a_max above its peak.
    goal = np.array([25.0, 18.0, 10.0])
    length = float(np.linalg.norm(goal))
    quintic = plan_quintic_trajectory(
        np.array([np.zeros(3), goal]), average_speed=length / 20.0, max_acceleration=10.0
    )
    reference = with_hold(quintic.position, 0.0 if args.quick else 10.0)
    config = SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-6, max_step_size=0.01)
    duration = 2.0 if args.quick else reference.end_time()
    if args.quick:
        print(
            f"quick smoke test: the first {duration:g} s of the 20 s quintic, no hover, no "
            f"forest mission; not the documented table"
        )
    max_label = f"max, 0-{duration:g} s" if args.quick else "quintic max"
    print(
        f"{'variant':<30} {max_label:>12} {f'at {duration:g} s':>10} {'rotors [rad/s]':>16}"
        + ("" if args.quick else f"{'   forest max   final':>22}")
    )
    for name, switches in VARIANTS.items():
        gains = BacksteppingGains(**switches)
        logs = simulate_tracking(reference, duration=duration, config=config, gains=gains)
        err = logs.position_error
        line = (
            f"{name:<30} {100 * err.max():>9.4f} cm {100 * err[-1]:>7.4f} cm "
            f"{logs.rotor_speeds.min():>7.1f}-{logs.rotor_speeds.max():.1f}"
        )
        if not args.quick:
            scenario = load_scenario(bundled_scenario_path("paper_forest"))
            scenario.controller = gains
            m = mission.fly(scenario).metrics
            line += (
                f"   {100 * m['max_position_error_m']:>7.4f} cm "
                f"{100 * m['final_position_error_m']:>7.5f} cm"
            )
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
