"""benchmarks/bench_campaign.py: what it counts, and its quick mode end to end."""

import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "bench_campaign.py"


def load_bench():
    spec = importlib.util.spec_from_file_location("bench_campaign", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_flight_seconds_counts_what_was_simulated():
    bench = load_bench()
    finished = {"outcome": "failed", "final_error_m": 0.2, "failure_reason": "not converged"}
    assert bench.flight_seconds(finished, 24.5) == 24.5
    diverged = {
        "outcome": "failed",
        "final_error_m": None,
        "failure_reason": "diverged: t = 3.2500 s: the vehicle left the map",
    }
    assert bench.flight_seconds(diverged, 24.5) == 3.25
    failed = {
        "outcome": "failed",
        "final_error_m": None,
        "failure_reason": "simulation error: failed at t = 1.5e+01 s (runge_kutta3, "
        "accuracy 0.0001): step size",
    }
    assert bench.flight_seconds(failed, 24.5) == 15.0
    for outcome in ("no_path", "invalid_config"):
        assert (
            bench.flight_seconds(
                {"outcome": outcome, "final_error_m": None, "failure_reason": outcome}, 24.5
            )
            == 0.0
        )
    # A recorded simulated time wins over the plan.
    assert bench.flight_seconds({**finished, "simulated_time_s": "7.5"}, 24.5) == 7.5


def test_peer_reference_is_rest_to_rest():
    bench = load_bench()
    duration = 8.0
    p, v, a = bench.quintic_reference([0.0, 2.0, 4.0, 6.0], duration)
    start, goal = bench.START, bench.START + bench.WAYPOINT
    assert p[0] == pytest.approx(start) and p[2] == pytest.approx(goal)
    assert p[3] == pytest.approx(goal)
    # Halfway up the rise (t = 2 s of 4 s): half the way, peak speed 15/8 * distance / rise.
    assert p[1] == pytest.approx((start + goal) / 2)
    assert v[1] == pytest.approx(15 / 8 * bench.WAYPOINT / 4.0)
    for k in (0, 2, 3):
        assert v[k] == pytest.approx([0, 0, 0], abs=1e-12)
        assert a[k] == pytest.approx([0, 0, 0], abs=1e-12)


@pytest.mark.slow
def test_quick_run_measures_every_backend(tmp_path):
    from quad_drake.campaign.cli import campaign_file
    from quad_drake.campaign.config import load_campaign
    from quad_drake.campaign.draw import draw_scenario, run_seed
    from quad_drake.kinds import BACKENDS
    from quad_drake.mission import fly

    out = tmp_path / "bench.json"
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--no-peers", "--json", str(out)],
        cwd=tmp_path,
        env=dict(os.environ, MPLBACKEND="Agg"),
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr
    result = json.loads(out.read_text())
    campaign = result["current"]["campaign"]
    assert {e["backend"] for e in campaign} == set(BACKENDS)
    measured = [e for e in campaign if "skipped" not in e]
    assert measured, campaign
    for e in measured:
        assert e["missions"] == 2 and e["workers"] == 1
        assert e["vehicle_seconds"] == pytest.approx(math.fsum(e["flight_seconds"]))
        # Its table row: missions per minute and vehicle-seconds per wall second.
        row = next(
            line
            for line in proc.stdout.splitlines()
            if line.startswith(f"| this revision | {e['backend']} | 1 |")
        )
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert float(cells[5]) == pytest.approx(120 / e["wall"], abs=0.05)
        assert float(cells[7]) == pytest.approx(e["vehicle_seconds"] / e["wall"], abs=0.05)
    # The simulated seconds of run 0 are those its flight reaches (the backend and the
    # sensor noise change neither the plan nor the end time).
    base = load_campaign(campaign_file("campaign_lag_limited"))
    scenario = draw_scenario(base.config, base.scenario, run_seed(base.config.seed, 0))
    scenario.sensor_noise = type(scenario.sensor_noise)()
    scenario.backend = "fused"
    flown = fly(scenario).metrics["simulated_time_s"]
    assert measured[0]["flight_seconds"][0] == pytest.approx(flown, rel=1e-9)
    paper = result["current"]["paper"]
    assert {e["backend"] for e in paper["backends"]} == set(BACKENDS)
    assert all(e["wall"] > 0 for e in paper["backends"] if "skipped" not in e)
    assert result["cpp"]["steps"] > 0
