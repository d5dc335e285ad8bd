"""The airframe library (quad_drake/airframes): the files, their loading and selection.

Each file must give every QuadrotorParams field (none silently inherited from OS4)
with a citation beside it or in the comment block above it; a scenario names one
with ``vehicle: NAME`` or ``vehicle: {airframe: NAME, ...overrides}``; ``--vehicle``
selects one on fly, tune and linearize.
"""

import dataclasses
import json
import re

import numpy as np
import pytest
import yaml
from cli_helpers import forbid_long_work
from pydrake.common.yaml import yaml_dump_typed
from scenario_texts import ONE_TRUNK

from quad_drake.airframes import (
    AIRFRAME_DIR,
    AIRFRAMES,
    airframe_name,
    airframe_path,
    load_airframe,
)
from quad_drake.cli import main as cli_main
from quad_drake.config import ConfigError, load_config
from quad_drake.params import AeroCoefficients, QuadrotorParams
from quad_drake.scenario import Scenario, load_scenario

LIBRARY = ("crazyflie", "hummingbird", "os4", "px4_sih_quadx")
NAMES_LISTED = r"airframes: crazyflie, hummingbird, os4, px4_sih_quadx"


def test_the_library_holds_the_four_airframes():
    assert AIRFRAMES == LIBRARY
    assert sorted(p.name for p in AIRFRAME_DIR.glob("*.yaml")) == [f"{n}.yaml" for n in LIBRARY]


@pytest.mark.parametrize("name", LIBRARY)
def test_every_file_gives_every_field(name):
    """No field falls back to OS4's default: the file lists all of them, aero included."""
    raw = yaml.safe_load(airframe_path(name).read_text())
    assert set(raw) == {f.name for f in dataclasses.fields(QuadrotorParams)}
    assert set(raw["aero"]) == {f.name for f in dataclasses.fields(AeroCoefficients)}


@pytest.mark.parametrize("name", LIBRARY)
def test_every_number_has_its_source_beside_or_above_it(name):
    """A field line carries a comment, or follows a comment block (a multi-line citation)."""
    lines = airframe_path(name).read_text().splitlines()
    for i, line in enumerate(lines):
        field = re.match(r"\s*(\w+):\s*(\S.*)?$", line.split("#")[0])
        if not field or field.group(2) is None:  # a comment, or a block such as aero:
            continue
        above = lines[i - 1].strip() if i else ""
        assert "#" in line or above.startswith("#"), f"{name}.yaml line {i + 1}: {line!r}"


@pytest.mark.parametrize("name", LIBRARY)
def test_every_airframe_is_valid_and_can_hover(name):
    p = QuadrotorParams.airframe(name)
    assert p.validate() is p
    assert p.min_rotor_speed < p.hover_rotor_speed() < p.max_rotor_speed
    assert p.max_thrust() > 1.5 * p.mass * p.gravity
    # Adjacent discs (90 deg apart at arm_length) do not overlap.
    assert 2 * p.propeller_radius < np.sqrt(2) * p.arm_length


def test_os4_is_the_default_vehicle():
    assert QuadrotorParams.airframe("os4") == QuadrotorParams()
    assert airframe_name(QuadrotorParams()) == "os4"
    assert airframe_name(QuadrotorParams().replace(mass=0.6)) is None
    for name in LIBRARY:
        assert airframe_name(load_airframe(name)) == name


