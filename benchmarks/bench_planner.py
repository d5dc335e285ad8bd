"""Planner timing: the campaign's missions against a baseline revision, and the paper forest.

    python benchmarks/bench_planner.py [--missions 50] [--baseline-rev 35a4497]
        [--rounds 2] [--algorithms astar] [--resolutions 0.2 0.1] [--baseline 0.5]
        [--sections campaign grids naive]

``campaign``: the planning time per mission (``plan_mission``: grid, search,
condensing and trajectory; the random forest is generated beforehand) of the
first ``--missions`` runs drawn from the bundled ``campaign_lag_limited``
campaign and of the paper mission, with ``--baseline-rev`` (exported by
``git archive`` to a temporary folder and imported from there), with this
tree, and with this tree and each planner.algorithm of ``--algorithms``;
each in a process of its own, all alternating ``--rounds`` times; a
mission's time is its fastest round. Prints median, p90 and max [ms], and
how many missions have the baseline's raw path cost and the baseline's
whole plan (cost, cell path, waypoints, clearances and trajectory breaks,
bit for bit).

``grids``: for each resolution, connectivity and search (planner.algorithm:
"dijkstra", "buckets", "astar") on the paper forest, the grid size, the
planning time of ``plan_path`` (grid + search + condensing), the raw path's
cost and the peak memory; each configuration runs in a process of its own,
so the peak is its own (each search is called once on a tiny grid first, so
that loading numba's cache is not counted; that load time is printed too).

``naive``: as a baseline measured in the same run, a plain-Python heapq
Dijkstra (the textbook loop the planner avoids) against the planner's
compiled Dijkstra on the same coarse grid, with their speed ratio. Both must
find the same cost.
"""

import argparse
import hashlib
import heapq
import io
import itertools
import json
import math
import os
import resource
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

from quad_drake.planning import PlannerConfig, build_occupancy_grid, grid_dijkstra, plan_path
from quad_drake.planning.grid import free_cell_threshold
from quad_drake.scenario import bundled_scenario_path, load_scenario

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = "campaign_lag_limited"


def naive_dijkstra(free, start, goal, connectivity, resolution):
    """Textbook Dijkstra in pure Python over the implicit grid (for the baseline)."""
    offsets = [
        (d, resolution * math.sqrt(sum(c * c for c in d)))
        for d in itertools.product((-1, 0, 1), repeat=3)
        if any(d) and (connectivity == 26 or sum(map(abs, d)) == 1)
    ]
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
    from quad_drake.planning.planner import SEARCHES

    t0 = time.perf_counter()
    SEARCHES[algorithm](np.ones((3, 3, 3), bool), (0, 0, 0), (2, 2, 2), connectivity=26)
    load = time.perf_counter() - t0
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    config = PlannerConfig(
        resolution=resolution,
        connectivity=connectivity,
        safety_margin=scenario.planner.safety_margin,
        algorithm=algorithm,
    )
    plan = plan_path(scenario, config=config)
    return {
        "shape": list(plan.grid_shape),
        "plan": plan.planning_time_s,
        "search": plan.search_time_s,
        "raw": plan.raw_length,
        "condensed": plan.condensed_length,
        "reduction": plan.reduction_percent,
        "rss_gb": max_rss_gb(),
        "load": load,
    }


# ---- campaign missions: this tree against a baseline revision ------------------------
# The functions below run under either revision: they use only the API both have.


def mission_scenarios(count: int) -> list:
    """The first ``count`` runs of the bundled campaign (forests generated), then the paper
    mission."""
    from quad_drake.campaign.config import load_campaign
    from quad_drake.campaign.draw import draw_scenario, run_seed

    campaign = load_campaign(bundled_scenario_path(CAMPAIGN))
    drawn = [
        draw_scenario(
            campaign.config, campaign.scenario, run_seed(campaign.config.seed, run)
        ).resolved()
        for run in range(count)
    ]
    return drawn + [load_scenario(bundled_scenario_path("paper_forest"))]


def plan_digest(plan, trajectory) -> str:
    """SHA-256 of everything a plan decides, exact to the bit: cost, cell path, waypoints,
    clearances and the trajectory's breaks."""
    digest = hashlib.sha256()
    for part in (plan.dijkstra_cost, plan.straight_line_clearance, plan.condensed_clearance):
        digest.update(float(part).hex().encode())
    digest.update(str(plan.condensed_nearest_obstacle).encode())
    for array in (plan.raw_cells, plan.waypoints, trajectory.breaks):
        array = np.ascontiguousarray(array)
        digest.update(str(array.dtype).encode() + array.tobytes())
    return digest.hexdigest()


