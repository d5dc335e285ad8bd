"""QuadrotorParams: defaults, validation and YAML loading."""

import math

import numpy as np
import pytest

from quad_drake import ConfigError, QuadrotorParams


def test_os4_defaults_and_derived_values():
    p = QuadrotorParams()
    assert (p.mass, p.arm_length, p.Ixx, p.Iyy, p.Izz) == (
        0.53,
        0.232,
        6.228e-3,
        6.228e-3,
        1.121e-2,
    )
    assert (p.Jr, p.Kf, p.Km, p.min_rotor_speed, p.max_rotor_speed) == (
        6.01e-5,
        3.13e-5,
        7.5e-7,
        0.0,
        260.0,
    )
    assert p.gravity == 9.806
    assert p.hover_rotor_speed() == pytest.approx(math.sqrt(0.53 * 9.806 / (4 * 3.13e-5)))
    assert p.max_thrust() == pytest.approx(8.4635, abs=1e-4)  # equations.md §3
    assert p.vehicle_radius == pytest.approx(p.arm_length + p.propeller_radius)


def test_mixing_matrix_and_inverse():
    p = QuadrotorParams()
    M = p.mixing_matrix()
    np.testing.assert_allclose(p.inverse_mixing_matrix() @ M, np.eye(4), atol=1e-12)
    w = np.array([200.0, 210.0, 190.0, 205.0])
    U = M @ w**2
    b, d = p.Kf, p.Km
    np.testing.assert_allclose(
        U,
        [
            b * np.sum(w**2),
            b * (w[3] ** 2 - w[1] ** 2),
            b * (w[2] ** 2 - w[0] ** 2),
            d * (w[0] ** 2 - w[1] ** 2 + w[2] ** 2 - w[3] ** 2),
        ],
        rtol=1e-12,
    )


@pytest.mark.parametrize(
    "field,value,match",
    [
        ("mass", 0.0, "mass = 0.0"),
        ("mass", -1.0, "mass = -1.0"),
        ("Ixx", -1e-3, "Ixx"),
        ("Izz", 1.0, "Izz = 1.0 breaks the triangle inequality"),
        ("Kf", float("nan"), "Kf = nan"),
        ("Jr", -1e-5, "Jr = -1e-05"),
        ("min_rotor_speed", 300.0, "min_rotor_speed = 300.0 must be < max_rotor_speed"),
        ("max_rotor_speed", 150.0, "cannot carry the weight"),
        ("min_rotor_speed", 210.0, "min_rotor_speed = 210.0 rad/s cannot hover"),
        ("gravity", float("inf"), "gravity"),
    ],
)
def test_validate_rejects_non_physical(field, value, match):
    with pytest.raises(ConfigError, match=match):
        QuadrotorParams(**{field: value}).validate()
    assert issubclass(ConfigError, ValueError)


def test_yaml_round_trip(tmp_path):
    f = tmp_path / "v.yaml"
    f.write_text("mass: 0.65\nIxx: 7.5e-3\nIyy: 7.5e-3\nIzz: 1.3e-2\n")
    p = QuadrotorParams.from_yaml(f)
    assert (p.mass, p.Ixx, p.Izz, p.arm_length) == (0.65, 7.5e-3, 1.3e-2, 0.232)


@pytest.mark.parametrize(
    "text,match",
    [
        ("masss: 0.6\n", "unknown field 'masss'"),
        ("mass: heavy\n", "field 'mass': expected a number, got 'heavy'"),
        ("mass: -0.6\n", "mass = -0.6"),
        ("mass: [1, 2\n", "malformed YAML"),
    ],
)
def test_yaml_errors_name_file_and_field(tmp_path, text, match):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=match) as info:
        QuadrotorParams.from_yaml(f)
    assert "bad.yaml" in str(info.value)


def test_missing_file():
    with pytest.raises(FileNotFoundError, match="nope.yaml"):
        QuadrotorParams.from_yaml("nope.yaml")
