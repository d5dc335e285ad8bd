"""Timing of the clearance queries, this tree against a baseline revision, in one run.

    python benchmarks/bench_clearance.py [--missions 8] [--baseline-rev 9bd8c91]
        [--repeats 5] [--segments 10000]

``campaign``: the flight clearance check of ``mission.compute_metrics``
(``World.path_clearance`` of the logged positions, 10 ms apart) of the first
``--missions`` runs drawn from the bundled ``campaign_lag_limited``
campaign, each flown once with the fused backend. Prints the milliseconds per
mission (median and max over the missions, each mission's time the best of
``--repeats``) with the baseline and with this tree, and how many results
(clearance, segment index, obstacle) are identical.

``paper``: on the bundled paper forest, ``path_clearance`` of a wiggly
start-to-goal line of ``--segments`` segments, ``segment_clearances`` and
``segments_clear`` (planning's query) of as many random segments.

The baseline is the ``quad_drake/planning/world.py`` of ``--baseline-rev``
(read with ``git show``) imported as a module of its own; the rest of the
package is this tree's. Both are timed in this process, alternating, after a
first call that loads the compiled code. Prints the machine's load too.
"""

import argparse
import dataclasses
import os
import subprocess
import time
import types
from pathlib import Path

import numpy as np

from quad_drake import mission
from quad_drake.campaign.config import load_campaign
from quad_drake.campaign.draw import draw_scenario, run_seed
from quad_drake.scenario import bundled_scenario_path, load_scenario

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = ROOT / "quad_drake" / "scenarios" / "campaign_lag_limited.yaml"


def baseline_module(rev: str) -> types.ModuleType:
    """The world module of revision ``rev``, executed as a module of its own."""
    source = subprocess.run(
        ["git", "show", f"{rev}:quad_drake/planning/world.py"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    module = types.ModuleType(f"baseline_world_{rev}")
    exec(compile(source, f"{rev}:quad_drake/planning/world.py", "exec"), module.__dict__)
    return module


def as_world(module, world):
    """``world`` rebuilt from ``module``'s classes (same bounds and obstacles), validated."""
    return module.World(
        bounds=module.Bounds(**dataclasses.asdict(world.bounds)),
        trees=[module.Tree(**dataclasses.asdict(t)) for t in world.trees],
        boxes=[module.Box(**dataclasses.asdict(b)) for b in world.boxes],
    ).validate()


def best_wall(call, repeats: int) -> float:
    """Best of ``repeats`` wall times [s] of call()."""
    walls = []
    for _ in range(repeats):
        begin = time.perf_counter()
        call()
        walls.append(time.perf_counter() - begin)
    return min(walls)


def compare(worlds, query, repeats):
    """Best wall times [s] of query(world) for the (baseline, current) worlds, alternating,
    and whether their results are identical."""
    results = [query(w) for w in worlds]  # first calls load the compiled code
    walls = [[], []]
    for _ in range(repeats):
        for side, w in enumerate(worlds):
            walls[side].append(best_wall(lambda w=w: query(w), 1))
    same = all(_identical(results[0], r) for r in results[1:])
    return min(walls[0]), min(walls[1]), same


def _identical(a, b) -> bool:
    """Equal bit for bit: arrays, tuples and lists element by element."""
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(map(_identical, a, b))
    return a == b


def campaign_flights(missions: int):
    """(world, logged positions (N, 3)) of the campaign's first runs, flown fused."""
    campaign = load_campaign(CAMPAIGN)
    for index in range(missions):
        scenario = draw_scenario(
            campaign.config, campaign.scenario, run_seed(campaign.config.seed, index)
        ).resolved()
        result = mission.fly(dataclasses.replace(scenario, backend="fused"))
        yield scenario.world, result.logs.state[:3].T.copy()


def line(label, base_s, this_s, same) -> str:
    return (
        f"{label}: baseline {1e3 * base_s:.2f} ms, this tree {1e3 * this_s:.2f} ms "
        f"({base_s / this_s:.0f}x), results {'identical' if same else 'DIFFER'}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--missions", type=int, default=8)
    parser.add_argument("--baseline-rev", default="9bd8c91")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--segments", type=int, default=10_000)
    args = parser.parse_args()
    baseline = baseline_module(args.baseline_rev)
    print(f"baseline: quad_drake/planning/world.py of {args.baseline_rev}")

    rows = []
    for world, points in campaign_flights(args.missions):
        worlds = (as_world(baseline, world), world)
        rows.append(
            (
                len(points),
                len(world.trees) + len(world.boxes),
                *compare(worlds, lambda w, points=points: w.path_clearance(points), args.repeats),
            )
        )
    base_ms = 1e3 * np.array([r[2] for r in rows])
    this_ms = 1e3 * np.array([r[3] for r in rows])
    print(
        f"campaign flight clearance check, {len(rows)} missions "
        f"({min(r[0] for r in rows)}-{max(r[0] for r in rows)} samples, "
        f"{min(r[1] for r in rows)}-{max(r[1] for r in rows)} obstacles), ms per mission: "
        f"baseline median {np.median(base_ms):.2f} max {base_ms.max():.2f}, this tree median "
        f"{np.median(this_ms):.2f} max {this_ms.max():.2f} "
        f"({np.median(base_ms) / np.median(this_ms):.0f}x); identical results "
        f"{sum(r[4] for r in rows)}/{len(rows)}"
    )

    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    paper = scenario.world.validate()
    worlds = (as_world(baseline, paper), paper)
    n = args.segments
    t = np.linspace(0, 1, n + 1)[:, None]
    start, goal = np.asarray(scenario.start, float), np.asarray(scenario.goal, float)
    path = start + t * (goal - start) + 0.05 * np.sin(40 * t)
    rng = np.random.default_rng(0)
    a = rng.uniform(paper.bounds.min, paper.bounds.max, (n, 3))
    b = a + rng.normal(0.0, 1.0, (n, 3))
    label = f"paper forest ({len(paper.obstacle_names)} obstacles), {n} segments"
    print(
        line(
            f"{label}, path_clearance",
            *compare(worlds, lambda w: w.path_clearance(path), args.repeats),
        )
    )
    print(
        line(
            f"{label}, segment_clearances",
            *compare(worlds, lambda w: w.segment_clearances(a, b), args.repeats),
        )
    )
    print(
        line(
            f"{label}, segments_clear(0.5 m)",
            *compare(worlds, lambda w: w.segments_clear(a, b, 0.5), args.repeats),
        )
    )
    print("load " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
