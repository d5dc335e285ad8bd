"""The same mission on the Euler and the quaternion plant, aerodynamics off and on.

Flies an airframe's own paper forest (quad_drake.airframes.missions; default the
Hummingbird, the library's airframe with every rotor-aerodynamics coefficient of
RotorPy's) with its tuned gains on the fused backend, in still air and in a 2 m/s
wind, for plant_model newton_euler and quaternion, aero.enabled false and true, and
prints the documented table: tracking error (max, RMS), clearance, integrator steps and
the wall time of the simulation (simulation and log sampling, one run, this machine).

    python examples/vehicle_models.py [--vehicle NAME] [--quick]
"""

import argparse
import dataclasses
import sys

from quad_drake.airframes import AIRFRAMES
from quad_drake.airframes.missions import mission_name
from quad_drake.disturbances.config import WindConfig
from quad_drake.mission import fly
from quad_drake.params import AeroConfig
from quad_drake.scenario import bundled_scenario_path, load_scenario

PLANTS = ("newton_euler", "quaternion")
WINDS = {"still air": WindConfig(), "wind 2 m/s": WindConfig(mean_velocity=[2.0, 0.0, 0.0])}


def rows(vehicle: str, *, quick: bool = False) -> list[dict]:
    """One row per (wind, plant, aero) of the vehicle's mission (figures in mm, m, s)."""
    base = load_scenario(bundled_scenario_path(mission_name(vehicle)))
    if quick:
        base = dataclasses.replace(base, hold_time=0.0)
    out = []
    for wind_name, wind in WINDS.items():
        for plant in PLANTS:
            for aero in (False, True):
                if aero and not base.vehicle.has_aero:
                    continue
                scenario = dataclasses.replace(
                    base, plant_model=plant, wind=wind, aero=AeroConfig(enabled=aero)
                )
                result = fly(scenario)
                m = result.metrics
                out.append(
                    {
                        "wind": wind_name,
                        "plant": plant,
                        "aero": "on" if aero else "off",
                        "max_mm": 1e3 * m["max_position_error_m"],
                        "rms_mm": 1e3 * m["rms_position_error_m"],
                        "clearance_m": m["min_clearance_m"],
                        "collision": m["collision"],
                        "steps": m["integrator_steps"],
                        "wall_s": result.stats["wall_time"],
                    }
                )
    return out


def table(data: list[dict]) -> str:
    lines = [
        "| air | plant | aero | max error [mm] | RMS error [mm] | min clearance [m] | "
        "steps | wall time [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in data:
        clearance = f"{r['clearance_m']:.3f}" + (" (collision)" if r["collision"] else "")
        lines.append(
            f"| {r['wind']} | {r['plant']} | {r['aero']} | {r['max_mm']:.3f} | "
            f"{r['rms_mm']:.4f} | {clearance} | {r['steps']} | {r['wall_s']:.2f} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", default="hummingbird", choices=AIRFRAMES)
    parser.add_argument("--quick", action="store_true", help="no hover after the trajectory")
    args = parser.parse_args(argv)
    print(
        f"{args.vehicle}: {mission_name(args.vehicle)}, fused backend"
        + (" (quick: no final hover; not the documented table)" if args.quick else "")
    )
    print(table(rows(args.vehicle, quick=args.quick)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
