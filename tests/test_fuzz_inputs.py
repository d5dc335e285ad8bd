"""The input fuzzer (tests/fuzz_inputs.py) in CI: every file mutation and every option,
then a bounded hypothesis run over the whole mutation space.

The oracle is fuzz_inputs.judge's: a one-line error (exit 2) naming the file as
given and the field or the option, before any long work; or a valid run that
got exactly what was asked. The long run (20 000 cases) is in docs/testing.md.
"""

import logging
import tempfile
from pathlib import Path

import fuzz_inputs as fz
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

logging.getLogger("drake").setLevel(logging.WARNING)

SEEDS = fz.seeds()


def _run(case: fz.Case) -> fz.Result:
    with tempfile.TemporaryDirectory() as tmp:
        try:
            return fz.run_case(case, Path(tmp))
        finally:
            fz._remove(Path(tmp))


def _assert_no_finding(case: fz.Case, result: fz.Result) -> None:
    assert result.outcome in ("error", "valid"), f"[{result.outcome}] {case.label}: {result.detail}"


@pytest.mark.parametrize("kind", fz.FILE_MUTATIONS)
@pytest.mark.parametrize("seed", SEEDS, ids=[s.name for s in SEEDS])
def test_every_broken_file_is_one_clear_error(seed, kind):
    from quad_drake.config import parse_yaml

    for command in seed.commands:
        case = fz._file_case(kind, seed, list(command), parse_yaml(seed.text))
        result = _run(case)
        _assert_no_finding(case, result)
        # None of these files is a scenario, campaign, gains or params file.
        assert result.outcome == "error", f"{case.label} was accepted: {result.detail}"
        assert fz.Path(seed.name + ".yaml").name in result.detail


def _options():
    for command, sub in sorted(fz._subcommands(fz._parser()).items()):
        for action in sub._actions:
            if action.option_strings and action.dest != "help":
                yield command, action


@pytest.mark.slow
@pytest.mark.parametrize(
    "command,action",
    list(_options()),
    ids=lambda v: v if isinstance(v, str) else v.option_strings[-1],
)
def test_every_option_value_is_applied_or_refused(command, action):
    flag = action.option_strings[-1]
    for value in fz.option_values(action):
        argv = list(fz.BASE_ARGV[command])
        if flag in argv:
            i = argv.index(flag)
            del argv[i : i + (1 if action.nargs == 0 else 2)]
        baseline = list(argv)
        argv += [flag] if value is None else [flag, value]
        case = fz.Case(f"{command} {flag} {value!r}", argv, option=flag, baseline=baseline)
        _assert_no_finding(case, _run(case))


def test_the_oracle_catches_a_silent_fallback_and_an_unclear_error():
    """The judge itself: a value that is not what the run got, an error without its field."""
    seed = next(s for s in SEEDS if s.name == "paper_forest")

    class Gate:
        what, payload = "fly", {"scenario": None}

    from quad_drake.scenario import bundled_scenario_path, load_scenario

    Gate.payload["scenario"] = load_scenario(bundled_scenario_path("paper_forest"))
    case = fz.Case("hold_time = huge", ["fly"], seed, path="hold_time", value=1e300)
    assert fz._check_reflected(case, Gate, "fly").outcome == "silent"
    case.value = Gate.payload["scenario"].hold_time
    assert fz._check_reflected(case, Gate, "fly").outcome == "valid"
    case.value = 1e300
    unclear = fz.judge(
        case,
        ["fly"],
        "paper_forest.yaml",
        2,
        "quad-drake fly: error: paper_forest.yaml: must be > 0\n",
        None,
    )
    assert unclear.outcome == "unclear"
    clear = fz.judge(
        case,
        ["fly"],
        "paper_forest.yaml",
        2,
        "quad-drake fly: error: paper_forest.yaml: hold_time = 1e300: too long\n",
        None,
    )
    assert clear.outcome == "error"
    two_lines = fz.judge(
        case,
        ["fly"],
        "paper_forest.yaml",
        2,
        "Traceback (most recent call last):\nquad-drake fly: error: x\n",
        None,
    )
    assert two_lines.outcome == "traceback"


@pytest.mark.slow
@settings(
    max_examples=120,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(st.data())
def test_fuzz_every_input(data):
    case = fz.draw_case(lambda options: data.draw(st.sampled_from(list(options))), SEEDS)
    _assert_no_finding(case, _run(case))
