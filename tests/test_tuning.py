"""Automatic gain tuning (quad_drake.tuning): the cost from first principles, the search's
reproducibility, and the shipped gains.

The slowest test re-runs the shipped tuning (TuningConfig(), 120 evaluations: about 65 s
on a shared 2-core machine) and checks that it reproduces the shipped gains' cost.
"""

import dataclasses
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import forbid_long_work
from scipy import signal

from quad_drake import BacksteppingGains, ConfigError, QuadrotorParams
from quad_drake.cli import main as cli_main
from quad_drake.config import load_validated
from quad_drake.envelope import fly_combined_step
from quad_drake.mission import fly
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.tuning import (
    SHIPPED_GAINS_PATH,
    Constraints,
    CostWeights,
    FlightFigures,
    TuningConfig,
    cost_breakdown,
    evaluate_gains,
    gains_yaml,
    load_tuned_gains,
    make_flights,
    tune_gains,
    write_gains,
)
from quad_drake.tuning.cost import CLEARANCE_SCALE, OVERSHOOT_SCALE, SATURATION_SCALE, TILT_SCALE
from quad_drake.tuning.flights import HOVER

ROOT = Path(__file__).resolve().parents[1]
TILT_LIMIT = BacksteppingGains().tilt_limit_deg
#: deg, the combined steps' tilt slack (Constraints.combined_tilt_slack_deg).
COMBINED_SLACK = 1.0
#: The gains shipped before the cost had its combined steps (seed 0, 150 evaluations, cost
#: 1.951 then): their stiff attitude loop overshoots the commanded 35 deg tilt to 43.9 deg
#: on a 2 m x step with a 30 deg yaw step.
ENVELOPE_SHRINKING_GAINS = BacksteppingGains(
    c1=56.4449,
    c2=28.9617,
    c3=56.4449,
    c4=28.9617,
    c5=8.28229,
    c6=10.8802,
    c7=13.5209,
    c8=4.57305,
    c9=4.63517,
    c10=3.79191,
    c11=4.63517,
    c12=3.79191,
    lambda4=2.20037,
    lambda5=4.14607,
    lambda6=4.14607,
)


@pytest.fixture(scope="module")
def flights():
    return make_flights(TuningConfig())


@pytest.fixture(scope="module")
def shipped():
    """The shipped gains and their evaluation with the shipped configuration."""
    gains = load_tuned_gains()
    return gains, evaluate_gains(gains, TuningConfig())


@pytest.fixture(scope="module")
def default_evaluation(flights):
    return evaluate_gains(BacksteppingGains(), TuningConfig(), flights=flights)


# --- configuration -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "changes,named",
    [
        ({"seed": -1}, "TuningConfig.seed"),
        ({"seed": 1.5}, "TuningConfig.seed"),
        ({"max_evaluations": 0}, "TuningConfig.max_evaluations"),
        ({"method": "bfgs"}, "TuningConfig.method"),
        ({"tuned": []}, "TuningConfig.tuned"),
        ({"tuned": ["c13"]}, "'c13'"),
        ({"tuned": ["c7", "c7"]}, "named twice"),
        ({"tuned": ["c9"]}, "'c9'"),  # x and y are tied: c9 alone is not a parameter
        ({"bounds": {"c7": (5.0, 1.0)}}, "TuningConfig.bounds['c7']"),
        ({"bounds": {"c7": (0.0, 1.0)}}, "TuningConfig.bounds['c7'].low"),
        ({"bounds": {"c77": (1.0, 2.0)}}, "'c77'"),
        ({"start": BacksteppingGains(c7=50.0)}, "TuningConfig.start.c7 = 50.0"),
        ({"start": BacksteppingGains(c7=-1.0)}, "TuningConfig.start: BacksteppingGains.c7"),
        ({"initial_step": 0.0}, "TuningConfig.initial_step"),
        ({"step_duration": -1.0}, "TuningConfig.step_duration"),
        ({"scenario": "no_such_forest"}, "TuningConfig.scenario = 'no_such_forest'"),
        ({"yaw_step_deg": 200.0}, "TuningConfig.yaw_step_deg"),
        ({"combined_steps": [((0.0, 0.0, 0.0), 2.0, 30.0)]}, "TuningConfig.combined_steps[0]"),
        ({"combined_steps": [((1.0, 0.0), 2.0, 30.0)]}, "TuningConfig.combined_steps[0]"),
        (
            {"combined_steps": [((1.0, 0.0, 0.0), -2.0, 30.0)]},
            "TuningConfig.combined_steps[0].size",
        ),
        ({"combined_steps": [((1.0, 0.0, 0.0), 2.0)]}, "TuningConfig.combined_steps[0] = "),
        ({"combined_steps": [2.0]}, "TuningConfig.combined_steps[0] = 2.0"),
        (
            {"combined_steps": [((1.0, 0.0, 0.0), 2.0, 180.0)]},
            "TuningConfig.combined_steps[0].yaw_step_deg",
        ),
        (
            {"constraints": Constraints(combined_tilt_slack_deg=-1.0)},
            "TuningConfig.constraints.combined_tilt_slack_deg",
        ),
        ({"weights": CostWeights(overshoot=-1.0)}, "TuningConfig.weights.overshoot"),
        ({"constraints": Constraints(max_overshoot=1.5)}, "TuningConfig.constraints.max_overshoot"),
        (
            {"constraints": Constraints(max_step_saturated_fraction=-0.1)},
            "TuningConfig.constraints.max_step_saturated_fraction",
        ),
    ],
)
def test_bad_config_names_the_field(changes, named):
    with pytest.raises(ConfigError) as info:
        dataclasses.replace(TuningConfig(), **changes).validate()
    assert named in str(info.value), str(info.value)


