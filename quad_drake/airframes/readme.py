"""The airframes' table and frame diagrams, generated from the airframe files.

    python -m quad_drake.airframes.readme            # prints the section
    python -m quad_drake.airframes.readme --write docs/guide/airframes.md

``--write`` replaces the text between the page's ``<!-- airframes:begin -->`` and
``<!-- airframes:end -->`` markers; tests/test_airframes.py checks that the user guide's
airframes page holds exactly what this module generates, so the diagrams cannot drift
from the YAML.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from quad_drake.airframes import AIRFRAMES, load_airframe

__all__ = [
    "SOURCES",
    "frame_kind",
    "place",
    "frame_diagram",
    "airframes_table",
    "readme_section",
    "BEGIN",
    "END",
]

BEGIN, END = "<!-- airframes:begin -->", "<!-- airframes:end -->"

#: The short source of each airframe (its file cites every number in full).
SOURCES = {
    "os4": "OS4 simulator `glob.m`, manual V1.1 (Bouabdallah 2007)",
    "crazyflie": "RotorPy `crazyflie_params.py`; inertia Forster 2015 (CrazyS); Jr Crazyflow "
    "`cf2x_L250`; motor order Bitcraze firmware",
    "hummingbird": "RotorPy `hummingbird_params.py` (its X layout); Jr estimated",
    "px4_sih_quadx": "RotorPy `px4_sihsim_quadx_params.py` (PX4 `sih_params.c` defaults); "
    "motor order PX4 `quad_x.toml`",
}

_CLOCKWISE, _COUNTER = "↻", "↺"
_PLACES = {
    0: "front",
    45: "front-left",
    90: "left",
    135: "rear-left",
    180: "rear",
    225: "rear-right",
    270: "right",
    315: "front-right",
}


def frame_kind(params) -> str:
    """'"+"' when the rotors lie on the body axes, 'X' on the diagonals, else the turn."""
    turn = params.rotor_angles[0] % 90.0
    if abs(turn) < 1e-9 or abs(turn - 90.0) < 1e-9:
        return '"+"'
    if abs(turn - 45.0) < 1e-9:
        return "X"
    return f'"+" turned by {turn:g} deg'


def place(angle_deg: float) -> str:
    """Where a rotor at azimuth ``angle_deg`` sits: front, front-left, ..., or its angle."""
    a = angle_deg % 360.0
    for key, name in _PLACES.items():
        if abs(a - key) < 1e-9 or abs(a - key - 360.0) < 1e-9:
            return name
    return f"{angle_deg:g} deg"


def frame_diagram(params, title: str) -> str:
    """A top view of the frame (front up, +y_B to the left) with each rotor's number at its
    hub and its spin: ↻ clockwise seen from above (rotor_spins +1), ↺ counterclockwise."""
    # The arm on the page [characters]: a diagonal goes two columns per row (a character
    # is about twice as tall as it is wide), 8 columns and 4 rows.
    rx, ry = 8.0 * math.sqrt(2.0), 4.0 * math.sqrt(2.0)
    half_width, half_height = 14, 6  # the grid's half size [characters]
    width, height = 2 * half_width + 1, 2 * half_height + 1
    grid = [[" "] * width for _ in range(height)]
    cx, cy = half_width, half_height

    def put(col, row, text):
        for k, ch in enumerate(text):
            if 0 <= row < height and 0 <= col + k < width:
                grid[row][col + k] = ch

    hubs = []
    for i, (angle, spin) in enumerate(zip(params.rotor_angles, params.rotor_spins), start=1):
        a = math.radians(angle)
        # Page: right is -y_B, down is -x_B.
        dc, dr = -math.sin(a) * rx, -math.cos(a) * ry
        arm = (
            "-"
            if abs(dr) < 0.4 * abs(dc) / 2
            else "|"
            if abs(dc) / 2 < 0.4 * abs(dr)
            else ("/" if dc * dr < 0 else "\\")
        )
        straight = arm in "-|"
        steps = max(int(round(abs(dr))), int(round(abs(dc) / (1 if straight else 2))), 1)
        for k in range(1, steps):
            t = k / steps
            put(cx + int(round(t * dc)), cy + int(round(t * dr)), arm)
        hubs.append((cx + int(round(dc)), cy + int(round(dr)), i, spin))
    put(cx - 1, cy, "[B]")
    for col, row, i, spin in hubs:
        label = f"{i}{_CLOCKWISE if spin > 0 else _COUNTER}"
        put(col - (len(label) - 1 if col < cx else 0 if col > cx else 0), row, label)
    lines = ["".join(row).rstrip() for row in grid]
    while not lines[0]:
        lines.pop(0)
    while not lines[-1]:
        lines.pop()
    header = f"{title}: {frame_kind(params)}, arm {params.arm_length:.4g} m"
    front = " " * (cx - 5) + "front (+x_B)"
    legend = ", ".join(
        f"{i} {place(a)} {_CLOCKWISE if s > 0 else _COUNTER}"
        for i, (a, s) in enumerate(zip(params.rotor_angles, params.rotor_spins), start=1)
    )
    return "\n".join([header, front, *lines, legend])


def _g(x: float) -> str:
    return f"{x:.4g}"


def airframes_table() -> str:
    """The Markdown table of the library: the numbers each file gives, and its source."""
    rows = [
        "| airframe | frame | mass [kg] | arm [m] | Ixx, Iyy, Izz [kg m²] | Jr [kg m²] "
        "| Kf [N s²] | Km [N m s²] | rotor speed [rad/s]: limits, hover | motor lag [s] "
        "| source |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in AIRFRAMES:
        p = load_airframe(name)
        rows.append(
            f"| `{name}` | {frame_kind(p)} | {_g(p.mass)} | {_g(p.arm_length)} | "
            f"{_g(p.Ixx)}, {_g(p.Iyy)}, {_g(p.Izz)} | {_g(p.Jr)} | {_g(p.Kf)} | {_g(p.Km)} | "
            f"{_g(p.min_rotor_speed)}-{_g(p.max_rotor_speed)}, {p.hover_rotor_speed():.1f} | "
            f"{_g(p.motor_time_constant)} | {SOURCES[name]} |"
        )
    return "\n".join(rows)


def readme_section() -> str:
    """The text between the page's markers: the table, then one diagram per airframe."""
    diagrams = "\n\n".join(frame_diagram(load_airframe(name), name) for name in AIRFRAMES)
    return "\n".join(
        [
            "<!-- generated by `python -m quad_drake.airframes.readme --write docs/guide/airframes.md` "
            "from quad_drake/airframes/*.yaml; do not edit by hand -->",
            "",
            airframes_table(),
            "",
            "Seen from above, front up and +y_B to the left; each rotor's number sits at its "
            f"hub, in the airframe's own order, with its spin: {_CLOCKWISE} clockwise "
            f"(`rotor_spins` +1, a positive yaw reaction), {_COUNTER} counterclockwise (−1).",
            "",
            "```",
            diagrams,
            "```",
        ]
    )


def replace_section(text: str, section: str) -> str:
    """``text`` with the part between BEGIN and END replaced by ``section``."""
    start, stop = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[:start] + "\n" + section + "\n" + text[stop:]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m quad_drake.airframes.readme", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--write", metavar="PAGE", help="update this file's section")
    args = parser.parse_args(argv)
    section = readme_section()
    if args.write is None:
        print(section)
        return 0
    path = Path(args.write)
    text = path.read_text(encoding="utf-8")
    if BEGIN not in text or END not in text:
        print(f"{path}: has no {BEGIN} ... {END} markers", file=sys.stderr)
        return 2
    path.write_text(replace_section(text, section), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
