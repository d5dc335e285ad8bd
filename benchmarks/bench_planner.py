"""Planner timing on the bundled paper forest.

    /work/venv/bin/python benchmarks/bench_planner.py [--resolutions 0.2 0.1] [--baseline 0.5]

Prints, for each resolution and connectivity, the grid size and the planning
time of ``plan_path`` (grid + Dijkstra + condensing), and, as a baseline
measured in the same run, a plain-Python heapq Dijkstra (the textbook loop the
planner avoids) against the planner's compiled Dijkstra on the same coarse
grid, with their speed ratio. Both must find the same cost.
"""

import argparse
import heapq
import itertools
import math
import resource
import time

import numpy as np

from quad_drake.planning import PlannerConfig, build_occupancy_grid, grid_dijkstra, plan_path
from quad_drake.planning.grid import free_cell_threshold
from quad_drake.scenario import bundled_scenario_path, load_scenario


def naive_dijkstra(free, start, goal, connectivity, resolution):
    """Textbook Dijkstra in pure Python over the implicit grid (for the baseline)."""
    offsets = [(d, resolution * math.sqrt(sum(c * c for c in d)))
               for d in itertools.product((-1, 0, 1), repeat=3)
               if any(d) and (connectivity == 26 or sum(map(abs, d)) == 1)]
    nx, ny, nz = free.shape
    dist = {start: 0.0}
    visited = set()
    heap = [(0.0, start)]
    while heap:
        d, u = heapq.heappop(heap)
        if u in visited:
            continue
        visited.add(u)
        if u == goal:
            return d
        x, y, z = u
        for (dx, dy, dz), w in offsets:
            v = (x + dx, y + dy, z + dz)
            if not (0 <= v[0] < nx and 0 <= v[1] < ny and 0 <= v[2] < nz):
                continue
            if v in visited or not free[v]:
                continue
            nd = d + w
            if nd < dist.get(v, math.inf):
                dist[v] = nd
                heapq.heappush(heap, (nd, v))
    return math.inf


def max_rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # kB -> GB on Linux


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolutions", type=float, nargs="+", default=[0.2, 0.1])
    parser.add_argument("--connectivities", type=int, nargs="+", default=[6, 26])
    parser.add_argument("--baseline", type=float, default=0.5,
                        help="resolution [m] of the naive-vs-compiled baseline grid")
    args = parser.parse_args(argv)
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    margin = scenario.planner.safety_margin
    inflation = scenario.vehicle.vehicle_radius + margin

    print(f"paper forest: {len(scenario.world.trees)} trees, {len(scenario.world.boxes)} boxes, "
          f"inflation {inflation:.3f} m")
    print(f"{'res [m]':>8} {'conn':>4} {'grid':>16} {'cells':>10} {'plan [s]':>9} "
          f"{'dijkstra [s]':>12} {'raw [m]':>8} {'cond [m]':>9} {'red %':>6} {'maxrss GB':>9}")
    for res in args.resolutions:
        for conn in args.connectivities:
            plan = plan_path(scenario, config=PlannerConfig(res, conn, margin))
            shape = "x".join(map(str, plan.grid_shape))
            print(f"{res:8.3g} {conn:4d} {shape:>16} {np.prod(plan.grid_shape):10d} "
                  f"{plan.planning_time_s:9.3f} {plan.search_time_s:12.3f} "
                  f"{plan.raw_length:8.2f} {plan.condensed_length:9.2f} "
                  f"{plan.reduction_percent:6.1f} {max_rss_gb():9.2f}", flush=True)

    res = args.baseline
    print(f"\nbaseline on a {res:g} m grid (same occupancy, start and goal cells):")
    for conn in args.connectivities:
        threshold = free_cell_threshold(inflation, res, conn)
        grid = build_occupancy_grid(scenario.world, res, threshold=threshold)
        start = tuple(int(i) for i in grid.point_to_index(scenario.start))
        goal = tuple(int(i) for i in grid.point_to_index(scenario.goal))
        t0 = time.perf_counter()
        cost, _ = grid_dijkstra(grid.free, start, goal, connectivity=conn, resolution=res)
        t_fast = time.perf_counter() - t0
        t0 = time.perf_counter()
        cost_naive = naive_dijkstra(grid.free, start, goal, conn, res)
        t_naive = time.perf_counter() - t0
        assert abs(cost - cost_naive) < 1e-9, (cost, cost_naive)
        print(f"  {conn:2d}-connected, {np.prod(grid.shape)} cells: compiled {t_fast:.3f} s, "
              f"pure-Python heapq {t_naive:.3f} s, ratio {t_naive / t_fast:.1f}x, "
              f"cost {cost:.3f} m (equal)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
