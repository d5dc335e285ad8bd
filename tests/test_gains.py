"""BacksteppingGains: validation messages, switches, channel lookup, tilt limit.

Expected messages are written out in full here (owner, field, value and the rule),
so a check that names the wrong field, accepts a boundary value it must reject or
rejects one it must accept fails.
"""

import math
import re

import pytest

from quad_drake.config import ConfigError
from quad_drake.controller.gains import BacksteppingGains


def assert_rejected(message: str, **kw):
    """validate() raises ConfigError whose message is exactly ``message``."""
    with pytest.raises(ConfigError) as info:
        BacksteppingGains(**kw).validate()
    assert str(info.value) == message, f"got {str(info.value)!r}, want {message!r}"


@pytest.mark.parametrize("i", range(1, 13))
def test_every_c_gain_must_be_positive(i):
    assert_rejected(f"BacksteppingGains.c{i} = 0.0: must be > 0", **{f"c{i}": 0.0})
    assert_rejected(f"BacksteppingGains.c{i} = inf: must be a finite number", **{f"c{i}": math.inf})
    # The smallest positive gain is valid.
    g = BacksteppingGains(**{f"c{i}": 1e-300})
    assert g.validate() is g


@pytest.mark.parametrize("i", range(1, 7))
def test_every_integral_gain_must_be_nonnegative(i):
    assert_rejected(f"BacksteppingGains.lambda{i} = -1e-12: must be >= 0", **{f"lambda{i}": -1e-12})
    assert_rejected(
        f"BacksteppingGains.lambda{i} = nan: must be a finite number", **{f"lambda{i}": math.nan}
    )
    # lambda = 0 switches the integral action off and is valid.
    BacksteppingGains(**{f"lambda{i}": 0.0}).validate()


@pytest.mark.parametrize(
    "field", ["filter_bandwidth", "filter_damping", "tilt_limit_deg", "min_vertical_acceleration"]
)
def test_positive_settings_reject_zero_and_accept_tiny_values(field):
    assert_rejected(f"BacksteppingGains.{field} = 0.0: must be > 0", **{field: 0.0})
    assert_rejected(f"BacksteppingGains.{field} = -3.0: must be > 0", **{field: -3.0})
    BacksteppingGains(**{field: 1e-9}).validate()


def test_tilt_limit_must_be_below_ninety_degrees():
    assert_rejected("BacksteppingGains.tilt_limit_deg = 90.0: must be < 90", tilt_limit_deg=90.0)
    assert_rejected("BacksteppingGains.tilt_limit_deg = 120: must be < 90", tilt_limit_deg=120)
    BacksteppingGains(tilt_limit_deg=89.999).validate()


@pytest.mark.parametrize(
    "field, valid",
    [
        ("attitude_derivatives", "zero, filter, flatness"),
        ("mixer", "desaturating, clip"),
        ("heading", "measured, reference"),
    ],
)
def test_mode_strings_list_the_valid_values(field, valid):
    assert_rejected(
        f"BacksteppingGains.{field} = 'magic': valid values are {valid}", **{field: "magic"}
    )
    for value in valid.split(", "):
        BacksteppingGains(**{field: value}).validate()


@pytest.mark.parametrize("field", ["paper_faithful", "gyro_compensation", "anti_windup"])
def test_switches_must_be_booleans(field):
    assert_rejected(f"BacksteppingGains.{field} = 1: must be true or false", **{field: 1})
    for value in (True, False):
        BacksteppingGains(**{field: value}).validate()


def test_the_first_bad_field_is_named():
    # c gains are checked before the integral gains, those before the modes.
    assert_rejected("BacksteppingGains.c2 = -1.0: must be > 0", c2=-1.0, lambda1=-1.0)
    assert_rejected("BacksteppingGains.lambda6 = -1.0: must be >= 0", lambda6=-1.0, mixer="x")


def test_paper_faithful_overrides_the_switches():
    modern = BacksteppingGains(
        attitude_derivatives="filter", mixer="desaturating", heading="measured"
    )
    assert (
        modern.effective_attitude_derivatives,
        modern.effective_mixer,
        modern.effective_heading,
    ) == ("filter", "desaturating", "measured")
    paper = BacksteppingGains(
        paper_faithful=True,
        attitude_derivatives="flatness",
        mixer="desaturating",
        heading="measured",
    )
    assert (
        paper.effective_attitude_derivatives,
        paper.effective_mixer,
        paper.effective_heading,
    ) == ("zero", "clip", "reference")
    # Without paper_faithful, the other values pass through unchanged.
    other = BacksteppingGains(attitude_derivatives="zero", mixer="clip", heading="reference")
    assert (
        other.effective_attitude_derivatives,
        other.effective_mixer,
        other.effective_heading,
    ) == ("zero", "clip", "reference")


def test_tilt_limit_in_radians():
    assert BacksteppingGains(tilt_limit_deg=35.0).tilt_limit == pytest.approx(
        35.0 * math.pi / 180.0, rel=1e-15
    )
    assert BacksteppingGains(tilt_limit_deg=60.0).tilt_limit == pytest.approx(
        math.pi / 3.0, rel=1e-15
    )


def test_channel_returns_each_axis_own_gains():
    # c_i = i and lambda_j = 100 + j: every value identifies its field.
    g = BacksteppingGains(
        **{f"c{i}": float(i) for i in range(1, 13)},
        **{f"lambda{j}": 100.0 + j for j in range(1, 7)},
    )
    # Field comments: c1/c2 roll, c3/c4 pitch, c5/c6 yaw, c7/c8 z, c9/c10 x, c11/c12 y.
    expected = {
        "roll": (1.0, 2.0, 101.0),
        "pitch": (3.0, 4.0, 102.0),
        "yaw": (5.0, 6.0, 103.0),
        "z": (7.0, 8.0, 104.0),
        "x": (9.0, 10.0, 105.0),
        "y": (11.0, 12.0, 106.0),
    }
    for axis, want in expected.items():
        assert g.channel(axis) == want, f"{axis}: {g.channel(axis)} != {want}"
    with pytest.raises(KeyError):
        g.channel("w")


def test_from_yaml_names_the_file_and_keeps_defaults(tmp_path):
    f = tmp_path / "gains.yaml"
    f.write_text("c11: 7.5\nlambda3: 0.0\nmixer: clip\n")
    g = BacksteppingGains.from_yaml(f)
    assert (g.c11, g.lambda3, g.mixer) == (7.5, 0.0, "clip")
    assert (g.c12, g.lambda6, g.heading) == (4.0, 2.0, "measured")
    f.write_text("tilt_limit_deg: 90.0\n")
    with pytest.raises(
        ConfigError,
        match="^" + re.escape(f"{f}: BacksteppingGains.tilt_limit_deg = 90.0: must be < 90") + "$",
    ):
        BacksteppingGains.from_yaml(f)