def time_missions(count: int, algorithm: str | None = None) -> dict:
    """In this process: each mission's plan_mission wall time [s], raw path cost [m] and
    plan_digest; with ``algorithm``, every mission's planner.algorithm set to it."""
    from quad_drake.mission import plan_mission
    from quad_drake.planning import NoPathError

    scenarios = mission_scenarios(count)
    if algorithm is not None:
        for scenario in scenarios:
            scenario.planner.algorithm = algorithm
    seconds, costs, digests = [], [], []
    for k, scenario in enumerate([scenarios[0]] + scenarios):  # the first again: warm-up
        t0 = time.perf_counter()
        try:
            plan, trajectory = plan_mission(scenario)
        except NoPathError:
            plan = None
        elapsed = time.perf_counter() - t0
        if k:
            seconds.append(elapsed)
            costs.append(math.inf if plan is None else plan.dijkstra_cost)
            digests.append("no path" if plan is None else plan_digest(plan, trajectory))
    return {"seconds": seconds, "costs": costs, "digests": digests}


def export_revision(rev: str, folder: str) -> None:
    """The tree of git revision ``rev`` of this repository, written into ``folder``."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", rev], capture_output=True, check=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")


def missions_in(source: str, count: int, algorithm: str | None = None) -> dict:
    """time_missions(count, algorithm) in a new process importing quad_drake from ``source``."""
    env = dict(os.environ, PYTHONPATH=source)
    command = [sys.executable, __file__, "--time-missions", str(count)]
    run = subprocess.run(
        command + (["--algorithm", algorithm] if algorithm else []),
        capture_output=True,
        text=True,
        check=True,
        env=env,
        cwd=source,
    )
    return json.loads(run.stdout.strip().splitlines()[-1])


def campaign_section(count: int, rev: str, rounds: int, algorithms) -> None:
    """Prints the campaign table: the baseline revision, then this tree with the scenarios'
    own planner.algorithm and with each of ``algorithms``."""
    with tempfile.TemporaryDirectory() as folder:
        runs = {}
        try:
            export_revision(rev, folder)
        except (OSError, subprocess.CalledProcessError) as e:
            print(f"(no baseline: cannot export revision {rev!r}: {e})")
        else:
            runs[rev] = (folder, None)
        runs["this tree"] = (str(ROOT), None)
        for algorithm in algorithms:
            runs[f"{algorithm}"] = (str(ROOT), algorithm)
        results = {label: [] for label in runs}
        for _ in range(rounds):  # alternating, so that a change of load hits every row
            for label, (source, algorithm) in runs.items():
                results[label].append(missions_in(source, count, algorithm))
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(
        f"{CAMPAIGN}: planning per mission (plan_mission: grid, search, condensing, "
        f"trajectory; forests generated beforehand), first {count} runs, fastest of "
        f"{rounds} rounds; load now {load}"
    )
    print(
        f"{'':>12} {'median [ms]':>12} {'p90 [ms]':>9} {'max [ms]':>9} "
        f"{'paper mission [s]':>18} {'same cost':>10} {'same plan':>10}"
    )
    reference = results[rev][0] if rev in results else None
    for label, rs in results.items():
        t = np.min([r["seconds"] for r in rs], axis=0)
        ms = 1e3 * t[:-1]
        same = ""
        if reference is not None:
            cost = [
                math.isclose(a, b, rel_tol=1e-12)
                for a, b in zip(rs[0]["costs"], reference["costs"])
            ]
            plan = [a == b for a, b in zip(rs[0]["digests"], reference["digests"])]
            same = "".join(
                f"{f'{sum(x[:-1])}/{count}' + ('+P' if x[-1] else ''):>11}" for x in (cost, plan)
            )
        print(
            f"{label:>12} {np.median(ms):12.1f} {np.percentile(ms, 90):9.1f} "
            f"{ms.max():9.1f} {t[-1]:18.3f}{same}"
        )
    if reference is not None:
        print(
            f"same cost, same plan: missions whose raw path cost (to 1e-12) and whose whole "
            f"plan (bit for bit) equal {rev}'s; +P: the paper mission too"
        )


# ---- the paper forest's grids, and the naive baseline ---------------------------------


def grids_section(resolutions, connectivities) -> None:
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    inflation = scenario.vehicle.vehicle_radius + scenario.planner.safety_margin
    print(
        f"paper forest: {len(scenario.world.trees)} trees, {len(scenario.world.boxes)} boxes, "
        f"inflation {inflation:.3f} m"
    )
    print(
        f"{'res [m]':>8} {'conn':>4} {'search':>9} {'grid':>16} {'cells':>10} "
        f"{'plan [s]':>9} {'search [s]':>10} {'raw [m]':>19} {'cond [m]':>9} {'red %':>6} "
        f"{'peak GB':>8} {'numba load [s]':>14}"
    )
    for res in resolutions:
        for conn in connectivities:
            for algorithm in ("dijkstra", "buckets", "astar"):
                run = subprocess.run(
                    [sys.executable, __file__, "--one", str(res), str(conn), algorithm],
                    capture_output=True,
                    text=True,
                    check=True,
                )
                r = json.loads(run.stdout.strip().splitlines()[-1])
                print(
                    f"{res:8.3g} {conn:4d} {algorithm:>9} {'x'.join(map(str, r['shape'])):>16} "
                    f"{np.prod(r['shape']):10d} {r['plan']:9.3f} {r['search']:10.3f} "
                    f"{r['raw']:19.15f} {r['condensed']:9.2f} {r['reduction']:6.1f} "
                    f"{r['rss_gb']:8.2f} {r['load']:14.2f}",
                    flush=True,
                )


def naive_section(res: float, connectivities) -> None:
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    inflation = scenario.vehicle.vehicle_radius + scenario.planner.safety_margin
    print(f"baseline on a {res:g} m grid (same occupancy, start and goal cells):")
    for conn in connectivities:
        threshold = free_cell_threshold(inflation, res, conn)
        grid = build_occupancy_grid(scenario.world, res, threshold=threshold)
        start = tuple(int(i) for i in grid.point_to_index(scenario.start))
        goal = tuple(int(i) for i in grid.point_to_index(scenario.goal))
        grid_dijkstra(grid.free, start, goal, connectivity=conn, resolution=res)  # numba load
        t0 = time.perf_counter()
        cost, _ = grid_dijkstra(grid.free, start, goal, connectivity=conn, resolution=res)
        t_fast = time.perf_counter() - t0
        t0 = time.perf_counter()
        cost_naive = naive_dijkstra(grid.free, start, goal, conn, res)
        t_naive = time.perf_counter() - t0
        assert abs(cost - cost_naive) < 1e-9, (cost, cost_naive)
        print(
            f"  {conn:2d}-connected, {np.prod(grid.shape)} cells: compiled {t_fast:.3f} s, "
            f"pure-Python heapq {t_naive:.3f} s, ratio {t_naive / t_fast:.1f}x, "
            f"cost {cost:.3f} m (equal)"
        )


SECTIONS = ("campaign", "grids", "naive")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    parser.add_argument(
        "--missions", type=int, default=50, help="campaign runs to plan (default 50)"
    )
    parser.add_argument(
        "--baseline-rev",
        default="35a4497",
        help="git revision the campaign missions are also planned with",
    )
    parser.add_argument(
        "--rounds",
        type=int,
        default=2,
        help="alternating rounds of the campaign timing (default 2)",
    )
    parser.add_argument(
        "--algorithms",
        nargs="*",
        default=["astar"],
        help="planner.algorithm values this tree is also timed with",
    )
    parser.add_argument("--resolutions", type=float, nargs="+", default=[0.2, 0.1])
    parser.add_argument("--connectivities", type=int, nargs="+", default=[6, 26])
    parser.add_argument(
        "--baseline",
        type=float,
        default=0.5,
        help="resolution [m] of the naive-vs-compiled baseline grid",
    )
    parser.add_argument(
        "--one",
        nargs=3,
        metavar=("RESOLUTION", "CONNECTIVITY", "ALGORITHM"),
        help=argparse.SUPPRESS,
    )
    parser.add_argument("--time-missions", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--algorithm", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(one(float(args.one[0]), int(args.one[1]), args.one[2])))
        return 0
    if args.time_missions is not None:
        print(json.dumps(time_missions(args.time_missions, args.algorithm)))
        return 0
    if "campaign" in args.sections:
        campaign_section(args.missions, args.baseline_rev, args.rounds, args.algorithms)
    if "grids" in args.sections:
        grids_section(args.resolutions, args.connectivities)
    if "naive" in args.sections:
        naive_section(args.baseline, args.connectivities)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
