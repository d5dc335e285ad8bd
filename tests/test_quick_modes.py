"""--quick runs say they are quick, and label their numbers by what was run.

Each example's heavy call (simulation, flight, envelope, tuning) is replaced
by a stand-in that records what it was asked to run and returns plain
numbers; the printed labels are then checked against those arguments: the
durations in a header are the simulated ones, a table has a number under
every column, a quick run's first line says what it left out, a full run
says nothing of the kind. ``tune --quick`` says, in its output and in the
gains file, that the gains are a smoke test.
"""

import importlib.util
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from quad_drake.config import load_validated
from quad_drake.controller.gains import BacksteppingGains
from quad_drake.disturbances.cases import DISTURBANCE_CASES
from quad_drake.envelope import ENVELOPE_DIRECTIONS
from quad_drake.scenario import bundled_scenario_path, load_scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
QUICK = "quick smoke test:"


def _example(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _table_rows(text: str) -> list[list[str]]:
    """The cells of each markdown table line (header, then rows; the rule skipped)."""
    return [
        [c.strip() for c in line.strip().strip("|").split("|")]
        for line in text.splitlines()
        if line.startswith("| ")
    ]


def _metrics(**extra) -> dict:
    return {
        "max_position_error_m": 0.01,
        "final_position_error_m": 0.001,
        "min_clearance_m": 0.3,
        "max_tilt_deg": 5.0,
        "rotor_speed_min_rad_s": 300.0,
        "rotor_speed_max_rad_s": 400.0,
        **extra,
    }


# ---- compare_controllers ----------------------------------------------------------------


@pytest.mark.parametrize("quick", [True, False])
def test_compare_controllers_labels_the_simulated_time(monkeypatch, capsys, quick):
    example = _example("compare_controllers")
    durations, flown = [], []

    def simulate(reference, *, duration, **kwargs):
        durations.append(duration)
        return SimpleNamespace(
            position_error=np.array([0.002, 0.001]), rotor_speeds=np.array([[380.0, 420.0]])
        )

    monkeypatch.setattr(example, "simulate_tracking", simulate)
    monkeypatch.setattr(
        example.mission,
        "fly",
        lambda scenario: flown.append(1) or SimpleNamespace(metrics=_metrics()),
    )
    example.main(["--quick"] if quick else [])
    lines = capsys.readouterr().out.splitlines()
    assert len(set(durations)) == 1
    duration = durations[0]
    header = lines[1] if quick else lines[0]
    assert f"at {duration:g} s" in header
    if quick:
        assert duration == 2.0 and not flown
        assert lines[0].startswith(f"{QUICK} the first 2 s of the 20 s quintic")
        assert f"max, 0-{duration:g} s" in header
        assert "quintic max" not in header and "forest" not in "\n".join(lines[1:])
    else:
        assert duration == 30.0 and len(flown) == len(example.VARIANTS)  # 20 s + 10 s hover
        assert "quintic max" in header and "forest max" in header
        assert not any(QUICK in line for line in lines)
    # An error in cm under each error column of the header, and no column without one.
    columns = 2 if quick else 4  # max and end error; full: + forest max and final
    for line in lines[-len(example.VARIANTS) :]:
        assert line.count(" cm") == columns, line


# ---- disturbance_cases ------------------------------------------------------------------


@pytest.mark.parametrize("quick", [True, False])
def test_disturbance_cases_names_the_mission_it_flew(monkeypatch, capsys, quick):
    example = _example("disturbance_cases")
    flown = []
    monkeypatch.setattr(
        example.mission,
        "fly",
        lambda scenario: flown.append(scenario) or SimpleNamespace(metrics=_metrics()),
    )
    example.main(["--quick"] if quick else [])
    out = capsys.readouterr().out
    rows = _table_rows(out)
    assert len(rows) - 1 == len(flown) and all(len(r) == len(rows[0]) for r in rows)
    random_bounds = load_scenario(bundled_scenario_path("random_forest")).world.bounds
    paper_bounds = load_scenario(bundled_scenario_path("paper_forest")).world.bounds
    if quick:
        assert len(flown) == 2 and all(s.world.bounds == random_bounds for s in flown)
        assert out.splitlines()[0] == (
            f"{QUICK} 2 of the {len(DISTURBANCE_CASES)} cases on "
            f"random_forest.yaml, not the paper mission; not the "
            f"documented table"
        )
    else:
        assert len(flown) == len(DISTURBANCE_CASES)
        assert all(s.world.bounds == paper_bounds for s in flown)
        assert QUICK not in out


# ---- flight_envelope --------------------------------------------------------------------


@pytest.mark.parametrize("quick", [True, False])
def test_flight_envelope_says_what_it_flew(monkeypatch, capsys, quick):
    example = _example("flight_envelope")
    asked = []

    def rows(gains, *, sizes, yaw_steps_deg, directions, duration, workers):
        asked.append((len(sizes), len(yaw_steps_deg), len(directions), duration))
        return [
            {
                "size_m": s,
                "yaw_deg": y,
                "holds": True,
                "failures": 0,
                "max_tilt_deg": 10.0,
                "max_final_position_error_m": 0.001,
                "max_final_yaw_error_deg": 0.1,
            }
            for s in sizes
            for y in yaw_steps_deg
        ]

    monkeypatch.setattr(example, "envelope_rows", rows)
    example.main(["--workers", "1"] + (["--quick"] if quick else []))
    out = capsys.readouterr().out
    sizes, yaws, directions, duration = asked[0]
    assert f"{directions} directions per cell, {duration:g} s per flight" in out
    cells = _table_rows(out)  # a table per law: a header and a row per size
    assert len(cells) == 2 * (sizes + 1) and all(len(r) == yaws + 1 and all(r) for r in cells)
    if quick:
        assert out.splitlines()[0] == (
            f"{QUICK} {sizes} step size, {yaws} yaw steps, {directions} of the "
            f"{len(ENVELOPE_DIRECTIONS)} directions, {duration:g} s flights (holds: converged by "
            f"{duration:g} s); not the documented envelope"
        )
        assert (directions, duration) == (2, 5.0)
    else:
        assert (directions, duration) == (len(ENVELOPE_DIRECTIONS), 20.0)
        assert QUICK not in out


# ---- compare_pipelines ------------------------------------------------------------------


@pytest.mark.parametrize("quick", [True, False])
def test_compare_pipelines_has_a_number_under_every_column(monkeypatch, capsys, tmp_path, quick):
    example = _example("compare_pipelines")
    flight = {
        "planning_time_s": 0.5,
        "trajectory_time_s": 0.0,
        "reference_length_m": 39.0,
        "flight_time_s": 32.0,
        "min_clearance_m": 0.2,
        "collision": False,
        "max_position_error_m": 5e-4,
        "rms_position_error_m": 5e-5,
        "final_position_error_m": 1e-5,
        "max_tilt_deg": 5.0,
        "rms_rotor_speed_deviation_rad_s": 1.4,
        "saturated_fraction": 0.0,
        "wall_time_s": 1.0,
    }

    def compare(*, quick, workers):
        rows = []
        for name in example.ROWS:
            row = {"pipeline": name, "nominal": flight}
            if not quick:
                row["robustness"] = {case: flight for case in example.ROBUSTNESS}
                row["envelope"] = {"held_m": 4.0, "converged_m": 4.0, "max_tilt_deg": 35.0}
            rows.append(row)
        return rows

    monkeypatch.setattr(example, "compare", compare)
    out_dir = tmp_path / "cmp"
    example.main((["--quick"] if quick else []) + ["--out", str(out_dir)])
    out = capsys.readouterr().out
    cells = _table_rows(out)
    assert len(cells) == len(example.ROWS) + 1
    assert all(len(r) == len(cells[0]) and all(r) for r in cells)
    disturbed = [h for h in cells[0] if h.startswith("max error, ")]
    assert (out_dir / "comparison.md").read_text().strip() in out
    if quick:
        assert out.startswith(example.QUICK_NOTE + "\n\n|") and not disturbed
        assert (out_dir / "comparison.md").read_text().startswith(example.QUICK_NOTE)
    else:
        assert len(disturbed) == len(example.ROBUSTNESS) and QUICK not in out


# ---- paper_forest -----------------------------------------------------------------------


@pytest.mark.parametrize("quick", [True, False])
def test_paper_forest_says_its_hover_was_cut(monkeypatch, capsys, tmp_path, quick):
    example = _example("paper_forest")
    flown = []
    monkeypatch.setattr(
        example.mission,
        "fly",
        lambda scenario, meshcat=None: flown.append(scenario) or SimpleNamespace(metrics={}),
    )
    monkeypatch.setattr(example.mission, "write_outputs", lambda *a, **k: {})
    monkeypatch.setattr(example.mission, "summary_table", lambda metrics: "table")
    example.main(["--out", str(tmp_path / "o"), "--no-replay"] + (["--quick"] if quick else []))
    out = capsys.readouterr().out
    shipped = load_scenario(bundled_scenario_path("paper_forest")).hold_time
    if quick:
        hold = flown[0].hold_time
        assert hold < shipped
        assert out.splitlines()[0] == (
            f"{QUICK} {hold:g} s of hover at the goal (the scenario's: {shipped:g} s) and no "
            f"replay; the final error is not the documented one"
        )
    else:
        assert flown[0].hold_time == shipped and QUICK not in out


# ---- step_responses ---------------------------------------------------------------------


@pytest.mark.parametrize("quick", [True, False])
def test_step_responses_call_an_unsettled_error_by_its_time(monkeypatch, capsys, tmp_path, quick):
    example = _example("step_responses")
    durations, titles = [], []

    def response(axis, duration):
        durations.append(duration)
        t = np.linspace(0.0, duration, 5)
        logs = SimpleNamespace(
            time=t,
            state=np.zeros((12, 5)),
            rotor_speeds=np.full((4, 5), 400.0),
            attitude_reference=np.zeros((3, 5)),
        )
        return logs, np.linspace(0.0, 0.9, 5), 1.0

    monkeypatch.setattr(example, "step_response", response)
    monkeypatch.setattr(
        example, "save_figure", lambda fig, path: titles.append(fig.axes[0].get_title())
    )
    example.main(["--out", str(tmp_path / "o")] + (["--quick"] if quick else []))
    lines = capsys.readouterr().out.splitlines()
    steps = [line for line in lines if " step: overshoot" in line]
    step_titles = [t for t in titles if " step: overshoot" in t]
    assert len(steps) == len(step_titles) == len(example.STEPS)
    duration = durations[0]
    label = f"error at {duration:g} s" if quick else "final error"
    assert all(label in line for line in steps + step_titles)
    if quick:
        assert duration == 2.0 and lines[0].startswith(f"{QUICK} 2 s runs instead of 20 s")
        assert not any("final error" in line for line in steps + step_titles)
    else:
        assert duration == 20.0 and QUICK not in "\n".join(lines)


# ---- tune ------------------------------------------------------------------------------


def _fake_tuning(monkeypatch, calls):
    import quad_drake.tuning.optimize as optimize
    import quad_drake.tuning.output as output

    def tune(config, progress=None):
        calls.append(config.max_evaluations)
        evaluation = SimpleNamespace(cost=1.0, breakdown={"position": 1.0}, figures={})
        best = SimpleNamespace(cost=0.8, breakdown={"position": 0.8}, figures={})
        return optimize.TuningResult(
            config=config,
            gains=BacksteppingGains(),
            cost=0.8,
            breakdown=best.breakdown,
            best=best,
            start=evaluation,
            evaluations=config.max_evaluations,
            wall_time=1.0,
            message="max_evaluations reached",
        )

    monkeypatch.setattr(optimize, "tune_gains", tune)
    monkeypatch.setattr(output, "figures_summary", lambda evaluation: "figures")


@pytest.mark.parametrize("quick", [True, False])
def test_tune_quick_says_its_gains_are_a_smoke_test(monkeypatch, capsys, tmp_path, quick):
    from quad_drake.tuning import __main__ as tune_cli

    calls = []
    _fake_tuning(monkeypatch, calls)
    out = tmp_path / "g.yaml"
    assert tune_cli.main(["--out", str(out)] + (["--quick"] if quick else [])) == 0
    printed = capsys.readouterr().out
    text = out.read_text()
    assert load_validated(BacksteppingGains, out) == BacksteppingGains()
    if quick:
        assert calls == [tune_cli.QUICK_EVALUATIONS]
        assert tune_cli.SMOKE_TEST in printed.splitlines()[0]
        assert printed.strip().splitlines()[-1] == f"gains written to {out} ({tune_cli.SMOKE_TEST})"
        assert not any(line.startswith("tuned") for line in printed.splitlines())
        first = text.splitlines()[0]
        assert first.startswith(
            f"# SMOKE TEST ({tune_cli.QUICK_EVALUATIONS} evaluations, "
            f"--quick): these gains are NOT a tuning result"
        )
        assert "python -m quad_drake.tuning --quick --seed" in text
        assert "gains tuned by" not in text
    else:
        assert calls == [calls[0]] and calls[0] > tune_cli.QUICK_EVALUATIONS
        assert "tuned cost" in printed and "smoke" not in (printed + text).lower()
        assert text.startswith("# Integral backstepping gains tuned by quad_drake.tuning")


def test_tune_quick_with_max_evaluations_is_refused(monkeypatch, capsys, tmp_path):
    from quad_drake.tuning import __main__ as tune_cli

    calls = []
    _fake_tuning(monkeypatch, calls)
    out = tmp_path / "g.yaml"
    assert tune_cli.main(["--quick", "--max-evaluations", "50", "--out", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [
        "quad-drake tune: error: --quick runs a 6-evaluation smoke test: give "
        "--max-evaluations 50 without it"
    ]
    assert not calls and not out.exists()
