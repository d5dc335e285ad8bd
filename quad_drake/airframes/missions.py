"""Each airframe's paper forest: the bundled paper_forest scaled to the vehicle's size.

The paper's forest was laid out for OS4 (vehicle radius 0.382 m: the tree line's gaps
are narrower than the vehicle, the planner's grid is 0.2 m). A Crazyflie (0.066 m) in
the same forest flies in open space. Each airframe's mission is the same forest scaled
geometrically by s = (its vehicle radius) / (OS4's): every length of the world, start,
goal, grid resolution and safety margin times s. Speeds scale as sqrt(s) and
accelerations stay (Froude scaling: the same manoeuvres at the same g-loads, times
scaled by sqrt(s)), so the reference asks each airframe for the same tilts as OS4's.
The integrator's accuracy (relative, Drake's error control) scales by s too, for the
same precision relative to the vehicle: at OS4's 1e-4 RK3's error control stalls on the
Crazyflie's 1 m step at the rotor limits (steps of 3e-5 s), at 1e-5 it does not.
OS4's own mission is paper_forest itself.

The scenarios quad_drake/scenarios/paper_forest_NAME.yaml are this module's output;
``python -m quad_drake.airframes.missions --write`` regenerates them and a test checks
that the shipped files are what it writes. Each names its airframe (``vehicle:``) and
the gains tuned for it on that mission (``controller: tuned_NAME``, written by
``quad-drake tune --vehicle NAME``).
"""

from __future__ import annotations

import argparse
import math
import sys

from quad_drake.airframes import AIRFRAMES, load_airframe

__all__ = [
    "REFERENCE_AIRFRAME",
    "mission_scale",
    "mission_name",
    "tuned_gains_name",
    "scaled_mission_text",
    "SCALED_AIRFRAMES",
]

#: The airframe the paper's forest was laid out for.
REFERENCE_AIRFRAME = "os4"
#: The airframes with a scaled mission of their own (every other one).
SCALED_AIRFRAMES = tuple(a for a in AIRFRAMES if a != REFERENCE_AIRFRAME)
_DIGITS = 6  # significant digits of the scaled numbers


def mission_scale(name: str) -> float:
    """s: airframe ``name``'s vehicle radius over OS4's (arm + propeller radius) [-]."""
    return load_airframe(name).vehicle_radius / load_airframe(REFERENCE_AIRFRAME).vehicle_radius


def mission_name(name: str) -> str:
    """The bundled scenario of airframe ``name``'s paper forest."""
    return "paper_forest" if name == REFERENCE_AIRFRAME else f"paper_forest_{name}"


def tuned_gains_name(name: str) -> str:
    """The shipped gain set tuned for airframe ``name`` (quad_drake/gains/NAME.yaml)."""
    return "tuned" if name == REFERENCE_AIRFRAME else f"tuned_{name}"


def _number(x: float) -> str:
    value = float(f"{x:.{_DIGITS}g}")
    return repr(int(value)) + ".0" if value == int(value) and abs(value) < 1e15 else repr(value)


def _vector(values, s: float) -> str:
    return "[" + ", ".join(_number(v * s) for v in values) + "]"


def scaled_mission_text(name: str) -> str:
    """The YAML text of airframe ``name``'s mission (module docstring)."""
    from quad_drake.scenario import bundled_scenario_path, load_scenario

    if name not in SCALED_AIRFRAMES:
        raise ValueError(
            f"airframe {name!r}: no scaled mission (scaled airframes: "
            f"{', '.join(SCALED_AIRFRAMES)})"
        )
    base = load_scenario(bundled_scenario_path("paper_forest"))
    s = mission_scale(name)
    root = math.sqrt(s)
    radius = load_airframe(name).vehicle_radius
    w = base.world
    lines = [
        f"# The paper's forest (paper_forest.yaml) scaled to the {name} airframe: every length",
        f"# times s = {_number(s)} (its vehicle radius {_number(radius)} m over OS4's "
        f"0.382 m), speeds and",
        f"# times times sqrt(s) = {_number(root)}, accelerations as OS4's (Froude scaling,",
        "# quad_drake.airframes.missions).",
        "# Generated: python -m quad_drake.airframes.missions --write (do not edit by hand).",
        "world:",
        "  bounds:",
        f"    min: {_vector(w.bounds.min, s)}  # m",
        f"    max: {_vector(w.bounds.max, s)}  # m",
        "  trees:",
    ]
    for k, t in enumerate(w.trees):
        lines.append(
            f"    - {{x: {_number(t.x * s)}, y: {_number(t.y * s)}, "
            f"radius: {_number(t.radius * s)}, height: {_number(t.height * s)}}}"
            f"  # trees[{k}]"
        )
    lines.append("  boxes:")
    for k, b in enumerate(w.boxes):
        lines.append(
            f"    - {{center: {_vector(b.center, s)}, size: {_vector(b.size, s)}}}  # boxes[{k}]"
        )
    p, traj = base.planner, base.trajectory
    lines += [
        f"start: {_vector(base.start, s)}  # m",
        f"goal: {_vector(base.goal, s)}  # m",
        f"yaw: {_number(base.yaw)}  # rad",
        "planner:",
        f"  resolution: {_number(p.resolution * s)}  # m (the same grid as OS4's)",
        f"  connectivity: {p.connectivity}",
        f"  safety_margin: {_number(p.safety_margin * s)}  # m, beyond the vehicle radius",
        "trajectory:",
        f"  average_speed: {_number(traj.average_speed * root)}  # m/s",
        f"  max_acceleration: {_number(traj.max_acceleration)}  # m/s^2, as OS4's",
        f"  speed_reduction: {_number(traj.speed_reduction)}",
        f"hold_time: {_number(base.hold_time * root)}  # s",
        "simulator:",
        f"  integration_scheme: {base.simulator.integration_scheme}",
        f"  accuracy: {_number(base.simulator.accuracy * s)}  # OS4's times s",
        f"  max_step_size: {_number(base.simulator.max_step_size)}  # s",
        f"vehicle: {name}  # quad_drake/airframes/{name}.yaml",
        f"controller: {tuned_gains_name(name)}  # quad-drake tune --vehicle {name}",
    ]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    """--write: (re)writes every scaled mission; --check: exit 1 if a shipped one differs."""
    from quad_drake.atomic import write_text_atomic
    from quad_drake.scenario import bundled_scenario_path

    parser = argparse.ArgumentParser(
        prog="python -m quad_drake.airframes.missions", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--write", action="store_true", help="write the scenario files")
    args = parser.parse_args(argv)
    stale = []
    for name in SCALED_AIRFRAMES:
        path = bundled_scenario_path("paper_forest").with_name(f"{mission_name(name)}.yaml")
        text = scaled_mission_text(name)
        if args.write:
            write_text_atomic(path, text)
            print(f"wrote {path}")
        elif not path.is_file() or path.read_text() != text:
            stale.append(str(path))
    for stale_path in stale:
        print(f"{stale_path}: differs from what the generator writes", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