def test_default_config_is_valid_and_flies_the_yaw_step_only_for_yaw_gains():
    assert TuningConfig().validate().flies_yaw_step
    assert not TuningConfig(tuned=["c7", "c8"]).validate().flies_yaw_step


def test_combined_flights_are_the_configured_steps_with_unit_directions(flights):
    assert flights.names == (
        "mission",
        "x_step",
        "z_step",
        "yaw_step",
        "combined1",
        "combined2",
        "combined3",
    )
    step1, yaw1 = flights.combined["combined1"]
    step2, yaw2 = flights.combined["combined2"]
    step3, yaw3 = flights.combined["combined3"]
    np.testing.assert_allclose(step1, [2.0, 0.0, 0.0])
    np.testing.assert_allclose(step2, 4.0 / math.sqrt(3.0) * np.array([1.0, -1.0, -1.0]))
    np.testing.assert_allclose(step3, [4.0, 0.0, 0.0])
    assert yaw1 == yaw2 == pytest.approx(math.radians(30.0))
    assert yaw3 == pytest.approx(math.radians(90.0))
    assert Constraints().combined_tilt_slack_deg == COMBINED_SLACK


# --- the cost from first principles --------------------------------------------------------


def _linear_z_step(c_a, c_b, lam, t):
    """The z channel's step response from the error dynamics of gains.py.

    u = K_P e + K_D de/dt + K_I int e with K_D = c_a + c_b, K_P = c_a c_b + 1 + lambda,
    K_I = lambda c_b (the characteristic polynomial s^3 + K_D s^2 + K_P s + K_I), so
    z/z_d = (K_P s + K_I) / (s^3 + K_D s^2 + K_P s + K_I) and the commanded vertical
    acceleration u = s^2 z.
    """
    kd, kp, ki = c_a + c_b, c_a * c_b + 1 + lam, lam * c_b
    den = [1.0, kd, kp, ki]
    _, z = signal.step(signal.lti([kp, ki], den), T=t)
    _, u = signal.step(signal.lti([kp, ki, 0.0, 0.0], den), T=t)
    return z, u


@pytest.mark.parametrize("lam,violates", [(0.1, False), (0.3, True)])
def test_unsaturated_z_step_overshoot_and_iae_are_the_error_polynomials(flights, lam, violates):
    """Soft z gains (c7 = 1, c8 = 2) keep the 1 m step within the rotor limits, where the
    closed z channel is exactly linear: the flown overshoot and IAE are the linear model's,
    and the overshoot penalty is 10 per point above 10 % exactly when the model says so."""
    p = QuadrotorParams()
    gains = BacksteppingGains(c7=1.0, c8=2.0, lambda4=lam)
    t = np.linspace(0.0, 10.0, 100001)
    z, u = _linear_z_step(1.0, 2.0, lam, t)
    # Within the rotors' thrust range and above the solver's vertical-acceleration floor.
    a_max = 4 * p.Kf * p.max_rotor_speed**2 / p.mass - p.gravity
    assert u.max() < a_max - 1.0 and u.min() > gains.min_vertical_acceleration - p.gravity
    overshoot = z.max() - 1.0
    assert (overshoot > 0.10) == violates, overshoot
    iae = np.trapezoid(np.abs(1.0 - z), t)
    figures = flights.fly_step("z_step", gains)
    assert not figures.failed and figures.saturated_fraction == 0.0
    assert figures.overshoot == pytest.approx(overshoot, abs=2e-4)
    assert figures.iae == pytest.approx(iae, rel=2e-3)
    terms = cost_breakdown({"z_step": figures}, tilt_limit_deg=TILT_LIMIT)
    expected = 10.0 * max(0.0, overshoot - 0.10) / 0.01
    assert terms["z_step_overshoot"] == pytest.approx(expected, abs=0.03)
    assert (terms["z_step_overshoot"] > 0) == violates
    assert terms["z_step_iae"] == pytest.approx(iae, rel=2e-3)


