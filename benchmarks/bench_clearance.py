"""Timing of World.path_clearance on a polyline of 10^4 segments.

    python benchmarks/bench_clearance.py [--segments N] [--repeats R]

Prints the best and the median of R wall times of path_clearance on a wiggly
start-to-goal line through the bundled paper forest (its obstacle cache warmed
first), and the machine's load. Only the obstacles near each segment are
minimised, which is what keeps this fast.
"""

import argparse
import os
import time

import numpy as np

from quad_drake.scenario import bundled_scenario_path, load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    world = scenario.world.validate()
    t = np.linspace(0, 1, args.segments + 1)[:, None]
    start, goal = np.asarray(scenario.start, float), np.asarray(scenario.goal, float)
    path = start + t * (goal - start) + 0.05 * np.sin(40 * t)
    world.path_clearance(path[:10])  # warm the obstacle cache
    walls = []
    for _ in range(args.repeats):
        begin = time.perf_counter()
        world.path_clearance(path)
        walls.append(time.perf_counter() - begin)
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"path_clearance on {args.segments} segments of the paper forest "
          f"({len(world.obstacle_names)} obstacles): best {1e3 * min(walls):.1f} ms of "
          f"{args.repeats}, median {1e3 * float(np.median(walls)):.1f} ms; load {load}")


if __name__ == "__main__":
    main()
