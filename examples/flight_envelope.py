"""The flight envelope of combined position and yaw steps, as the documented table.

For each step size and yaw step, the vehicle hovers, level, and the
reference jumps; nine directions are tried (axes, diagonals, up and down).
A cell holds when every direction converges to < 1 cm and < 1 deg within
20 s and the tilt stays within the tilt limit + 3 deg. Both laws: the
default and the paper's (paper_faithful).

    python examples/flight_envelope.py [--workers K] [--quick]
"""

import argparse
import os
import sys

from quad_drake.controller import BacksteppingGains
from quad_drake.envelope import ENVELOPE_DIRECTIONS, envelope_rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="processes (default: one per core)"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="one step size, two yaw steps, two directions, 5 s (a smoke test)",
    )
    args = parser.parse_args(argv)
    if args.quick:
        sizes, yaws, directions, duration = (1.0,), (0.0, 90.0), ENVELOPE_DIRECTIONS[:2], 5.0
        print(
            f"quick smoke test: {len(sizes)} step size, {len(yaws)} yaw steps, "
            f"{len(directions)} of the {len(ENVELOPE_DIRECTIONS)} directions, {duration:g} s "
            f"flights (holds: converged by {duration:g} s); not the documented envelope"
        )
    else:
        sizes, yaws = (0.5, 1.0, 2.0), (0.0, 30.0, 90.0, 180.0)
        directions, duration = ENVELOPE_DIRECTIONS, 20.0
    print(
        f"{len(directions)} directions per cell, {duration:g} s per flight; "
        "cell: holds / max tilt [deg] / max final error [cm] / max final yaw error [deg]"
    )
    laws = {
        "default law": BacksteppingGains(),
        "paper_faithful": BacksteppingGains(paper_faithful=True),
    }
    for name, gains in laws.items():
        rows = envelope_rows(
            gains,
            sizes=sizes,
            yaw_steps_deg=yaws,
            directions=directions,
            duration=duration,
            workers=args.workers,
        )
        print(f"\n{name} (tilt limit {gains.tilt_limit_deg:g} deg)\n")
        print("| step | " + " | ".join(f"yaw {y:g} deg" for y in yaws) + " |")
        print("|---|" + "---|" * len(yaws))
        for size in sizes:
            cells = []
            for row in (r for r in rows if r["size_m"] == size):
                verdict = (
                    "holds"
                    if row["holds"]
                    else (
                        f"**fails** ({row['failures']} diverged)"
                        if row["failures"]
                        else "**fails**"
                    )
                )
                cells.append(
                    f"{verdict} / {row['max_tilt_deg']:.1f} / "
                    f"{100 * row['max_final_position_error_m']:.2f} / "
                    f"{row['max_final_yaw_error_deg']:.2f}"
                )
            print(f"| {size:g} m | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
