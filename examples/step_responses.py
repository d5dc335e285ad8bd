"""Step responses of the closed loop from hover: 1 m in x, y, z and 45 deg in yaw.

Writes step_<axis>.png (the stepped coordinate against its target, with the
overshoot and final error in the title) and attitude_tracking.png (roll,
pitch, yaw against the controller's attitude reference during the x step).

    python examples/step_responses.py [--out DIR] [--duration S] [--quick]
"""

import argparse
import math
import os
import sys

import numpy as np
from matplotlib.figure import Figure

from quad_drake.simulation import constant_reference, simulate_tracking
from quad_drake.visualization.figures import save_figure

STEPS = {"x": (0, 1.0), "y": (1, 1.0), "z": (2, 1.0), "yaw": (5, math.radians(45))}
HOVER = np.array([0.0, 0.0, 2.0])  # m, start and reference before the step


def step_response(axis: str, duration: float):
    index, size = STEPS[axis]
    goal, yaw = HOVER.copy(), 0.0
    if index < 3:
        goal[index] += size
    else:
        yaw = size
    x0 = np.zeros(12)
    x0[:3] = HOVER
    logs = simulate_tracking(constant_reference(goal, duration), initial_state=x0, yaw=yaw)
    signal = logs.state[index] - x0[index]
    return logs, signal, size


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/step_responses", help="output directory")
    parser.add_argument("--duration", type=float, default=20.0, help="simulated time [s]")
    parser.add_argument("--quick", action="store_true", help="2 s runs (for the tests)")
    args = parser.parse_args(argv)
    duration = 2.0 if args.quick else args.duration
    # A quick run has not settled: its last error is no final error.
    end = f"error at {duration:g} s" if args.quick else "final error"
    if args.quick:
        print(
            f"quick smoke test: {duration:g} s runs instead of {args.duration:g} s; the "
            f"responses have not settled"
        )
    os.makedirs(args.out, exist_ok=True)
    for axis in STEPS:
        logs, signal, size = step_response(axis, duration)
        unit, scale = ("deg", 180 / math.pi) if axis == "yaw" else ("m", 1.0)
        overshoot = 100 * (signal.max() - size) / size
        final = (signal[-1] - size) * scale
        fig = Figure(figsize=(7, 3.5), layout="constrained")
        ax = fig.subplots()
        ax.plot(logs.time, signal * scale, label=axis)
        ax.axhline(size * scale, color="k", ls="--", lw=0.8, label="target")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"{axis} step [{unit}]")
        ax.set_title(f"{axis} step: overshoot {overshoot:.1f} %, {end} {final:.2g} {unit}")
        ax.grid(True, alpha=0.3)
        ax.legend()
        save_figure(fig, os.path.join(args.out, f"step_{axis}.png"))
        print(
            f"{axis:>3} step: overshoot {overshoot:5.2f} %, {end} {final:.3g} {unit}, "
            f"rotors {logs.rotor_speeds.min():.1f}-{logs.rotor_speeds.max():.1f} rad/s"
        )
        if axis == "x":
            fig = Figure(figsize=(7, 6), layout="constrained")
            axes = fig.subplots(3, 1, sharex=True)
            for k, name in enumerate(("roll", "pitch", "yaw")):
                axes[k].plot(logs.time, np.degrees(logs.state[3 + k]), label=name)
                axes[k].plot(
                    logs.time,
                    np.degrees(logs.attitude_reference[k]),
                    "--",
                    label=f"{name} reference",
                )
                axes[k].set_ylabel(f"{name} [deg]")
                axes[k].grid(True, alpha=0.3)
                axes[k].legend(loc="upper right")
            axes[-1].set_xlabel("time [s]")
            axes[0].set_title("attitude tracking during the 1 m x step")
            save_figure(fig, os.path.join(args.out, "attitude_tracking.png"))
    print(f"figures in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
