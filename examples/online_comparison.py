"""Known map against a map built in flight: the online planner (planner.kind online) and
the paper's offline planner on the same random forests.

Two parts, each forest flown by every planner under ideal conditions (no wind, noise or
lag: the planners are compared, not the controller), on the fused backend:

1. the forests of the bundled campaign (quad_drake/scenarios/campaign_random_forests.yaml:
   run k's forest.seed and forest.tree_count as that campaign draws them), at 2 m/s:
   known map, and online with 10 m of sensing range;
2. a density sweep: 10-60 trunks in the same 16 x 12 m map, at 1, 2 and 3 m/s average
   speed: known map, online with 5 m and with 10 m of range.

Success: the vehicle reaches the goal (final error below 5 cm after the hold) without
touching a trunk. The difficulty of a forest is stated by its trunk density
(trunks per 100 m^2) and by how much longer than the straight line the known-map
planner's path is (its detour).

    python examples/online_comparison.py --out online_comparison [--forests 200]
        [--sweep-forests 5] [--workers 2] [--quick]

Writes runs.csv, summary.json, summary.md (the documented table) and online_comparison.png
into --out (one set, written atomically).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

SUCCESS_FINAL_ERROR_M = 0.05
FIELDS = (
    "part",
    "forest",
    "seed",
    "trees",
    "speed",
    "planner",
    "range_m",
    "outcome",
    "reached",
    "collision",
    "min_clearance_m",
    "final_error_m",
    "flight_time_s",
    "known_flight_time_s",
    "detour",
    "replans",
    "replan_p50_ms",
    "replan_p99_ms",
    "replan_max_ms",
    "wall_time_s",
    "reason",
)


def _scenario(seed: int, trees: int, speed: float, planner: str, sensing: float):
    from quad_drake.scenario import bundled_scenario_path, load_scenario

    scenario = load_scenario(bundled_scenario_path("random_forest"))
    scenario.forest.seed, scenario.forest.tree_count = int(seed), int(trees)
    scenario.trajectory.average_speed = float(speed)
    scenario.planner.kind = planner
    scenario.sensor.max_range = float(sensing)
    return scenario


def fly_one(job: dict) -> dict:
    """One flight's row (FIELDS)."""
    from quad_drake import mission
    from quad_drake.config import ConfigError
    from quad_drake.planning import NoPathError

    row = dict.fromkeys(FIELDS)
    row.update(job)
    start = time.perf_counter()
    try:
        result = mission.fly(
            _scenario(
                job["seed"], job["trees"], job["speed"], job["planner"], job["range_m"] or 10.0
            )
        )
    except NoPathError:
        row.update(outcome="no_path", reached=False)
    except ConfigError as e:
        row.update(outcome="invalid", reason=str(e)[:200])
    except Exception as e:  # noqa: BLE001 - one bad flight must not end the comparison
        row.update(outcome="error", reached=False, reason=f"{type(e).__name__}: {e}"[:200])
    else:
        m = result.metrics
        online = m["planner"] == "online"
        reached = (m["reached_goal"] if online else True) and m[
            "final_position_error_m"
        ] < SUCCESS_FINAL_ERROR_M
        straight = float(np.linalg.norm(np.subtract(result.scenario.goal, result.scenario.start)))
        row.update(
            outcome="ok" if reached and not m["collision"] else "failed",
            reached=reached,
            collision=m["collision"],
            min_clearance_m=m["min_clearance_m"],
            final_error_m=m["final_position_error_m"],
            flight_time_s=m["flight_time_s"],
            known_flight_time_s=(m["known_map_flight_time_s"] if online else m["flight_time_s"]),
            detour=None if online else m["path_length_m"] / straight,
        )
        if online:
            times = m["replan_time_s"]
            row.update(
                replans=m["replans"],
                **{
                    f"replan_{k}_ms": None if times[k] is None else 1e3 * times[k]
                    for k in ("p50", "p99", "max")
                },
            )
    row["wall_time_s"] = time.perf_counter() - start
    return row


_INTS, _BOOLS, _TEXTS = (
    ("forest", "seed", "trees", "replans"),
    ("reached", "collision"),
    ("part", "planner", "outcome", "reason"),
)


def read_rows(path: Path) -> list[dict]:
    """The rows of a runs.csv this script wrote, typed as fly_one returns them."""
    rows = []
    with open(path, newline="") as f:
        for raw in csv.DictReader(f):
            row = {}
            for key in FIELDS:
                text = raw[key]
                row[key] = (
                    text
                    if key in _TEXTS
                    else None
                    if text == ""
                    else int(text)
                    if key in _INTS
                    else text == "True"
                    if key in _BOOLS
                    else float(text)
                )
            rows.append(row)
    return rows