def test_the_numbers_are_the_cited_files():
    """Spot checks against the peers' files, read here (RotorPy 3.0.0 is installed)."""
    from rotorpy.vehicles.crazyflie_params import quad_params as cf
    from rotorpy.vehicles.hummingbird_params import quad_params as hb
    from rotorpy.vehicles.px4_sihsim_quadx_params import quad_params as px4

    pairs = (
        ("k_eta", "Kf"),
        ("k_m", "Km"),
        ("tau_m", "motor_time_constant"),
        ("mass", "mass"),
        ("rotor_speed_max", "max_rotor_speed"),
        ("rotor_speed_min", "min_rotor_speed"),
    )
    aero = (
        ("c_Dx", "drag_x"),
        ("c_Dy", "drag_y"),
        ("c_Dz", "drag_z"),
        ("k_d", "rotor_drag_inplane"),
        ("k_z", "rotor_drag_axial"),
        ("k_h", "translational_lift"),
        ("k_flap", "flapping"),
    )
    for name, peer in (("crazyflie", cf), ("hummingbird", hb), ("px4_sih_quadx", px4)):
        p = QuadrotorParams.airframe(name)
        for theirs, ours in pairs:
            assert getattr(p, ours) == peer[theirs], (name, ours)
        for theirs, ours in aero:
            assert getattr(p.aero, ours) == peer[theirs], (name, ours)
        radii = [np.linalg.norm(r) for r in peer["rotor_pos"].values()]
        np.testing.assert_allclose(radii, p.arm_length, rtol=1e-10, err_msg=name)
    for name, peer in (("hummingbird", hb), ("px4_sih_quadx", px4)):  # inertia as RotorPy's
        p = QuadrotorParams.airframe(name)
        assert (p.Ixx, p.Iyy, p.Izz) == (peer["Ixx"], peer["Iyy"], peer["Izz"])
    # RotorPy's Crazyflie inertia breaks the triangle inequality; the file says why it
    # carries Forster's instead.
    assert cf["Izz"] > cf["Ixx"] + cf["Iyy"]
    with pytest.raises(ConfigError, match="triangle inequality"):
        QuadrotorParams.airframe("crazyflie").replace(Ixx=cf["Ixx"], Iyy=cf["Iyy"], Izz=cf["Izz"])


# ---- the API ------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", ["foo", "OS4", "os4.yaml", "../airframes/os4", "", None, 3])
def test_an_unknown_airframe_lists_the_names(bad):
    for load in (QuadrotorParams.airframe, load_airframe, airframe_path):
        with pytest.raises(
            ConfigError,
            match=rf"unknown airframe {re.escape(repr(bad))} "
            rf"\({NAMES_LISTED}\)",
        ):
            load(bad)


def test_each_load_is_a_new_object():
    first = QuadrotorParams.airframe("crazyflie")
    first.mass = 99.0
    first.rotor_angles[0] = 0.0
    again = QuadrotorParams.airframe("crazyflie")
    assert again.mass == 0.03 and again.rotor_angles[0] == -45.0


