"""Render the mission diagram and the controller subdiagram as DOT (and SVG with Graphviz).

    python examples/render_diagrams.py [--out DIR]

The same as `quad-drake diagram --out DIR`; the committed copies are in diagrams/.
"""

import argparse
import sys

from quad_drake import mission
from quad_drake.scenario import bundled_scenario_path, load_scenario


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/diagrams", help="output directory")
    args = parser.parse_args(argv)
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    for path in mission.write_mission_graphs(scenario, args.out).values():
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