def jobs(forests: int, sweep_forests: int, densities, speeds) -> list[dict]:
    from quad_drake.campaign import load_campaign
    from quad_drake.campaign.draw import draw_scenario, run_seed
    from quad_drake.scenario import bundled_scenario_path

    campaign = load_campaign(bundled_scenario_path("campaign_random_forests"))
    base = campaign.scenario
    out = []
    for k in range(forests):
        drawn = draw_scenario(campaign.config, base, run_seed(campaign.config.seed, k))
        for planner, sensing in (("grid", None), ("online", 10.0)):
            out.append(
                dict(
                    part="campaign",
                    forest=k,
                    seed=drawn.forest.seed,
                    trees=drawn.forest.tree_count,
                    speed=2.0,
                    planner=planner,
                    range_m=sensing,
                )
            )
    for trees in densities:
        for k in range(sweep_forests):
            for speed in speeds:
                for planner, sensing in (("grid", None), ("online", 5.0), ("online", 10.0)):
                    out.append(
                        dict(
                            part="sweep",
                            forest=k,
                            seed=1000 + k,
                            trees=trees,
                            speed=speed,
                            planner=planner,
                            range_m=sensing,
                        )
                    )
    return out


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    from quad_drake.campaign import wilson_interval

    return wilson_interval(successes, n, z) if n else (float("nan"), float("nan"))


def summarize(rows: list[dict]) -> dict:
    """Per (part, trees or all, speed, planner, range): success over the forests the
    known-map planner solves, collisions, flight-time ratio, replan times."""
    known = {
        (r["part"], r["forest"], r["trees"], r["speed"]): r for r in rows if r["planner"] == "grid"
    }
    groups: dict = {}
    for r in rows:
        if r["planner"] == "grid":
            continue
        base = known.get((r["part"], r["forest"], r["trees"], r["speed"]))
        solvable = base is not None and base["outcome"] == "ok"
        key = (r["part"], r["trees"] if r["part"] == "sweep" else "15-30", r["speed"], r["range_m"])
        g = groups.setdefault(key, {"rows": [], "known_ok": 0, "forests": 0})
        g["forests"] += 1
        if solvable:
            g["known_ok"] += 1
            g["rows"].append(r)
    out = []
    for (part, trees, speed, sensing), g in sorted(
        groups.items(), key=lambda kv: (kv[0][0], str(kv[0][1]).zfill(5), kv[0][2], kv[0][3])
    ):
        rs = g["rows"]
        ok = sum(r["outcome"] == "ok" for r in rs)
        lo, hi = wilson(ok, len(rs))
        ratios = [
            r["flight_time_s"] / r["known_flight_time_s"]
            for r in rs
            if r["outcome"] == "ok" and r["known_flight_time_s"]
        ]
        p99 = [r["replan_p99_ms"] for r in rs if r["replan_p99_ms"] is not None]
        mx = [r["replan_max_ms"] for r in rs if r["replan_max_ms"] is not None]
        out.append(
            {
                "part": part,
                "trees": trees,
                "speed_m_s": speed,
                "range_m": sensing,
                "forests": g["forests"],
                "known_map_solved": g["known_ok"],
                "online_success": ok,
                "success_rate": ok / len(rs) if rs else None,
                "wilson_95": [lo, hi],
                "collisions": sum(bool(r["collision"]) for r in rs),
                "flight_time_ratio_median": float(np.median(ratios)) if ratios else None,
                "flight_time_ratio_p90": float(np.percentile(ratios, 90)) if ratios else None,
                "within_1_25": (float(np.mean(np.asarray(ratios) <= 1.25)) if ratios else None),
                "replan_p99_ms_median": float(np.median(p99)) if p99 else None,
                "replan_max_ms": float(max(mx)) if mx else None,
            }
        )
    known_rows = [r for r in rows if r["planner"] == "grid" and r["outcome"] == "ok"]
    detours = {
        t: float(np.median([r["detour"] for r in known_rows if r["trees"] == t]))
        for t in sorted({r["trees"] for r in known_rows if r["part"] == "sweep"})
    }
    return {
        "groups": out,
        "known_map_detour_median": detours,
        "success_definition": f"reached the goal (final error < "
        f"{SUCCESS_FINAL_ERROR_M} m after the hold), no collision; "
        f"over the forests the known-map planner solves",
    }


