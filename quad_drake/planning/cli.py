"""``quad-drake plan``: plan a scenario's path and trajectory and report it.

    quad-drake plan [SCENARIO.yaml] [--resolution R] [--connectivity 6|26]
                    [--planner grid|gcs] [--trajectory quintic|min_snap]
                    [--forest scenario|random] [--seed N] [--json] [--out DIR]

Without SCENARIO the bundled ``paper_forest.yaml`` is used. Prints the grid
size, planning time, raw and condensed lengths and the reduction, the
waypoints, each segment's duration and speeds, and the total flight time (or
all of it as JSON with ``--json``). With ``--out DIR`` it also writes the
paper's Fig. 3 as ``DIR/path_top.png`` and ``DIR/path_3d.png`` and the report
as ``DIR/plan.json``. A random forest (the scenario's ``forest:`` block, or
``--forest random --seed N``) is generated first and planned through.

The lead's ``quad_drake/cli.py`` wires this in as the ``plan`` command; it can
also be run as ``python -m quad_drake.planning.cli``.
"""

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from quad_drake.kinds import FOREST_KINDS, PLANNER_KINDS, TRAJECTORY_KINDS

if TYPE_CHECKING:
    from quad_drake.planning.planner import PlanResult

__all__ = [
    "configure_parser",
    "add_planner_arguments",
    "check_seed_applies",
    "run",
    "plan_report",
    "format_report",
    "main",
]


def add_planner_arguments(parser: argparse.ArgumentParser) -> None:
    """--planner and --trajectory (``plan`` and ``fly``)."""
    parser.add_argument(
        "--planner",
        choices=PLANNER_KINDS,
        help="grid Dijkstra with condensing, or Drake's graph of convex sets "
        "over convex free regions (planner.kind; default: the scenario's)",
    )
    parser.add_argument(
        "--trajectory",
        choices=TRAJECTORY_KINDS,
        help="rest-to-rest quintics, or minimum snap through the waypoints "
        "(trajectory.kind, grid planner; default: the scenario's)",
    )


def check_seed_applies(args, scenario, source) -> None:
    """``--seed`` seeds a random forest: refused (ConfigError) when the scenario flies its own."""
    from quad_drake.config import ConfigError

    if args.seed is not None and scenario.forest.kind != "random":
        raise ConfigError(
            f"--seed {args.seed} seeds a random forest, but {source} flies its "
            f"own trees (forest.kind {scenario.forest.kind!r}): add --forest "
            f"random"
        )