def _step(**changes):
    base = dict(
        name="x_step",
        duration=10.0,
        max_tilt_deg=TILT_LIMIT,
        saturated_fraction=0.05,
        overshoot=0.10,
        iae=0.5,
    )
    return FlightFigures(**{**base, **changes})


def _combined(**changes):
    base = dict(
        name="combined1",
        duration=10.0,
        max_tilt_deg=TILT_LIMIT + COMBINED_SLACK,
        saturated_fraction=0.6,
        final_position_error_m=0.5,
        final_yaw_error_deg=5.0,
    )
    return FlightFigures(**{**base, **changes})


def _mission(**changes):
    base = dict(
        name="mission",
        duration=37.5,
        max_tilt_deg=TILT_LIMIT,
        saturated_fraction=0.0,
        max_error_m=2e-3,
        rms_error_m=3e-4,
        min_clearance_m=0.0,
    )
    return FlightFigures(**{**base, **changes})


def test_performance_terms_are_the_figures_over_their_scales():
    terms = cost_breakdown(
        {"mission": _mission(), "x_step": _step()},
        tilt_limit_deg=TILT_LIMIT,
        weights=CostWeights(mission_rms=2.0, mission_max=3.0, step_iae=4.0),
    )
    assert terms["mission_rms"] == pytest.approx(2.0 * 3e-4 / 1e-4)  # per 0.1 mm
    assert terms["mission_max"] == pytest.approx(3.0 * 2e-3 / 1e-3)  # per 1 mm
    assert terms["x_step_iae"] == pytest.approx(4.0 * 0.5)  # per 1 s
    assert sum(terms.values()) == pytest.approx(6.0 + 6.0 + 2.0)


@pytest.mark.parametrize(
    "flight,field,limit,outside,term,scale",
    [
        ("x_step", "overshoot", 0.10, 0.1003, "x_step_overshoot", OVERSHOOT_SCALE),
        ("x_step", "max_tilt_deg", TILT_LIMIT, TILT_LIMIT + 0.02, "x_step_tilt", TILT_SCALE),
        ("x_step", "saturated_fraction", 0.05, 0.051, "x_step_saturation", SATURATION_SCALE),
        ("mission", "saturated_fraction", 0.0, 0.001, "mission_saturation", SATURATION_SCALE),
        ("mission", "max_tilt_deg", TILT_LIMIT, TILT_LIMIT + 0.5, "mission_tilt", TILT_SCALE),
        ("mission", "min_clearance_m", 0.0, -0.002, "mission_collision", CLEARANCE_SCALE),
        # Combined steps: the tilt limit has the slack; saturation and settling are not scored.
        (
            "combined1",
            "max_tilt_deg",
            TILT_LIMIT + COMBINED_SLACK,
            TILT_LIMIT + COMBINED_SLACK + 0.02,
            "combined1_tilt",
            TILT_SCALE,
        ),
    ],
)
def test_each_penalty_activates_exactly_when_its_constraint_is_violated(
    flight, field, limit, outside, term, scale
):
    """At the limit every penalty is zero; just beyond it only that penalty is non-zero and
    equals weight x excess / scale (weight 10)."""
    make = {"mission": _mission, "combined1": _combined}.get(flight, _step)
    at_limit = cost_breakdown({flight: make(**{field: limit})}, tilt_limit_deg=TILT_LIMIT)
    beyond = cost_breakdown({flight: make(**{field: outside})}, tilt_limit_deg=TILT_LIMIT)
    penalties = [
        k
        for k in at_limit
        if k.endswith(("overshoot", "tilt", "saturation", "collision", "failure"))
    ]
    assert all(at_limit[k] == 0.0 for k in penalties), at_limit
    assert beyond[term] == pytest.approx(10.0 * abs(outside - limit) / scale, rel=1e-9)
    assert all(beyond[k] == 0.0 for k in penalties if k != term), beyond
    inside = cost_breakdown(
        {flight: make(**{field: limit - math.copysign(1e-3, outside - limit)})},
        tilt_limit_deg=TILT_LIMIT,
    )
    assert inside[term] == 0.0


