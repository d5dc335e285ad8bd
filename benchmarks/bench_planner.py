"""Planner timing on the bundled paper forest.

    python benchmarks/bench_planner.py [--resolutions 0.2 0.1] [--baseline 0.5]

Prints, for each resolution, connectivity and search (planner.algorithm:
"dijkstra", skimage's heap, and "buckets", the compiled bucket-queue
Dijkstra), the grid size, the planning time of ``plan_path`` (grid + search +
condensing), the raw path's cost and the peak memory; each configuration
runs in a process of its own, so the peak is its own (the bucket search is
called once on a tiny grid first, so that loading numba's cache is not
counted; that load time is printed too). Then, as a baseline
measured in the same run, a plain-Python heapq Dijkstra (the textbook loop the
planner avoids) against the planner's compiled Dijkstra on the same coarse
grid, with their speed ratio. Both must find the same cost.
"""

import argparse
import heapq
import itertools
import json
import math
import resource
import subprocess
import sys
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


def one(resolution: float, connectivity: int, algorithm: str) -> dict:
    """One plan in this process: its figures and this process's peak memory."""
    from quad_drake.planning.buckets import grid_dijkstra_buckets
    t0 = time.perf_counter()
    grid_dijkstra_buckets(np.ones((3, 3, 3), bool), (0, 0, 0), (2, 2, 2), connectivity=26)
    load = time.perf_counter() - t0
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    config = PlannerConfig(resolution, connectivity, scenario.planner.safety_margin,
                           algorithm=algorithm)
    plan = plan_path(scenario, config=config)
    return {"shape": list(plan.grid_shape), "plan": plan.planning_time_s,
            "search": plan.search_time_s, "raw": plan.raw_length,
            "condensed": plan.condensed_length, "reduction": plan.reduction_percent,
            "rss_gb": max_rss_gb(), "load": load}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolutions", type=float, nargs="+", default=[0.2, 0.1])
    parser.add_argument("--connectivities", type=int, nargs="+", default=[6, 26])
    parser.add_argument("--baseline", type=float, default=0.5,
                        help="resolution [m] of the naive-vs-compiled baseline grid")
    parser.add_argument("--one", nargs=3, metavar=("RESOLUTION", "CONNECTIVITY", "ALGORITHM"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(one(float(args.one[0]), int(args.one[1]), args.one[2])))
        return 0
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    margin = scenario.planner.safety_margin
    inflation = scenario.vehicle.vehicle_radius + margin

    print(f"paper forest: {len(scenario.world.trees)} trees, {len(scenario.world.boxes)} boxes, "
          f"inflation {inflation:.3f} m")
    print(f"{'res [m]':>8} {'conn':>4} {'search':>9} {'grid':>16} {'cells':>10} "
          f"{'plan [s]':>9} {'search [s]':>10} {'raw [m]':>19} {'cond [m]':>9} {'red %':>6} "
          f"{'peak GB':>8} {'numba load [s]':>14}")
    for res in args.resolutions:
        for conn in args.connectivities:
            for algorithm in ("dijkstra", "buckets"):
                run = subprocess.run([sys.executable, __file__, "--one", str(res), str(conn),
                                      algorithm], capture_output=True, text=True, check=True)
                r = json.loads(run.stdout.strip().splitlines()[-1])
                print(f"{res:8.3g} {conn:4d} {algorithm:>9} {'x'.join(map(str, r['shape'])):>16} "
                      f"{np.prod(r['shape']):10d} {r['plan']:9.3f} {r['search']:10.3f} "
                      f"{r['raw']:19.15f} {r['condensed']:9.2f} {r['reduction']:6.1f} "
                      f"{r['rss_gb']:8.2f} {r['load']:14.2f}", flush=True)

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