def table(summary: dict) -> str:
    lines = [
        "| forests | trunks | speed | range | success (Wilson 95 %) | collisions | "
        "flight time / known: median, p90, share <= 1.25 | replan p99 (median), max |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for g in summary["groups"]:
        rate = (
            "-"
            if g["success_rate"] is None
            else f"{g['online_success']}/{g['known_map_solved']} = "
            f"{100 * g['success_rate']:.1f} % ({100 * g['wilson_95'][0]:.1f}-"
            f"{100 * g['wilson_95'][1]:.1f})"
        )
        ratio = (
            "-"
            if g["flight_time_ratio_median"] is None
            else f"{g['flight_time_ratio_median']:.2f}, {g['flight_time_ratio_p90']:.2f}, "
            f"{100 * g['within_1_25']:.0f} %"
        )
        replan = (
            "-"
            if g["replan_p99_ms_median"] is None
            else f"{g['replan_p99_ms_median']:.1f} ms, {g['replan_max_ms']:.0f} ms"
        )
        lines.append(
            f"| {g['part']} | {g['trees']} | {g['speed_m_s']:g} m/s | "
            f"{g['range_m']:g} m | {rate} | {g['collisions']} | {ratio} | {replan} |"
        )
    return "\n".join(lines) + "\n"


def plot(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from quad_drake.atomic import atomic_path

    sweep = [g for g in summary["groups"] if g["part"] == "sweep" and g["success_rate"] is not None]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for speed in sorted({g["speed_m_s"] for g in sweep}):
        for sensing, style in ((5.0, "--"), (10.0, "-")):
            gs = [g for g in sweep if g["speed_m_s"] == speed and g["range_m"] == sensing]
            if not gs:
                continue
            trees = [g["trees"] for g in gs]
            label = f"{speed:g} m/s, {sensing:g} m"
            axes[0].plot(
                trees, [100 * g["success_rate"] for g in gs], style, marker="o", label=label
            )
            axes[1].plot(
                trees,
                [g["flight_time_ratio_median"] or np.nan for g in gs],
                style,
                marker="o",
                label=label,
            )
    axes[0].set(
        xlabel="trunks in the 16 x 12 m map",
        ylabel="online success [%]",
        title="Success over forests the known map solves",
    )
    axes[1].set(
        xlabel="trunks in the 16 x 12 m map",
        ylabel="flight time / known-map",
        title="Flight time against the known-map plan (median)",
    )
    axes[1].axhline(1.25, color="grey", lw=0.8)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="online_comparison")
    parser.add_argument("--forests", type=int, default=200)
    parser.add_argument("--sweep-forests", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--from-csv",
        metavar="CSV",
        help="summarize the runs.csv of an earlier comparison (no flights)",
    )
    parser.add_argument(
        "--quick", action="store_true", help="1 campaign forest, 1 sweep forest of 10 trunks, 2 m/s"
    )
    args = parser.parse_args(argv)
    densities, speeds = (10, 20, 30, 40, 50, 60), (1.0, 2.0, 3.0)
    if args.quick:
        args.forests, args.sweep_forests, densities, speeds = 1, 1, (10,), (2.0,)
        print(
            "quick smoke test: 1 campaign forest, 1 sweep forest of 10 trunks at 2 m/s "
            "(the comparison: --forests 200 --sweep-forests 5, 10-60 trunks, 1-3 m/s)"
        )
    if args.from_csv:
        rows = read_rows(Path(args.from_csv))
        todo = []
    else:
        todo = jobs(args.forests, args.sweep_forests, densities, speeds)
        rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        for k, row in enumerate(pool.map(fly_one, todo, chunksize=1)):
            rows.append(row)
            print(
                f"[{k + 1}/{len(todo)}] {row['part']} forest {row['forest']} "
                f"{row['trees']} trunks {row['speed']:g} m/s {row['planner']} "
                f"{row['range_m'] or ''}: {row['outcome']}",
                file=sys.stderr,
                flush=True,
            )
    summary = summarize(rows)
    from quad_drake.atomic import output_folder, write_text_atomic

    with output_folder(Path(args.out)) as tmp:
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
        write_text_atomic(tmp / "runs.csv", buffer.getvalue())
        write_text_atomic(tmp / "summary.json", json.dumps(summary, indent=2) + "\n")
        write_text_atomic(tmp / "summary.md", table(summary))
        plot(summary, tmp / "online_comparison.png")
    print(table(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