def test_combined_step_scores_only_tilt_and_failure():
    terms = cost_breakdown(
        {
            "combined2": _combined(
                name="combined2", saturated_fraction=1.0, final_position_error_m=3.0
            )
        },
        tilt_limit_deg=TILT_LIMIT,
    )
    assert terms == {"combined2_tilt": 0.0, "combined2_failure": 0.0}
    failed = FlightFigures(name="combined2", duration=10.0, failed=True, stop_time=5.0)
    terms = cost_breakdown({"combined2": failed}, tilt_limit_deg=TILT_LIMIT)
    assert terms == {"combined2_tilt": 0.0, "combined2_failure": pytest.approx(1.5e5)}


@pytest.mark.parametrize(
    "gains,violates", [(BacksteppingGains(), False), (ENVELOPE_SHRINKING_GAINS, True)]
)
def test_combined_step_tilt_penalty_is_the_flown_tilt_beyond_limit_plus_slack(
    flights, gains, violates
):
    """The 2 m x + 30 deg yaw flight (fused) flies the tilt the modular diagram flies
    (quad_drake.envelope, an independent build of the loop); the penalty is 10 per degree
    beyond 35 + 1 deg exactly when that tilt crosses it: the default gains stay at the
    commanded 35 deg, the old stiff gains overshoot to ~44 deg."""
    figures = flights.fly_combined("combined1", gains)
    modular = fly_combined_step(
        (2.0, 0.0, 0.0), math.radians(30.0), gains=gains, duration=10.0, hover=HOVER
    )
    assert not figures.failed and modular.failure is None
    assert figures.max_tilt_deg == pytest.approx(modular.max_tilt_deg, abs=0.05)
    assert (modular.max_tilt_deg > TILT_LIMIT + COMBINED_SLACK) == violates, modular.max_tilt_deg
    terms = cost_breakdown({"combined1": figures}, tilt_limit_deg=TILT_LIMIT)
    expected = 10.0 * max(0.0, modular.max_tilt_deg - TILT_LIMIT - COMBINED_SLACK)
    assert terms["combined1_tilt"] == pytest.approx(expected, abs=0.5)
    assert (terms["combined1_tilt"] > 0) == violates
    if violates:
        assert terms["combined1_tilt"] > 50.0  # ~79: far above any performance term


def test_a_failed_flight_scores_only_its_finite_failure_penalty():
    failed = FlightFigures(name="z_step", duration=10.0, failed=True, stop_time=2.5)
    terms = cost_breakdown({"z_step": failed}, tilt_limit_deg=TILT_LIMIT)
    assert terms["z_step_failure"] == pytest.approx(1e5 * (2.0 - 0.25))
    assert all(v == 0.0 for k, v in terms.items() if k != "z_step_failure")


def test_stiff_gains_stall_or_diverge_and_get_a_large_finite_cost(flights):
    """Attitude gains of 1e6 make the loop too stiff for the integrator (or diverge)."""
    stiff = BacksteppingGains(c1=1e6, c2=1e6, c3=1e6, c4=1e6)
    evaluation = evaluate_gains(stiff, TuningConfig(), flights=flights)
    failed = [f for f in evaluation.figures.values() if f.failed]
    assert failed and all(re.search(r"stalled|diverged", f.reason) for f in failed), failed
    assert math.isfinite(evaluation.cost) and evaluation.cost >= 1e5 * len(failed)
    assert not evaluation.feasible


@pytest.mark.slow
def test_default_gains_are_feasible_and_their_mission_terms_are_flys_metrics(default_evaluation):
    """The default gains fly every flight within the constraints; the mission terms are
    mission.fly's RMS and max error over 0.1 mm and 1 mm."""
    assert default_evaluation.feasible, default_evaluation.breakdown
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    scenario.backend = "fused"
    m = fly(scenario).metrics
    assert default_evaluation.breakdown["mission_rms"] == pytest.approx(
        m["rms_position_error_m"] / 1e-4, rel=1e-9
    )
    assert default_evaluation.breakdown["mission_max"] == pytest.approx(
        m["max_position_error_m"] / 1e-3, rel=1e-9
    )
    assert default_evaluation.cost == pytest.approx(sum(default_evaluation.breakdown.values()))