def test_a_params_file_may_start_from_an_airframe(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("airframe: hummingbird\nmass: 0.6\naero: {drag_x: 0.02}\n")
    p = QuadrotorParams.from_yaml(path)
    expected = QuadrotorParams.airframe("hummingbird")
    expected.mass, expected.aero.drag_x = 0.6, 0.02
    assert p == expected
    path.write_text("airframe: nope\n")
    with pytest.raises(
        ConfigError,
        match=rf"{re.escape(str(path))}: field 'airframe': "
        rf"unknown airframe 'nope'",
    ):
        QuadrotorParams.from_yaml(path)


# ---- scenarios ----------------------------------------------------------------------------


def _scenario(tmp_path, vehicle: str):
    path = tmp_path / "s.yaml"
    path.write_text(ONE_TRUNK + vehicle)
    return path


@pytest.mark.parametrize("name", LIBRARY)
def test_a_scenario_names_its_airframe(tmp_path, name):
    s = load_scenario(_scenario(tmp_path, f"vehicle: {name}\n"))
    assert s.vehicle == QuadrotorParams.airframe(name)


def test_a_scenario_overrides_fields_of_its_airframe(tmp_path):
    s = load_scenario(
        _scenario(
            tmp_path,
            "vehicle:\n  airframe: crazyflie\n  mass: 0.031\n"
            "  aero: {drag_z: 0.001}\n  rotor_spins: [1, -1, 1, -1]\n",
        )
    )
    expected = QuadrotorParams.airframe("crazyflie")
    expected.mass, expected.aero.drag_z = 0.031, 0.001
    expected.rotor_spins = [1, -1, 1, -1]
    assert s.vehicle == expected  # the other aero coefficients stay the airframe's
    # The flow style, and the rest of the file is read as usual.
    s = load_scenario(
        _scenario(tmp_path, "vehicle: {airframe: px4_sih_quadx, Jr: 1.0e-5}\nhold_time: 2.5\n")
    )
    assert s.vehicle == QuadrotorParams.airframe("px4_sih_quadx").replace(Jr=1e-5)
    assert s.hold_time == 2.5 and s.world.trees[0].radius == 0.3


def test_a_named_airframe_dumps_and_loads_back(tmp_path):
    s = load_scenario(_scenario(tmp_path, "vehicle: {airframe: hummingbird, mass: 0.55}\n"))
    again = load_config(Scenario, data=yaml_dump_typed(s))
    assert again.vehicle == s.vehicle and again.vehicle.mass == 0.55


@pytest.mark.parametrize(
    "vehicle, message",
    [
        (
            "vehicle: crazyfly\n",
            rf"field 'vehicle': unknown airframe 'crazyfly' \({NAMES_LISTED}\)",
        ),
        (
            "vehicle: {airframe: foo, mass: 1}\n",
            rf"field 'vehicle.airframe': unknown airframe 'foo' \({NAMES_LISTED}\)",
        ),
        ("vehicle: {airframe: 2}\n", r"field 'vehicle.airframe': expected an airframe name"),
        ("vehicle: {airframe: [os4]}\n", r"field 'vehicle.airframe': expected an airframe name"),
        (
            "vehicle: {airframe: crazyflie, mas: 0.03}\n",
            r"unknown field 'vehicle.mas' \(valid fields here: airframe \(a name\), Ixx",
        ),
        (
            "vehicle: {airframe: crazyflie, mass: heavy}\n",
            r"field 'vehicle.mass': expected a number, got 'heavy'",
        ),
        ("vehicle: {airframe: crazyflie, aero: {drag: 1}}\n", r"unknown field 'vehicle.aero.drag'"),
        ("vehicle: [crazyflie]\n", r"field 'vehicle': expected an airframe name or a mapping"),
        (
            "vehicle: {airframe: crazyflie, mass: -1}\n",
            r"vehicle: QuadrotorParams.mass = -1(\.0)?: must be > 0",
        ),
        (
            "vehicle: {airframe: crazyflie, rotor_angles: [0, 90, 180, 200]}\n",
            r"vehicle: QuadrotorParams.rotor_angles = ",
        ),
    ],
)
def test_a_bad_airframe_in_a_scenario_names_the_file_and_field(tmp_path, vehicle, message):
    path = _scenario(tmp_path, vehicle)
    with pytest.raises(ConfigError, match=rf"^{re.escape(str(path))}: {message}"):
        load_scenario(path)


# ---- the command line ---------------------------------------------------------------------


def test_fly_vehicle_replaces_the_scenarios_vehicle(tmp_path, monkeypatch, capsys):
    """fly --vehicle NAME flies that airframe (the flight itself is stubbed out here)."""
    import quad_drake.mission as mission

    flown = []

    def fly(scenario, **kwargs):
        flown.append(scenario)
        raise ValueError("stub: not flown")

    monkeypatch.setattr(mission, "fly", fly)
    path = _scenario(tmp_path, "vehicle: {mass: 0.6}\n")
    assert (
        cli_main(
            [
                "fly",
                str(path),
                "--vehicle",
                "hummingbird",
                "--no-replay",
                "--out",
                str(tmp_path / "out"),
            ]
        )
        == 2
    )
    assert flown[0].vehicle == QuadrotorParams.airframe("hummingbird")
    assert "stub: not flown" in capsys.readouterr().err


def test_fly_vehicle_flies_the_airframe(tmp_path):
    path = _scenario(tmp_path, "hold_time: 0.5\n")
    out = tmp_path / "out"
    assert (
        cli_main(["fly", str(path), "--vehicle", "crazyflie", "--no-replay", "--out", str(out)])
        == 0
    )
    flight = np.load(out / "flight.npz")
    speeds = flight["rotor_speeds"]
    hover = QuadrotorParams.airframe("crazyflie").hover_rotor_speed()
    assert abs(np.median(speeds) - hover) < 0.1 * hover  # the Crazyflie's rotors, not OS4's
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["max_position_error_m"] < 0.01


@pytest.mark.parametrize("command", [["fly"], ["tune"], ["linearize"]])
def test_an_unknown_vehicle_option_lists_the_airframes(command, monkeypatch, capsys):
    forbid_long_work(monkeypatch)
    with pytest.raises(SystemExit) as stop:
        cli_main([*command, "--vehicle", "nope"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "--vehicle: invalid choice: 'nope'" in err
    assert all(f"'{name}'" in err for name in LIBRARY), err


def test_fly_vehicle_that_cannot_fly_the_scenario_names_the_option(tmp_path, monkeypatch, capsys):
    """A reference acceleration the scenario's Crazyflie (thrust-to-weight 1.95) flies but
    OS4 (1.63) cannot: refused before any work, naming --vehicle and the scenario."""
    forbid_long_work(monkeypatch)
    path = _scenario(
        tmp_path,
        "vehicle: crazyflie\ncontroller: {tilt_limit_deg: 60}\n"
        "trajectory: {max_acceleration: 7.0}\n",
    )
    load_scenario(path)
    assert (
        cli_main(
            ["fly", str(path), "--vehicle", "os4", "--out", str(tmp_path / "o"), "--no-replay"]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert f"--vehicle os4 (with {path}): trajectory.max_acceleration = 7.0" in err, err


def test_tune_vehicle_reaches_the_tuning_config(tmp_path, monkeypatch, capsys):
    import quad_drake.tuning.optimize as optimize

    seen = []

    def tune_gains(config, **kwargs):
        seen.append(config)
        raise KeyboardInterrupt

    monkeypatch.setattr(optimize, "tune_gains", tune_gains)
    assert (
        cli_main(["tune", "--vehicle", "px4_sih_quadx", "--out", str(tmp_path / "g.yaml")]) == 130
    )
    assert seen[0].vehicle == "px4_sih_quadx"
    assert "tuning" in capsys.readouterr().out


def test_tuning_flights_fly_the_configured_airframe():
    from quad_drake.tuning.config import TuningConfig
    from quad_drake.tuning.cost import make_flights

    config = TuningConfig(vehicle="crazyflie").validate()
    assert make_flights(config).scenario.vehicle == QuadrotorParams.airframe("crazyflie")
    assert make_flights(TuningConfig()).scenario.vehicle == QuadrotorParams()
    with pytest.raises(
        ConfigError,
        match=rf"TuningConfig.vehicle = 'nope': unknown airframe "
        rf"\({NAMES_LISTED}\)",
    ):
        TuningConfig(vehicle="nope").validate()


def test_linearize_vehicle_is_that_airframe(capsys):
    assert cli_main(["linearize", "--vehicle", "px4_sih_quadx", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["hover_rotor_speed_rad_s"] == pytest.approx(
        QuadrotorParams.airframe("px4_sih_quadx").hover_rotor_speed(), rel=1e-12
    )


def test_linearize_refuses_params_and_vehicle_together(tmp_path, capsys):
    path = tmp_path / "p.yaml"
    path.write_text("mass: 0.6\n")
    assert cli_main(["linearize", "--params", str(path), "--vehicle", "os4"]) == 2
    assert "--vehicle os4 both give the vehicle" in capsys.readouterr().err


# ---- the user guide's airframes page -------------------------------------------------------


def test_the_airframes_page_shows_the_generated_section():
    """The page's table and diagrams are readme_section()'s output, from the YAML files
    (regenerate: python -m quad_drake.airframes.readme --write docs/guide/airframes.md)."""
    from pathlib import Path

    from quad_drake.airframes.readme import BEGIN, END, readme_section

    page = Path(__file__).resolve().parent.parent / "docs" / "guide" / "airframes.md"
    text = page.read_text(encoding="utf-8")
    assert text[text.index(BEGIN) + len(BEGIN) : text.index(END)] == f"\n{readme_section()}\n"


@pytest.mark.parametrize("name", LIBRARY)
def test_each_diagram_puts_each_rotor_where_its_file_does(name):
    """Read back from the drawing: rotor i's label lies in the direction of its azimuth from
    the body (front up, +y_B left, a character twice as tall as wide) and shows its spin."""
    import math

    from quad_drake.airframes.readme import frame_diagram

    p = QuadrotorParams.airframe(name)
    lines = frame_diagram(p, name).splitlines()
    row_b = next(r for r, line in enumerate(lines) if "[B]" in line)
    col_b = lines[row_b].index("[B]") + 1
    for i, (angle, spin) in enumerate(zip(p.rotor_angles, p.rotor_spins), start=1):
        arrow = "↻" if spin > 0 else "↺"
        [(row, col)] = [
            (r, line.index(f"{i}{arrow}"))
            for r, line in enumerate(lines[:-1])
            if f"{i}{arrow}" in line
        ]
        x_page, y_page = row_b - row, (col_b - col) / 2.0  # up: +x_B, left: +y_B
        drawn = math.degrees(math.atan2(y_page, x_page))
        error = (drawn - angle + 180.0) % 360.0 - 180.0
        assert abs(error) < 15.0, f"{name} rotor {i}: drawn at {drawn:.0f} deg, not {angle}"
    assert lines[-1].startswith("1 ")  # the legend: every rotor's place and spin in words
