"""Each airframe on its own paper forest and its 1 m step envelope: the documented table.

For every airframe of quad_drake/airframes: its mission (paper_forest scaled to its size,
quad_drake.airframes.missions) flown with its tuned gains on the fused backend, and the
1 m combined steps from hover (9 directions, yaw steps 0, 30 and 90 deg, the mission's
integrator) with the same gains.

    python examples/airframe_missions.py [--no-envelope]
"""

import argparse
import dataclasses
import sys

from quad_drake.airframes import AIRFRAMES, load_airframe
from quad_drake.airframes.missions import mission_name, mission_scale, tuned_gains_name
from quad_drake.config import load_validated
from quad_drake.controller.gains import BacksteppingGains, bundled_gains_path
from quad_drake.envelope import envelope_rows
from quad_drake.mission import fly
from quad_drake.scenario import bundled_scenario_path, load_scenario

YAW_STEPS_DEG = (0.0, 30.0, 90.0)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-envelope", action="store_true", help="the missions only")
    args = parser.parse_args(argv)
    print(
        "| airframe | scale | gains | flight time [s] | max / RMS error [mm] | "
        "min clearance [m] | max tilt [°] | steps | wall time [s] | 1 m envelope "
        "(yaw 0/30/90°): max tilt [°], max final error [mm] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in AIRFRAMES:
        gains = load_validated(BacksteppingGains, bundled_gains_path(tuned_gains_name(name)))
        # OS4's paper_forest keeps the paper's gains; every airframe flies its tuned ones here.
        scenario = dataclasses.replace(
            load_scenario(bundled_scenario_path(mission_name(name))), controller=gains
        )
        result = fly(scenario)
        m = result.metrics
        envelope = "not flown"
        if not args.no_envelope:
            rows = envelope_rows(
                gains,
                sizes=[1.0],
                yaw_steps_deg=YAW_STEPS_DEG,
                params=load_airframe(name),
                config=scenario.simulator,
            )
            held = all(r["holds"] for r in rows)
            envelope = (
                f"{'holds' if held else '**fails**'}: "
                f"{max(r['max_tilt_deg'] for r in rows):.2f}, "
                f"{1e3 * max(r['max_final_position_error_m'] for r in rows):.2f}"
            )
        print(
            f"| `{name}` | {mission_scale(name):.3f} | `{tuned_gains_name(name)}` | "
            f"{m['flight_time_s']:.1f} | {1e3 * m['max_position_error_m']:.3f} / "
            f"{1e3 * m['rms_position_error_m']:.4f} | {m['min_clearance_m']:.3f} | "
            f"{m['max_tilt_deg']:.2f} | {m['integrator_steps']} | "
            f"{result.stats['wall_time']:.2f} | {envelope} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
