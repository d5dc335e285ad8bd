"""Replan time of the online planner, against baselines measured in the same run.

    python benchmarks/bench_online.py [--forests 20] [--quick]

Flies the first ``--forests`` forests of the bundled campaign_online campaign (one process,
nothing else should run) and collects the wall time of every replan that searched (the
guide A*, the local goal, the trajectory and its safety checks; not the replans after
arrival). Baselines from the same run and forests: the known-map planner's whole plan
(plan_path on the full map: grid, Dijkstra, condensing; what the online planner replaces
by replanning) and one scan's map update (OccupancyMapper). Prints p50, p99 and max [ms],
the share of replans under the 20 ms target, and the ratios.
"""

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

TARGET_MS = 20.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--forests", type=int, default=20)
    parser.add_argument("--quick", action="store_true", help="2 forests")
    args = parser.parse_args(argv)
    forests = 2 if args.quick else args.forests

    from quad_drake import mission
    from quad_drake.campaign import load_campaign
    from quad_drake.campaign.draw import draw_scenario, run_seed
    from quad_drake.planning import plan_path
    from quad_drake.planning.online import OccupancyMapper
    from quad_drake.scenario import bundled_scenario_path

    campaign = load_campaign(bundled_scenario_path("campaign_online"))
    replans, plans, scans = [], [], []
    original = OccupancyMapper._integrate

    def timed(self, context, state):
        start = time.perf_counter()
        original(self, context, state)
        scans.append(time.perf_counter() - start)

    OccupancyMapper._integrate = timed
    load = os.getloadavg()
    wall = time.perf_counter()
    for k in range(forests):
        scenario = draw_scenario(
            campaign.config, campaign.scenario, run_seed(campaign.config.seed, k)
        ).resolved()
        result = mission.fly(scenario)
        replans.extend(result.plan.replan_times())
        start = time.perf_counter()
        plan_path(scenario)
        plans.append(time.perf_counter() - start)
        print(
            f"forest {k}: {scenario.forest.tree_count} trunks, "
            f"{result.metrics['replans']} replans, reached "
            f"{result.metrics['reached_goal']}",
            file=sys.stderr,
            flush=True,
        )
    replans_ms, plans_ms, scans_ms = (1e3 * np.asarray(v) for v in (replans, plans, scans))

    def row(name, values):
        return (
            f"| {name} | {len(values)} | {np.percentile(values, 50):.2f} | "
            f"{np.percentile(values, 99):.2f} | {values.max():.2f} |"
        )

    print(
        f"{forests} forests of campaign_online; machine load (1, 5, 15 min) "
        f"{', '.join(f'{v:.2f}' for v in load)} at start; {os.cpu_count()} cores; "
        f"whole run {time.perf_counter() - wall:.0f} s.\n"
    )
    print("| what | count | p50 [ms] | p99 [ms] | max [ms] |\n|---|---|---|---|---|")
    print(row("replan (online planner)", replans_ms))
    print(row("map update, one scan (baseline)", scans_ms))
    print(row("known-map plan_path, whole map (baseline)", plans_ms))
    p99 = np.percentile(replans_ms, 99)
    print(
        f"\nreplans under {TARGET_MS:g} ms: {100 * np.mean(replans_ms <= TARGET_MS):.1f} %; "
        f"replan p99 / target = {p99 / TARGET_MS:.2f}; replan p99 / known-map plan "
        f"median = {p99 / np.median(plans_ms):.2f}; replan p50 / scan p50 = "
        f"{np.percentile(replans_ms, 50) / np.percentile(scans_ms, 50):.2f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