# --- the search ----------------------------------------------------------------------------

SMALL = dict(max_evaluations=4, tuned=["c5", "c6"])


@pytest.fixture(scope="module")
def small_result():
    return tune_gains(TuningConfig(seed=3, **SMALL))


@pytest.mark.slow
def test_same_seed_same_gains_and_cost_other_seed_other_search(small_result, default_evaluation):
    again = tune_gains(TuningConfig(seed=3, **SMALL))
    assert again.gains == small_result.gains and again.cost == small_result.cost
    assert again.history == small_result.history
    other = tune_gains(TuningConfig(seed=4, **SMALL))
    assert other.history[0] == small_result.history[0]  # both start at the defaults
    assert other.history[1]["parameters"] != small_result.history[1]["parameters"]
    # The start is the default gains, evaluated first; the result is the cheapest seen.
    assert small_result.history[0]["cost"] == pytest.approx(default_evaluation.cost, rel=1e-12)
    assert small_result.evaluations == 4 == len(small_result.history)
    assert small_result.cost == min(h["cost"] for h in small_result.history)
    assert small_result.cost <= small_result.start.cost
    # Only the tuned gains moved.
    moved = {
        f.name
        for f in dataclasses.fields(BacksteppingGains)
        if getattr(small_result.gains, f.name) != getattr(BacksteppingGains(), f.name)
    }
    assert moved <= {"c5", "c6"}


@pytest.mark.slow
def test_powell_search_stays_within_its_budget_and_bounds():
    config = TuningConfig(
        method="powell", max_evaluations=3, tuned=["c5"], bounds={"c5": (5.0, 7.0)}
    )
    result = tune_gains(config)
    assert result.evaluations == 3 == len(result.history)
    assert all(5.0 <= h["parameters"]["c5"] <= 7.0 for h in result.history), result.history
    assert len({h["parameters"]["c5"] for h in result.history}) == 3  # no point flown twice
    assert result.cost == min(h["cost"] for h in result.history)


@pytest.mark.slow
def test_written_gains_load_back_exactly(small_result, tmp_path):
    path = write_gains(tmp_path / "gains.yaml", small_result)
    assert load_validated(BacksteppingGains, path) == small_result.gains
    text = gains_yaml(small_result)
    assert f"# cost: {small_result.cost:.6g}" in text and "seed 3" in text


# --- the shipped gains ---------------------------------------------------------------------


@pytest.mark.slow
def test_shipped_file_is_a_gains_file_with_its_cost_seed_and_date(shipped):
    gains, evaluation = shipped
    assert SHIPPED_GAINS_PATH == ROOT / "quad_drake" / "gains" / "tuned.yaml"
    text = SHIPPED_GAINS_PATH.read_text()
    assert load_validated(BacksteppingGains, SHIPPED_GAINS_PATH) == gains
    written = float(re.search(r"^# cost: (\S+)", text, re.M).group(1))
    assert written == pytest.approx(evaluation.cost, rel=1e-5)
    assert re.search(r"^# date: \d{4}-\d\d-\d\d", text, re.M)
    assert re.search(r"seed 0\b", text)


@pytest.mark.slow
def test_tuned_gains_cost_less_than_the_default_gains(shipped, default_evaluation):
    _, evaluation = shipped
    assert evaluation.cost <= default_evaluation.cost, (evaluation.cost, default_evaluation.cost)
    assert evaluation.feasible, evaluation.breakdown


@pytest.mark.slow
def test_tuned_gains_fly_the_paper_mission_within_the_constraints(shipped):
    """mission.fly (independent of the tuner's flights) with the shipped gains, fused backend."""
    gains, evaluation = shipped
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    scenario.controller, scenario.backend = gains, "fused"
    m = fly(scenario).metrics
    assert not m["collision"] and m["min_clearance_m"] > 0
    assert m["max_tilt_deg"] <= gains.tilt_limit_deg
    assert m["saturated_fraction"] == 0.0
    assert m["final_position_error_m"] < 1e-3
    mission = evaluation.figures["mission"]  # the tuner flew the same flight
    assert mission.max_error_m == pytest.approx(m["max_position_error_m"], rel=1e-9)
    assert mission.rms_error_m == pytest.approx(m["rms_position_error_m"], rel=1e-9)
    for name in ("x_step", "z_step", "yaw_step"):
        f = evaluation.figures[name]
        assert f.overshoot <= 0.10 and f.max_tilt_deg <= gains.tilt_limit_deg
        assert f.saturated_fraction <= 0.05
    for name in ("combined1", "combined2", "combined3"):
        assert evaluation.figures[name].max_tilt_deg <= gains.tilt_limit_deg + COMBINED_SLACK


