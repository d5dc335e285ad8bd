"""Fly the paper's forest mission from a script and write its outputs.

    python examples/paper_forest.py [--out DIR] [--no-replay] [--paper-faithful] [--quick]

--quick shortens the hover at the goal and skips the replay (for the tests).
"""

import argparse
import sys

from quad_drake import mission
from quad_drake.scenario import bundled_scenario_path, load_scenario

QUICK_HOLD_S = 0.5  # s, hover at the goal of a --quick run


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/paper_forest", help="output directory")
    parser.add_argument("--no-replay", action="store_true", help="skip the Meshcat replay")
    parser.add_argument(
        "--paper-faithful",
        action="store_true",
        help="the paper's control law (no feed-forward terms)",
    )
    parser.add_argument("--quick", action="store_true", help="short hover, no replay")
    args = parser.parse_args(argv)

    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    scenario.controller.paper_faithful = args.paper_faithful
    if args.quick:
        print(
            f"quick smoke test: {QUICK_HOLD_S:g} s of hover at the goal (the scenario's: "
            f"{scenario.hold_time:g} s) and no replay; the final error is not the documented one"
        )
        scenario.hold_time = QUICK_HOLD_S
    meshcat = None
    if not (args.no_replay or args.quick):
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
    result = mission.fly(scenario, meshcat=meshcat)
    written = mission.write_outputs(result, args.out, replay=meshcat is not None)
    print(mission.summary_table(result.metrics))
    print(f"{len(written)} files in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
