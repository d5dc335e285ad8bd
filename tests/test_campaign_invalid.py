"""A campaign run whose drawn scenario is invalid is counted apart (``invalid_config``).

It is neither a success nor a flight failure: the success rate is
successes / flown runs, and the runs with an invalid drawn scenario are
not flown.
"""

import json

import pytest
from scenario_texts import ONE_TRUNK

from quad_drake.campaign import load_campaign, run_seed
from quad_drake.campaign.draw import draw_scenario
from quad_drake.campaign.results import read_rows
from quad_drake.campaign.summary import summarize, wilson_interval
from quad_drake.cli import main

#: One trunk beside the straight line from (1, 2, 1) to (5, 2, 1); the fused backend and a
#: 1 s hold keep each flight short.
TINY = ONE_TRUNK + "hold_time: 1.0\nbackend: fused\n"
#: The start is free, inside the trunk (planning refuses it: a ConfigError) or outside the map
#: (Scenario.validate refuses it). The 4 m quintic's peak acceleration is 10/sqrt(3) L / T^2:
#: at 0.5 m/s (T = 8 s) 0.36 m/s^2, a tilt of atan(0.36 / 9.81) = 2.1 deg; at 2 m/s the
#: max_acceleration of 1 m/s^2 binds, atan(1 / 9.81) = 5.8 deg. A 4 deg limit fails the
#: fast flights only. Seed 0 draws, in 8 runs, each of the four cases.
CAMPAIGN = """
scenario: tiny.yaml
runs: 8
seed: 0
variations:
  - field: start
    choice: {values: [[1, 2, 1], [3, 1, 1], [-1, 2, 1]], weights: [2, 1, 1]}
  - field: trajectory.average_speed
    choice: {values: [0.5, 2.0]}
success: {max_final_error_m: 0.01, max_tilt_deg: 4.0}
"""


def _expected_outcome(scenario) -> str:
    if scenario.start != [1.0, 2.0, 1.0]:
        return "invalid_config"
    return "ok" if scenario.trajectory.average_speed == 0.5 else "failed"


def test_invalid_draws_are_counted_apart_and_left_out_of_the_success_rate(tmp_path, capsys):
    (tmp_path / "tiny.yaml").write_text(TINY)
    (tmp_path / "c.yaml").write_text(CAMPAIGN)
    campaign = load_campaign(tmp_path / "c.yaml")
    expected = [
        _expected_outcome(draw_scenario(campaign.config, campaign.scenario, run_seed(0, i)))
        for i in range(8)
    ]
    assert {"ok", "failed", "invalid_config"} <= set(expected)  # the test covers each
    out = tmp_path / "out"
    assert (
        main(
            [
                "campaign",
                str(tmp_path / "c.yaml"),
                "--workers",
                "1",
                "--no-progress",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out

    rows = [r for _, r in sorted(read_rows(out / "runs.csv").items())]
    header = (out / "runs.csv").read_text().splitlines()[0].split(",")
    outcomes = [line.split(",")[header.index("outcome")] for line in rows]
    assert outcomes == expected
    for line, outcome in zip(rows, expected):
        if outcome == "invalid_config":
            assert "invalid scenario: start" in line
            assert ",true," not in line  # neither a success nor a collision

    ok, failed = expected.count("ok"), expected.count("failed")
    invalid = expected.count("invalid_config")
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["runs"], summary["invalid_config"], summary["no_path"]) == (8, invalid, 0)
    assert (summary["flown"], summary["successes"]) == (ok + failed, ok)
    assert summary["success_rate"] == ok / (ok + failed)
    assert summary["success_rate_wilson_95"] == pytest.approx(
        list(wilson_interval(ok, ok + failed))
    )
    assert summary["failure_reasons"] == {"tilt limit": failed}
    assert "flown" in summary["success_rate_definition"]
    assert "invalid_config" in summary["success_rate_definition"]
    assert summary["first_invalid_config"]["run"] == expected.index("invalid_config")
    assert summary["worst_failure"]["failure_reason"].startswith("tilt limit")
    assert f"{invalid} with an invalid drawn scenario, {ok + failed} flown" in printed
    assert f"{ok} / {ok + failed} flown = {100 * ok / (ok + failed):.1f} %" in printed
    assert "runs not flown are left out" in printed


def _row(run, outcome, reason="", final=0.001):
    flown = outcome in ("ok", "failed")
    return dict(
        run=run,
        seed=100 + run,
        outcome=outcome,
        success=outcome == "ok",
        collision=False if flown else None,
        min_clearance_m=0.2 if flown else None,
        max_error_m=0.01 if flown else None,
        final_error_m=final if flown else None,
        max_tilt_deg=5.0 if flown else None,
        saturation_time_s=0.0 if flown else None,
        wall_time_s=1.0,
        failure_reason=reason,
    )


def test_summary_of_hand_made_rows_separates_the_four_outcomes():
    rows = [_row(i, "ok") for i in range(6)] + [
        _row(6, "failed", "not converged (3 cm)", final=0.03),
        _row(7, "no_path", "no_path"),
        _row(8, "invalid_config", "invalid scenario: vehicle: mass = -1.0"),
        _row(9, "invalid_config", "invalid scenario: start (3, 1, 1) is inside"),
    ]
    s = summarize(rows)
    # 10 runs: 1 without a path and 2 invalid are not flown; 6 of the 7 flown succeed.
    assert (s["runs"], s["no_path"], s["invalid_config"], s["flown"]) == (10, 1, 2, 7)
    assert s["successes"] == 6 and s["success_rate"] == 6 / 7
    assert s["failure_reasons"] == {"not converged": 1, "no_path": 1}
    assert s["first_invalid_config"] == {
        "run": 8,
        "seed": 108,
        "failure_reason": "invalid scenario: vehicle: mass = -1.0",
    }
    assert s["worst_failure"]["run"] == 6
    assert s["metrics"]["final_error_m"]["n"] == 7


def test_a_campaign_of_only_invalid_draws_has_no_success_rate():
    s = summarize([_row(0, "invalid_config", "invalid scenario: x")])
    assert (s["flown"], s["success_rate"], s["success_rate_wilson_95"]) == (0, None, None)
    assert s["failure_reasons"] == {} and "worst_failure" not in s