@pytest.mark.slow
@pytest.mark.parametrize(
    "direction,size,yaw_deg",
    [((1.0, 0.0, 0.0), 2.0, 30.0), ((1.0, -1.0, -1.0), 4.0, 30.0), ((1.0, 0.0, 0.0), 4.0, 90.0)],
)
def test_shipped_gains_hold_the_envelopes_worst_combined_steps(shipped, direction, size, yaw_deg):
    """quad_drake.envelope's verdict (modular backend, its default simulator, 20 s from hover
    at (0, 0, 5) m) on the worst cells of the sweep: with a 30 deg yaw step x at 2 m (where
    the gains tuned without combined steps tilted to 43.9 deg) and (1, -1, -1) at 4 m (51.0
    deg); with a 90 deg yaw step x at 4 m (those gains: 45.3 deg). Converged to < 1 cm and
    < 1 deg, tilt within 35 + 3 deg."""
    gains, _ = shipped
    step = size * np.asarray(direction) / np.linalg.norm(direction)
    outcome = fly_combined_step(step, math.radians(yaw_deg), gains=gains)
    assert outcome.holds(tilt_limit_deg=gains.tilt_limit_deg), (
        outcome.failure,
        outcome.max_tilt_deg,
        outcome.final_position_error_m,
        outcome.final_yaw_error_deg,
    )
    old = fly_combined_step(step, math.radians(yaw_deg), gains=ENVELOPE_SHRINKING_GAINS)
    assert not old.holds(tilt_limit_deg=gains.tilt_limit_deg)  # the check can fail


@pytest.mark.slow
def test_tuning_from_the_fixed_seed_reproduces_the_shipped_gains_cost(shipped):
    """The whole shipped tuning (TuningConfig(), seed 0, 120 evaluations) again."""
    gains, evaluation = shipped
    result = tune_gains(TuningConfig())
    assert result.evaluations == 120
    assert result.cost == pytest.approx(evaluation.cost, rel=0.01), (
        f"tuned {result.cost} ({result.parameters}) vs shipped {evaluation.cost}"
    )


@pytest.mark.slow
def test_entry_point_quick_run_writes_loadable_gains(tmp_path):
    out = tmp_path / "gains.yaml"
    run = subprocess.run(
        [sys.executable, "-m", "quad_drake.tuning", "--quick", "--seed", "2", "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    assert "start cost" in run.stdout and "smoke-test best cost" in run.stdout, run.stdout
    gains = load_validated(BacksteppingGains, out)
    assert "seed 2" in out.read_text()
    assert gains.c1 == gains.c3 and gains.c9 == gains.c11 and gains.c10 == gains.c12


@pytest.mark.slow
def test_entry_point_rejects_a_bad_seed(tmp_path):
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "quad_drake.tuning",
            "--seed",
            "-3",
            "--out",
            str(tmp_path / "g.yaml"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 2 and "TuningConfig.seed" in run.stderr, run.stderr
    assert not (tmp_path / "g.yaml").exists()


@pytest.mark.parametrize("where", ["folder", "under_a_file"])
def test_tune_command_checks_out_before_tuning(tmp_path, monkeypatch, capsys, where):
    """quad-drake tune --out: a folder, or a path under a file, is one line and exit 2 before
    any flight (tune_gains is never called), and nothing is written."""
    (tmp_path / "plain").write_text("keep\n")
    out = tmp_path if where == "folder" else tmp_path / "plain" / "g.yaml"
    forbid_long_work(monkeypatch)
    assert cli_main(["tune", "--out", str(out)]) == 2
    printed = capsys.readouterr()
    assert printed.out == "", "the tuning header: the search had started"
    lines = printed.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("quad-drake tune: error: --out "), lines
    assert ("is a folder" if where == "folder" else "is a file") in lines[0]
    assert (tmp_path / "plain").read_text() == "keep\n"
