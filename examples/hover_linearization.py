"""Linearize the plant and the closed loop at hover with Drake's Linearize (AutoDiffXd).

Prints the open-loop A and B, the controllability rank, and the closed-loop
eigenvalues with damping ratios and time constants, labelled by channel.

    python examples/hover_linearization.py [--model newton_euler|paper]
"""

import argparse
import sys

import numpy as np

from quad_drake import BacksteppingGains, QuadrotorParams
from quad_drake.analysis import (
    closed_loop_report,
    format_matrix,
    format_open_loop_spectrum,
    linearize_plant_at_hover,
)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="newton_euler", choices=("newton_euler", "paper"))
    args = parser.parse_args(argv)
    params = QuadrotorParams()

    lin = linearize_plant_at_hover(params, model=args.model)
    print(f"open loop at hover, rotor speeds {lin.u0[0]:.3f} rad/s")
    print(format_matrix(lin.B, lin.state_names, lin.input_names))
    print(f"controllability rank {lin.controllability_rank()} of {lin.A.shape[0]}")
    print(format_open_loop_spectrum(lin))
    # The nonzero couplings of A: gravity tilts the thrust (xdd = +g pitch, ydd = -g roll).
    rows, cols = np.nonzero(lin.A[6:8, 3:5])
    for r, c in zip(rows, cols):
        print(f"A[{lin.state_names[6 + r]}, {lin.state_names[3 + c]}] = {lin.A[6 + r, 3 + c]:+.4f}")
    print()
    for gains in (BacksteppingGains(), BacksteppingGains(paper_faithful=True)):
        print(closed_loop_report(params=params, gains=gains, model=args.model))
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
