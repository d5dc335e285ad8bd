"""Configs built in code get the loader's type checks: every field of a Scenario set to a
value of the wrong type is a ConfigError naming that field, never a TypeError from deep
inside a check (the YAML loader's schema walk, quad_drake.config, applied to instances)."""

import dataclasses

import pytest

from quad_drake.config import ConfigError
from quad_drake.params import QuadrotorParams
from quad_drake.scenario import Scenario


def _leaves(obj, prefix=""):
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            yield from _leaves(value, f"{prefix}{f.name}.")
        else:
            yield f"{prefix}{f.name}", value


def _set(obj, path, value):
    *parents, last = path.split(".")
    for name in parents:
        obj = getattr(obj, name)
    setattr(obj, last, value)


WRONG = ([1.0, 2.0], 1.5, "x", None, True)
CASES = [
    (path, wrong)
    for path, value in _leaves(Scenario())
    for wrong in WRONG
    if type(wrong) is not type(value)
    and not (
        isinstance(value, (int, float)) and not isinstance(value, bool) and type(wrong) is float
    )
]


@pytest.mark.parametrize("path,wrong", CASES, ids=[f"{p}={w!r}" for p, w in CASES])
def test_a_wrong_type_anywhere_is_a_config_error_naming_the_field(path, wrong):
    scenario = Scenario()
    default = dict(_leaves(Scenario()))[path]
    _set(scenario, path, wrong)
    # Acceptable: None or a number where the field is an optional number (default None).
    if default is None and (wrong is None or type(wrong) is float):
        scenario.validate()
        return
    with pytest.raises(ConfigError) as e:
        scenario.validate()
    assert path.split(".")[-1] in str(e.value), str(e.value)


def test_vehicle_built_in_code_is_type_checked():
    with pytest.raises(ConfigError, match=r"rotor_angles.*expected a list"):
        QuadrotorParams(rotor_angles=45.0).validate()
    with pytest.raises(ConfigError, match=r"mass.*expected a number"):
        QuadrotorParams(mass="0.5").validate()