def configure_parser(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Adds the ``plan`` arguments to ``parser`` and returns it."""
    parser.add_argument(
        "scenario",
        nargs="?",
        metavar="SCENARIO.yaml",
        help="scenario file (default: the bundled paper_forest.yaml)",
    )
    parser.add_argument(
        "--resolution",
        type=float,
        metavar="R",
        help="grid cell size in m (default: the scenario's planner.resolution)",
    )
    parser.add_argument(
        "--connectivity",
        type=int,
        choices=(6, 26),
        help="grid moves per cell (default: the scenario's planner.connectivity)",
    )
    parser.add_argument(
        "--forest",
        choices=FOREST_KINDS,
        help="the scenario's trees and boxes, or a seeded random forest in its "
        "map (default: the scenario's forest.kind)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        metavar="N",
        help="random forest seed (default: the scenario's forest.seed)",
    )
    add_planner_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument(
        "--out", metavar="DIR", help="write path_top.png, path_3d.png and plan.json into DIR"
    )
    return parser


def plan_report(scenario, plan, trajectory) -> dict:
    """The report (JSON-friendly dict) of a plan and its trajectory (quintic, min-snap or GCS).

    Its clearances (straight_line_clearance_m, condensed_clearance_m, clearance_m
    and the trajectory's clearance_m) are beyond the vehicle radius, as fly's
    (``clearance_definition``); null in a world without obstacles.
    """
    from quad_drake.planning.random_forest import describe_forest
    from quad_drake.planning.world import CLEARANCE_DEFINITION, clearance_beyond_radius

    report = plan.to_dict()
    report["start"] = list(map(float, scenario.start))
    report["goal"] = list(map(float, scenario.goal))
    report["yaw_rad"] = float(scenario.yaw)
    report["trajectory"] = {"kind": "gcs"} if trajectory is plan else trajectory.to_dict()
    report["total_flight_time_s"] = trajectory.total_duration
    radius = report["vehicle_radius_m"] = scenario.vehicle.vehicle_radius
    report["clearance_definition"] = CLEARANCE_DEFINITION
    for part, key in (
        (report, "straight_line_clearance_m"),
        (report, "condensed_clearance_m"),
        (report, "clearance_m"),
        (report["trajectory"], "clearance_m"),
    ):
        if part.get(key) is not None:  # to_dict's are the centre line's (None: infinite)
            part[key] = clearance_beyond_radius(part[key], radius)
    report["forest"] = {
        "kind": scenario.forest.kind,
        "seed": scenario.forest.seed,
        "trees": len(scenario.world.trees),
        "boxes": len(scenario.world.boxes),
        "description": describe_forest(scenario),
    }
    return report


def _clearance(meters, obstacle) -> str:
    """A clearance beyond the vehicle radius [m] and its obstacle; None: no obstacles."""
    if meters is None:
        return "unbounded (no obstacles)"
    return f"{meters:.3f} m beyond the vehicle radius" + (
        f" (to {obstacle})" if obstacle is not None else ""
    )


def _gcs_lines(report: dict) -> list[str]:
    return [
        f"GCS: {report['num_regions']} convex free regions, {report['num_segments']} Bezier "
        f"segments of order {report['order']} ({report['solver']}); obstacles inflated by "
        f"{report['inflation_m']:.3f} m (vehicle radius {report['vehicle_radius_m']:.3f} m + "
        f"safety margin)",
        f"planning time: {report['planning_time_s']:.3f} s (grid path for the seeds "
        f"{report['seed_path_time_s']:.3f} s, regions {report['region_time_s']:.3f} s, GCS "
        f"{report['solve_time_s']:.3f} s)",
        f"path: {report['path_length_m']:.2f} m; checked clearance "
        f"{_clearance(report['clearance_m'], report['clearance_obstacle'])}; peaks "
        f"{report['peak_speed_m_s']:.3f} m/s, {report['peak_acceleration_m_s2']:.3f} m/s2 "
        f"(time scale {report['time_scale']:.3f})",
        "segment joints [m]:",
    ]


def _grid_lines(report: dict) -> list[str]:
    shape = report["grid_shape"]
    return [
        f"grid: {shape[0]} x {shape[1]} x {shape[2]} = {report['grid_cells']} cells at "
        f"{report['resolution_m']:g} m, {report['connectivity']}-connected; obstacles "
        f"inflated by {report['inflation_m']:.3f} m (vehicle radius "
        f"{report['vehicle_radius_m']:.3f} m + safety margin {report['safety_margin_m']:g} m)",
        f"planning time: {report['planning_time_s']:.3f} s (grid {report['grid_time_s']:.3f} s, "
        f"Dijkstra {report['search_time_s']:.3f} s, condensing {report['condense_time_s']:.3f} s)",
        f"straight line start-goal: {report['straight_line_length_m']:.2f} m, "
        + ("blocked" if report["straight_line_blocked"] else "free")
        + (
            " (no obstacles)"
            if report["straight_line_clearance_m"] is None
            else f" (clearance {_clearance(report['straight_line_clearance_m'], None)})"
        ),
        f"raw Dijkstra path: {report['raw_length_m']:.2f} m, {report['raw_points']} points",
        f"condensed path: {report['condensed_length_m']:.2f} m, {len(report['waypoints'])} "
        f"waypoints, {report['reduction_percent']:.1f} % shorter; min clearance "
        f"{_clearance(report['condensed_clearance_m'], report['condensed_nearest_obstacle'])}",
        "waypoints [m]:",
    ]


def format_report(report: dict, source: str) -> str:
    """Human-readable text of :func:`plan_report`."""
    lines = [
        f"scenario: {source}"
        + (f", {report['forest']['description']}" if report["forest"]["kind"] == "random" else "")
    ]
    gcs = report.get("planner") == "gcs"
    lines += _gcs_lines(report) if gcs else _grid_lines(report)
    for i, p in enumerate(report["waypoints"]):
        x, y, z = (round(v, 3) + 0.0 for v in p)  # + 0.0: no "-0.000"
        lines.append(f"  {i}: ({x:8.3f}, {y:8.3f}, {z:8.3f})")
    trajectory = report["trajectory"]
    if "segments" in trajectory:
        lines.append("segments (quintic, rest to rest):")
        lines.append(
            "   #  length[m]  duration[s]  v_avg[m/s]  v_peak[m/s]  a_peak[m/s2]  reductions"
        )
        for i, s in enumerate(trajectory["segments"]):
            lines.append(
                f"  {i:2d}  {s['length_m']:9.3f}  {s['duration_s']:11.3f}  "
                f"{s['average_speed_m_s']:10.3f}  {s['peak_speed_m_s']:11.3f}  "
                f"{s['peak_acceleration_m_s2']:12.3f}  {s['reductions']:10d}"
            )
    elif not gcs:
        lines.append(
            f"minimum snap through {len(trajectory['waypoints'])} waypoints "
            f"({trajectory['inserted_waypoints']} inserted), degree {trajectory['degree']}, "
            f"{trajectory['time_allocation']} time allocation, {trajectory['qp_solves']} QPs "
            f"({trajectory['solver']}) in {trajectory['solve_time_s']:.3f} s; checked clearance "
            f"{_clearance(trajectory['clearance_m'], trajectory['nearest_obstacle'])}; peaks "
            f"{trajectory['peak_speed_m_s']:.3f} m/s, "
            f"{trajectory['peak_acceleration_m_s2']:.3f} m/s2"
        )
        lines.append(
            "segment durations [s]: "
            + ", ".join(f"{d:.3f}" for d in trajectory["segment_durations_s"])
        )
    lines.append(
        f"total flight time: {report['total_flight_time_s']:.3f} s; "
        f"yaw reference {report['yaw_rad']:g} rad (constant)"
    )
    return "\n".join(lines)


def _write_json(path: Path, data: dict) -> None:
    """Writes ``data`` as JSON atomically."""
    from quad_drake.atomic import write_text_atomic

    write_text_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


#: plan's options and the scenario fields they set (quad_drake.options.apply_options).
_PLAN_OPTIONS = {
    "planner": "planner.kind",
    "resolution": "planner.resolution",
    "connectivity": "planner.connectivity",
    "trajectory": "trajectory.kind",
    "forest": "forest.kind",
    "seed": "forest.seed",
}


def run(args) -> int:
    """Runs ``plan`` with parsed ``args``; returns the exit code.

    Bad input (ConfigError/ValueError/FileNotFoundError) prints one line to
    stderr and returns 2.
    """
    from quad_drake.config import ConfigError
    from quad_drake.planning import NoPathError

    try:
        from quad_drake.atomic import check_output_folder, output_folder
        from quad_drake.mission import plan_mission
        from quad_drake.options import apply_options
        from quad_drake.scenario import bundled_scenario_path, load_scenario

        source = args.scenario or str(bundled_scenario_path("paper_forest"))
        if args.out:
            check_output_folder(args.out)
        scenario = load_scenario(source)
        apply_options(scenario, args, _PLAN_OPTIONS, source=source)
        check_seed_applies(args, scenario, source)
        try:
            scenario = scenario.resolved()
            plan, trajectory = plan_mission(scenario)
        except ValueError as e:  # a start in an obstacle, no path, ...: name the file
            raise ConfigError(f"{source}: {e}") from None
        if plan is None:  # planner.kind online on a map with no path
            raise NoPathError("the known map has no path from start to goal")
        report = plan_report(scenario, plan, trajectory)
        report["scenario"] = str(source)
        if scenario.planner.kind == "online":
            report["note"] = (
                "planner.kind online plans in flight (quad-drake fly): this is "
                "the known-map plan its flights are measured against"
            )
        files = {}
        if args.out:
            from quad_drake.visualization.path_figures import save_path_figures

            out = Path(args.out)
            paths: dict[str, Any]
            if trajectory is plan:  # GCS: its trajectory stands for the path
                paths = dict(
                    raw_path=plan.sampled_path(), raw_label="GCS trajectory", regions=plan.regions
                )
            else:  # the grid planner's PlanResult (planner.kind grid, or online's known map)
                grid_plan = cast("PlanResult", plan)
                paths = dict(raw_path=grid_plan.raw_path, waypoints=grid_plan.waypoints)
            with output_folder(out) as tmp:
                figures = save_path_figures(
                    scenario.world,
                    tmp,
                    inflation=plan.inflation,
                    start=scenario.start,
                    goal=scenario.goal,
                    title=Path(source).stem,
                    **paths,
                )
                files = {k: str(out / Path(v).name) for k, v in figures.items()}
                files["report"] = str(out / "plan.json")
                report["files"] = files
                _write_json(tmp / "plan.json", report)
    except (ConfigError, ValueError, FileNotFoundError) as e:
        print(f"quad-drake plan: error: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(format_report(report, source))
        if "note" in report:
            print(f"note: {report['note']}")
        for name, path in files.items():
            print(f"wrote {name}: {path}")
    return 0


def main(argv=None) -> int:
    """Entry point for ``python -m quad_drake.planning.cli``."""
    parser = configure_parser(
        argparse.ArgumentParser(prog="quad-drake plan", description=__doc__.splitlines()[0])
    )
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
