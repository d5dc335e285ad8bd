"""Compare the paper's pipeline with its successors on the paper forest: the documented table.

Every row flies the bundled paper_forest.yaml mission with one part swapped
(the same start, goal, bounds, inflation, vehicle and simulator):

- planner: grid Dijkstra + condensing (the paper) or GCS over convex regions;
- trajectory: rest-to-rest quintics (the paper) or minimum snap through the waypoints;
- controller: integral backstepping with the default or the tuned gains, LQR
  about hover, or the geometric controller on SO(3).

Columns: planning time (path, plus the min-snap QPs), reference arc length, flight time (trajectory only),
min clearance of the flown path, max and RMS tracking error, control effort
(RMS rotor-speed departure from hover), and the wall time of the simulation.
The full run adds, per row, the same mission under the disturbance cases of
quad_drake.disturbances.cases (1 N wind with gusts, a 0.2 N s push, model
error, sensor noise: max error, and whether it collided), and per controller the largest
combined step (with a 30 deg yaw step, nine directions) that holds (converged,
tilt within the limit + 3 deg) and that converges whatever the tilt.

    python examples/compare_pipelines.py [--quick] [--out DIR] [--workers K]

--quick flies the nominal missions only (CI's smoke test).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from quad_drake import mission
from quad_drake.atomic import check_output_folder, output_folder, write_text_atomic
from quad_drake.controller.gains import BacksteppingGains, bundled_gains_path
from quad_drake.disturbances.cases import model_error, push, sensor_noise, wind_1n
from quad_drake.envelope import ENVELOPE_DIRECTIONS, envelope_rows
from quad_drake.scenario import bundled_scenario_path, load_scenario


def _tuned(s):
    s.controller = BacksteppingGains.from_yaml(bundled_gains_path("tuned"))


#: row name -> how it changes the paper mission (the first row is the paper's pipeline).
ROWS = {
    "grid + quintic + backstepping (paper)": lambda s: None,
    "grid + min-snap + backstepping": lambda s: setattr(s.trajectory, "kind", "min_snap"),
    "GCS + backstepping": lambda s: setattr(s.planner, "kind", "gcs"),
    "grid + quintic + backstepping, tuned gains": _tuned,
    "grid + quintic + LQR": lambda s: setattr(s, "controller_kind", "lqr"),
    "grid + quintic + geometric": lambda s: setattr(s, "controller_kind", "geometric"),
}

#: column -> disturbance case flown in the full comparison.
ROBUSTNESS = {
    "1 N wind +x": wind_1n((1.0, 0.0, 0.0)),
    "push 0.2 N s": push,
    "model error": model_error,
    "sensor noise": sensor_noise,
}

#: Combined step sizes [m] the envelope column tries (with a 30 deg yaw step).
ENVELOPE_SIZES = (1.0, 2.0, 4.0)
ENVELOPE_YAW_DEG = 30.0


def _scenario(change):
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    change(scenario)
    return scenario.validate()


def _flight(scenario, planned=None) -> dict:
    """The figures of one flight of ``scenario``; planned: a (plan, trajectory) to fly."""
    plan, trajectory = planned or (None, None)
    m = mission.fly(scenario, plan=plan, trajectory=trajectory).metrics
    return {
        key: m[key]
        for key in (
            "planning_time_s",
            "trajectory_time_s",
            "reference_length_m",
            "flight_time_s",
            "min_clearance_m",
            "collision",
            "max_position_error_m",
            "rms_position_error_m",
            "final_position_error_m",
            "max_tilt_deg",
            "rms_rotor_speed_deviation_rad_s",
            "saturated_fraction",
            "wall_time_s",
        )
    }


def _envelope(scenario, workers: int) -> dict:
    """The largest ENVELOPE_SIZES steps, with a 30 deg yaw step, in all nine directions:

    held_m: converged (< 1 cm, < 1 deg at 20 s) with the tilt within the tilt limit + 3 deg
    (StepOutcome.holds); converged_m: converged whatever the tilt, and the largest tilt
    of those flights (the peers have no tilt limit of their own). None: not even the first.
    """
    rows = envelope_rows(
        scenario.controller,
        sizes=ENVELOPE_SIZES,
        yaw_steps_deg=(ENVELOPE_YAW_DEG,),
        directions=ENVELOPE_DIRECTIONS,
        workers=workers,
        controller=scenario.controller_choice,
    )
    held = converged = tilt = None
    holding = True  # every smaller size held too
    for row in sorted(rows, key=lambda r: r["size_m"]):
        if (
            row["failures"]
            or row["max_final_position_error_m"] >= 0.01
            or (row["max_final_yaw_error_deg"] >= 1.0)
        ):
            break
        converged, tilt = row["size_m"], max(row["max_tilt_deg"], tilt or 0.0)
        holding = holding and row["holds"]
        if holding:
            held = row["size_m"]
    return {"held_m": held, "converged_m": converged, "max_tilt_deg": tilt}


def compare(*, quick: bool, workers: int = 1, progress=print) -> list[dict]:
    """One dict per row of ROWS: the nominal flight, and (full) robustness and envelope."""
    results = []
    envelopes: dict[tuple, dict] = {}
    for name, change in ROWS.items():
        scenario = _scenario(change)
        planned = mission.plan_mission(scenario)
        row = {"pipeline": name, "nominal": _flight(scenario, planned)}
        progress(f"{name}: nominal flown", file=sys.stderr, flush=True)
        if not quick:
            row["robustness"] = {}
            for case, apply in ROBUSTNESS.items():
                disturbed = _scenario(change)
                apply(disturbed)
                # The disturbances change nothing the planner sees: fly the same plan.
                row["robustness"][case] = _flight(disturbed.validate(), planned)
            # Planner and trajectory rows share their controller's envelope.
            key = (scenario.controller_kind, repr(scenario.controller))
            if key not in envelopes:
                envelopes[key] = _envelope(scenario, workers)
            row["envelope"] = envelopes[key]
            progress(f"{name}: robustness and envelope flown", file=sys.stderr, flush=True)
        results.append(row)
    return results


#: The line above a --quick run's table: its columns are the full run's first ones.
QUICK_NOTE = (
    "quick smoke test: the nominal missions only; the disturbance and envelope "
    "columns of the documented table need the full run"
)


def markdown_table(results: list[dict]) -> str:
    """The documented comparison table."""
    full = "robustness" in results[0]
    error = mission.format_error_length
    head = [
        "pipeline",
        "planning + trajectory",
        "reference length",
        "flight time",
        "min clearance",
        "max error",
        "RMS error",
        "effort (RMS rotor dev.)",
        "sim wall time",
    ]
    if full:
        head += [f"max error, {case}" for case in ROBUSTNESS]
        head += [f"step + {ENVELOPE_YAW_DEG:g} deg yaw: held / converged (max tilt)"]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for row in results:
        n = row["nominal"]
        cells = [
            row["pipeline"],
            f"{n['planning_time_s'] + n['trajectory_time_s']:.2f} s",
            f"{n['reference_length_m']:.2f} m",
            f"{n['flight_time_s']:.2f} s",
            f"{n['min_clearance_m']:.3f} m",
            error(n["max_position_error_m"]),
            error(n["rms_position_error_m"]),
            f"{n['rms_rotor_speed_deviation_rad_s']:.2f} rad/s",
            f"{n['wall_time_s']:.2f} s",
        ]
        if full:
            for case in ROBUSTNESS:
                r = row["robustness"][case]
                cells.append(
                    error(r["max_position_error_m"]) + (" **collision**" if r["collision"] else "")
                )
            env = row["envelope"]
            size = lambda v: "none" if v is None else f"{v:g} m"  # noqa: E731
            cells.append(
                f"{size(env['held_m'])} / {size(env['converged_m'])}"
                + ("" if env["max_tilt_deg"] is None else f" ({env['max_tilt_deg']:.0f} deg)")
            )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="the nominal missions only (a smoke test)"
    )
    parser.add_argument(
        "--out", metavar="DIR", help="also write comparison.json and comparison.md into DIR"
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="processes for the envelope flights (default: one per core)",
    )
    args = parser.parse_args(argv)
    if args.out:
        check_output_folder(args.out)
    start = time.perf_counter()
    results = compare(quick=args.quick, workers=args.workers)
    table = (QUICK_NOTE + "\n\n" if args.quick else "") + markdown_table(results)
    print(table)
    print(
        f"\n{len(results)} pipelines compared in {time.perf_counter() - start:.0f} s",
        file=sys.stderr,
    )
    if args.out:
        with output_folder(args.out) as tmp:
            write_text_atomic(
                tmp / "comparison.json", json.dumps(results, indent=2, allow_nan=False) + "\n"
            )
            write_text_atomic(tmp / "comparison.md", table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
