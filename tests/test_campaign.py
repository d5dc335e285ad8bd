"""Monte Carlo campaigns (quad_drake.campaign): drawing, rows, summary, local and Dask runs.

The campaign tests compare CSV files in every column but wall_time_s, the one
column that necessarily differs between two executions of the same runs.
"""

import csv
import io
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import pytest
import scenario_texts
from cli_helpers import default_sigint
from pydrake.common.yaml import yaml_dump_typed

from quad_drake.campaign import load_campaign, run_campaign, run_seed
from quad_drake.campaign.draw import derived_seed, draw_scenario
from quad_drake.campaign.results import COLUMNS, format_row, parse_row, read_rows
from quad_drake.campaign.runner import CampaignError, RunSpec, judge, run_batch, run_one
from quad_drake.campaign.summary import failure_category, summarize, wilson_interval
from quad_drake.cli import main
from quad_drake.config import ConfigError
from quad_drake.scenario import bundled_scenario_path, load_scenario

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def comparable(path) -> list[list[str]]:
    """The CSV's cells without wall_time_s (header included)."""
    rows = list(csv.reader(io.StringIO(path.read_text())))
    drop = COLUMNS.index("wall_time_s")
    return [r[:drop] + r[drop + 1 :] for r in rows]


def write_campaign(tmp_path, body: str, name="c.yaml"):
    path = tmp_path / name
    path.write_text("scenario: random_forest\nruns: 4\nseed: 1\n" + body)
    return path


# ---- the Wilson score interval -------------------------------------------------------------


def test_wilson_interval_matches_hand_computed_values():
    # 19 of 20, z = 1.959964: p = 0.95, z^2/n = 0.192074,
    # centre = (0.95 + 0.0960365) / 1.192074 = 0.877494,
    # half = 1.644168 * sqrt(0.002375 + 0.0024009) = 0.113625 -> [0.763869, 0.991119].
    lo, hi = wilson_interval(19, 20)
    assert lo == pytest.approx(0.763869, abs=2e-6)
    assert hi == pytest.approx(0.991119, abs=2e-6)
    # 0 of 10: [0, z^2 / (n + z^2)] = [0, 3.841459 / 13.841459].
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0
    assert hi == pytest.approx(3.841459 / 13.841459, rel=1e-6)
    # Symmetry: k successes of n is n - k failures.
    for k in range(0, 21):
        lo, hi = wilson_interval(k, 20)
        lo2, hi2 = wilson_interval(20 - k, 20)
        assert (lo, hi) == pytest.approx((1 - hi2, 1 - lo2), abs=1e-12)
        assert 0 <= lo <= k / 20 <= hi <= 1
    with pytest.raises(ValueError):
        wilson_interval(3, 0)


def test_wilson_interval_covers_95_percent():
    # Exact coverage for n = 200 (binomial pmf summed over the k whose
    # interval contains p); the Wilson interval's is close to nominal there.
    from math import comb

    n = 200
    intervals = [wilson_interval(k, n) for k in range(n + 1)]
    for p in (0.3, 0.5, 0.8):
        coverage = sum(
            comb(n, k) * p**k * (1 - p) ** (n - k)
            for k, (lo, hi) in enumerate(intervals)
            if lo <= p <= hi
        )
        assert 0.93 < coverage < 0.97


# ---- campaign files ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "body, message",
    [
        (
            "variations: [{field: wind.mean_velocty, uniform: {low: 0, high: 1}}]",
            "variations[0]: field path 'wind.mean_velocty': unknown field 'wind.mean_velocty'",
        ),
        (
            "variations: [{field: wind.mean_velocity, uniform: {low: [0, 0], high: 1}}]",
            "variations[0].uniform (wind.mean_velocity).low = [0.0, 0.0]: the field takes a number "
            "or 3 numbers",
        ),
        (
            "variations: [{field: forest.tree_count, normal: {mean: 10, std: 1}}]",
            "an integer field cannot take a normal distribution",
        ),
        (
            "variations: [{field: forest.tree_count, uniform: {low: 10, high: 12.5}}]",
            "an integer field needs integer bounds",
        ),
        (
            "variations: [{field: forest.kind, choice: {values: [random, 3]}}]",
            "variations[0].choice (forest.kind).values[1] = 3: the field takes a string",
        ),
        (
            "variations: [{field: forest.seed, uniform: {low: 0, high: 9}}]",
            "'forest.seed' is a seed, set per run from the campaign seed",
        ),
        (
            "variations: [{field: vehicle.mass, uniform: {low: 2, high: 1}}]",
            "low = 2.0 must be <= high = 1.0",
        ),
        (
            "variations: [{field: vehicle.mass}]",
            "give exactly one of uniform, normal, choice, value (got none)",
        ),
        (
            "variations: [{field: motor.time_constant, value: [1, 2]}]",
            "variations[0].value (motor.time_constant) = [1.0, 2.0]: the field takes a number",
        ),
        ("variations: [{field: world, choice: {values: [1]}}]", "only numbers, vectors"),
        ("keep_seeds: [forest.sed]", "keep_seeds[0] = 'forest.sed': not a seed field"),
        (
            "variations: [{field: vehicle.mass, uniform: {lo: 1, high: 2}}]",
            "unknown field 'variations[0].uniform.lo'",
        ),
        (
            "copy: [{field: controler, scenario: paper_forest_motor_lag}]",
            "copy[0]: field path 'controler': unknown field 'controler'",
        ),
        (
            "copy: [{field: controller, scenario: nowhere}]",
            "copy[0].scenario = 'nowhere': no bundled scenario 'nowhere'",
        ),
    ],
)
def test_bad_campaign_files_name_the_file_and_the_entry(tmp_path, body, message):
    path = write_campaign(tmp_path, body + "\n")
    with pytest.raises(ConfigError) as e:
        load_campaign(path)
    assert str(path) in str(e.value)
    assert message in str(e.value)


def test_a_missing_base_scenario_is_named(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("scenario: no_such_forest\n")
    with pytest.raises(ConfigError, match="scenario = 'no_such_forest'"):
        load_campaign(path)


# ---- drawing runs ----------------------------------------------------------------------------

DRAW = """
variations:
  - field: model_error.mass
    uniform: {low: 0.95, high: 1.05}
  - field: wind.gusts.intensity
    uniform: {low: [0.5, 0.5, 0.2], high: [1.0, 1.0, 0.4]}
  - field: wind.mean_velocity
    normal: {mean: [1.0, 0.0, 0.0], std: 0.5}
  - field: forest.tree_count
    uniform: {low: 10, high: 12}
  - field: plant_model
    choice: {values: [newton_euler, paper], weights: [3, 1]}
  - field: sensor_noise.position_std
    value: 2e-3
"""


def test_drawing_is_a_pure_function_of_the_run_seed(tmp_path):
    campaign = load_campaign(write_campaign(tmp_path, DRAW))
    base_text = yaml_dump_typed(campaign.scenario)
    # The documented derivation of the run seed.
    assert run_seed(1, 3) == int(np.random.SeedSequence([1, 3]).generate_state(1, np.uint64)[0])
    seeds = [run_seed(1, i) for i in range(200)]
    assert len(set(seeds)) == 200
    a = draw_scenario(campaign.config, campaign.scenario, seeds[3])
    b = draw_scenario(campaign.config, campaign.scenario, seeds[3])
    assert yaml_dump_typed(a) == yaml_dump_typed(b)
    assert yaml_dump_typed(campaign.scenario) == base_text  # the base is not changed
    # Every seed field is set from the run seed: the forest, the gusts, the sensor noise.
    for path, value in (
        ("forest.seed", a.forest.seed),
        ("wind.gusts.seed", a.wind.gusts.seed),
        ("sensor_noise.seed", a.sensor_noise.seed),
    ):
        expected = int(
            np.random.SeedSequence(
                seeds[3], spawn_key=(1, zlib.crc32(path.encode()))
            ).generate_state(1, np.uint32)[0]
        )
        assert value == expected == derived_seed(seeds[3], path)
    assert len({a.forest.seed, a.wind.gusts.seed, a.sensor_noise.seed}) == 3
    c = draw_scenario(campaign.config, campaign.scenario, seeds[4])
    assert c.forest.seed != a.forest.seed and c.vehicle == a.vehicle
    assert c.model_error.mass != a.model_error.mass
    # keep_seeds leaves a seed as in the base scenario.
    kept = load_campaign(write_campaign(tmp_path, DRAW + "keep_seeds: [forest.seed]\n", "k.yaml"))
    d = draw_scenario(kept.config, kept.scenario, seeds[3])
    assert d.forest.seed == campaign.scenario.forest.seed
    assert d.wind.gusts.seed == a.wind.gusts.seed and d.model_error.mass == a.model_error.mass
    # Each field has its own stream: dropping a variation changes no other draw.
    fewer = load_campaign(
        write_campaign(
            tmp_path,
            DRAW.replace(
                "  - field: wind.mean_velocity\n    normal: {mean: [1.0, 0.0, 0.0], std: 0.5}\n", ""
            ),
            "f.yaml",
        )
    )
    e = draw_scenario(fewer.config, fewer.scenario, seeds[3])
    assert e.wind.mean_velocity == campaign.scenario.wind.mean_velocity
    assert (e.model_error.mass, e.wind.gusts.intensity, e.forest.tree_count) == (
        a.model_error.mass,
        a.wind.gusts.intensity,
        a.forest.tree_count,
    )


@pytest.mark.slow
def test_drawn_values_follow_their_distributions(tmp_path):
    campaign = load_campaign(write_campaign(tmp_path, DRAW))
    draws = [draw_scenario(campaign.config, campaign.scenario, run_seed(7, i)) for i in range(600)]
    mass = np.array([s.model_error.mass for s in draws])
    assert mass.min() >= 0.95 and mass.max() <= 1.05
    # Uniform on [0.95, 1.05]: mean 1, std 0.1 / sqrt(12); 5-sigma bounds on the sample mean.
    assert abs(mass.mean() - 1.0) < 5 * 0.1 / math.sqrt(12 * 600)
    gusts = np.array([s.wind.gusts.intensity for s in draws])
    assert np.all(gusts >= [0.5, 0.5, 0.2]) and np.all(gusts <= [1.0, 1.0, 0.4])
    assert abs(np.corrcoef(gusts[:, 0], gusts[:, 1])[0, 1]) < 0.2  # independent components
    wind = np.array([s.wind.mean_velocity for s in draws])
    np.testing.assert_allclose(wind.mean(axis=0), [1.0, 0.0, 0.0], atol=5 * 0.5 / math.sqrt(600))
    np.testing.assert_allclose(wind.std(axis=0), 0.5, rtol=0.15)
    counts = np.bincount([s.forest.tree_count for s in draws], minlength=13)[10:]
    assert counts.sum() == 600 and np.all(np.abs(counts - 200) < 5 * math.sqrt(600 * 2 / 9))
    assert all(s.sensor_noise.position_std == 0.002 for s in draws)
    paper = sum(s.plant_model == "paper" for s in draws)
    assert abs(paper - 150) < 5 * math.sqrt(600 * 0.25 * 0.75)


# ---- rows ---------------------------------------------------------------------------------------


def test_rows_round_trip_exactly_and_a_partial_last_line_is_dropped(tmp_path):
    row = dict(
        run=3,
        seed=2**64 - 1,
        outcome="failed",
        success=False,
        collision=None,
        min_clearance_m=0.1 + 0.2,
        max_error_m=np.float64(1e-300),
        final_error_m=1 / 3,
        max_tilt_deg=5.0,
        saturation_time_s=0.0,
        wall_time_s=2.5,
        flight_time_s=12.5,
        flight_time_ratio=None,
        replans=7,
        replan_time_p99_s=0.0125,
        failure_reason='error: ValueError: "a, b"\nline two',
    )
    line = format_row(row)
    assert line.count("\n") == 1
    back = parse_row(line)
    assert back == {**row, "failure_reason": 'error: ValueError: "a, b" line two'}
    assert repr(back["min_clearance_m"]) == "0.30000000000000004"
    path = tmp_path / "runs.csv"
    header = ",".join(COLUMNS) + "\n"
    path.write_text(header + line + format_row({**row, "run": 5})[:-7])
    assert list(read_rows(path)) == [3]
    path.write_text("x,y\n" + line)
    with pytest.raises(ConfigError, match="not a campaign CSV"):
        read_rows(path)


def _metrics(**changes):
    m = {
        "collision": False,
        "min_clearance_m": 0.2,
        "max_tilt_deg": 10.0,
        "max_position_error_m": 0.05,
        "final_position_error_m": 0.004,
    }
    m.update(changes)
    return m


def test_judge_applies_each_criterion():
    from quad_drake.campaign.config import SuccessCriteria

    c = SuccessCriteria(
        max_final_error_m=0.01, min_clearance_m=0.1, max_tilt_deg=20.0, max_tracking_error_m=0.08
    )
    assert judge(_metrics(), c) == (True, "")
    assert judge(_metrics(collision=True, min_clearance_m=-0.1), c) == (False, "collision")
    assert judge(_metrics(min_clearance_m=0.05), c)[1] == "clearance (0.05 m < 0.1 m)"
    assert judge(_metrics(max_tilt_deg=25.0), c)[1] == "tilt limit (25 deg > 20 deg)"
    assert judge(_metrics(max_position_error_m=0.1), c)[1] == "tracking error limit (10 cm > 8 cm)"
    assert judge(_metrics(final_position_error_m=0.0123), c)[1] == "not converged (1.23 cm)"
    assert judge(_metrics(min_clearance_m=None), c) == (True, "")  # a world without obstacles
    assert failure_category("not converged (1.23 cm)") == "not converged"
    assert failure_category("diverged: t = 2.9 s: the vehicle left the box") == "diverged"


def test_run_one_classifies_every_way_a_run_can_end(tmp_path, monkeypatch):
    from quad_drake import mission
    from quad_drake.simulation import SimulationDiverged, SimulationStalled

    # A wall of boxes across the map: the planner finds no path.
    wall = tmp_path / "wall.yaml"
    wall.write_text(scenario_texts.WALL + "planner: {resolution: 0.25}\n")
    path = tmp_path / "c.yaml"
    path.write_text("scenario: wall.yaml\n")
    campaign = load_campaign(path)
    spec = RunSpec(config=campaign.config, scenario_yaml=yaml_dump_typed(campaign.scenario))
    row = run_one(spec, 0)
    assert row["failure_reason"] == "no_path" and row["success"] is False
    assert row["collision"] is None and row["final_error_m"] is None
    assert row["seed"] == run_seed(campaign.config.seed, 0) and row["wall_time_s"] > 0
    path.write_text("scenario: wall.yaml\nvariations: [{field: vehicle.mass, value: -1.0}]\n")
    bad = load_campaign(path)
    bad_spec = RunSpec(config=bad.config, scenario_yaml=yaml_dump_typed(bad.scenario))
    assert run_one(bad_spec, 0)["failure_reason"].startswith("invalid scenario: vehicle")

    logs = None
    for error, reason in (
        (
            SimulationDiverged("simulation diverged at t = 2.9 s: the vehicle left", logs),
            "diverged: t = 2.9 s: the vehicle left",
        ),
        (
            SimulationStalled("simulation stalled at t = 1.0 s: 100 steps", logs),
            "stalled: t = 1.0 s: 100 steps",
        ),
        (RuntimeError("boom\nand more"), "error: RuntimeError: boom and more"),
    ):

        def fail(scenario, error=error):
            raise error

        monkeypatch.setattr(mission, "fly", fail)
        assert parse_row(format_row(run_one(spec, 1)))["failure_reason"] == reason


def test_summary_counts_and_excludes_forests_without_a_path():
    def row(run, success, reason, final=0.001):
        outcome = "ok" if success else "no_path" if reason == "no_path" else "failed"
        return dict(
            run=run,
            seed=run,
            outcome=outcome,
            success=success,
            collision=None if reason == "no_path" else reason == "collision",
            min_clearance_m=None if reason == "no_path" else 0.2,
            max_error_m=0.01,
            final_error_m=None if reason == "no_path" else final,
            max_tilt_deg=5.0,
            saturation_time_s=0.0,
            wall_time_s=1.0,
            failure_reason=reason,
        )

    rows = [row(i, True, "") for i in range(17)] + [
        row(17, False, "no_path"),
        row(18, False, "not converged (2 cm)", final=0.02),
        row(19, False, "collision"),
    ]
    s = summarize(rows)
    assert (s["runs"], s["no_path"], s["flown"], s["successes"]) == (20, 1, 19, 17)
    assert s["success_rate"] == pytest.approx(17 / 19)
    assert s["success_rate_wilson_95"] == pytest.approx(list(wilson_interval(17, 19)))
    assert s["collisions"] == 1
    assert s["failure_reasons"] == {"no_path": 1, "not converged": 1, "collision": 1}
    assert s["worst_failure"]["run"] == 18
    assert s["metrics"]["final_error_m"]["max"] == 0.02
    assert s["metrics"]["final_error_m"]["n"] == 19


# ---- a campaign of 20 seeded random forests, locally and through Dask --------------------

# The lag-limited campaign: it flies on the batched fast path, which the machinery tests
# here (batches, resume, Dask) exercise; the realistic one is tests/test_realistic_campaign.py's.
CAMPAIGN = bundled_scenario_path("campaign_lag_limited")
RUNS = 20


BATCH = 8  # runs per batch in the tests' campaigns: three batches of 8, 8 and 4


@pytest.fixture(scope="module")
def local_campaign(tmp_path_factory):
    """The bundled campaign's first 20 runs (seed 0) in 2 spawned worker processes."""
    out = tmp_path_factory.mktemp("local")
    campaign = load_campaign(CAMPAIGN).with_overrides(runs=RUNS)
    campaign.config.batch_size = BATCH
    return campaign, run_campaign(campaign, out, workers=2), out


@pytest.mark.slow
def test_random_forest_campaign_succeeds_without_collisions(local_campaign):
    campaign, result, out = local_campaign
    rows = result.rows
    assert [r["run"] for r in rows] == list(range(RUNS))
    assert [r["seed"] for r in rows] == [run_seed(0, i) for i in range(RUNS)]
    flown = [r for r in rows if r["failure_reason"] != "no_path"]
    assert len(flown) >= RUNS // 2  # the rate below is not over a handful of runs
    assert all(r["collision"] is False for r in flown)
    successes = sum(r["success"] for r in flown)
    assert successes >= 0.95 * len(flown), [r["failure_reason"] for r in flown]
    summary = json.loads((out / "summary.json").read_text())
    assert summary == result.summary
    assert summary["success_rate"] == successes / len(flown)
    assert summary["success_rate_wilson_95"] == pytest.approx(
        list(wilson_interval(successes, len(flown)))
    )
    assert (out / "histograms.png").read_bytes().startswith(PNG_SIGNATURE)
    # Every run really has its own forest, gusts and noise, a mass error and the motor lag.
    lag = load_campaign(CAMPAIGN).scenario
    drawn = [draw_scenario(campaign.config, campaign.scenario, r["seed"]) for r in rows]
    assert len({s.forest.seed for s in drawn}) == len({s.wind.gusts.seed for s in drawn}) == RUNS
    assert len({s.sensor_noise.seed for s in drawn}) == RUNS
    for s in drawn:
        assert s.forest.kind == "random" and 15 <= s.forest.tree_count <= 30
        assert 0.95 <= s.model_error.mass <= 1.05 and s.model_error.mass != 1.0
        assert min(s.wind.gusts.intensity) >= 0.25 and s.sensor_noise.is_active
        assert s.motor.time_constant == 0.1196 and s.controller == lag.controller


@pytest.mark.slow
def test_a_row_is_reproduced_by_its_batch_and_by_flying_its_seed_alone(local_campaign):
    """Flying a row's batch again gives the row exactly; flying its seed alone
    (mission.fly) gives it within the integration tolerance (accuracy 1e-4: the batch's
    steps are the union of its missions', so its integration is at least as fine)."""
    from quad_drake.mission import fly

    campaign, result, _ = local_campaign
    worst = max(
        (r for r in result.rows if r["final_error_m"] is not None), key=lambda r: r["final_error_m"]
    )
    first = worst["run"] - worst["run"] % BATCH
    spec = RunSpec(config=campaign.config, scenario_yaml=campaign.scenario_yaml())
    again = {r["run"]: r for r in run_batch(spec, list(range(first, min(first + BATCH, RUNS))))}
    for key in ("max_error_m", "final_error_m", "min_clearance_m", "max_tilt_deg", "outcome"):
        assert again[worst["run"]][key] == worst[key], key
    alone = fly(draw_scenario(campaign.config, campaign.scenario, worst["seed"])).metrics
    assert worst["max_error_m"] == pytest.approx(alone["max_position_error_m"], abs=1e-5)
    assert worst["final_error_m"] == pytest.approx(alone["final_position_error_m"], abs=1e-5)
    assert worst["min_clearance_m"] == pytest.approx(alone["min_clearance_m"], abs=1e-5)
    assert worst["max_tilt_deg"] == pytest.approx(alone["max_tilt_deg"], abs=1e-3)


@pytest.mark.slow
def test_the_same_seeds_give_the_same_csv_through_dask(local_campaign, tmp_path):
    import distributed  # the dev extra installs it: CI tests this path

    campaign, _, out = local_campaign
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        result = run_campaign(campaign, tmp_path, scheduler=cluster.scheduler_address)
    assert comparable(tmp_path / "runs.csv") == comparable(out / "runs.csv")
    assert (
        result.summary["success_rate"]
        == json.loads((out / "summary.json").read_text())["success_rate"]
    )


def _start_campaign(args):
    """The CLI in a session of its own, so that SIGINT can go to its whole process group
    (as a terminal sends Ctrl-C)."""
    return subprocess.Popen(
        [sys.executable, "-m", "quad_drake.cli", *args],
        start_new_session=True,
        preexec_fn=default_sigint,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_until(process, condition, hang_guard_s=600):
    """Polls condition() while the campaign runs (no clock in the condition itself)."""
    deadline = time.monotonic() + hang_guard_s
    while not condition():
        assert process.poll() is None, "the campaign ended before it could be interrupted"
        assert time.monotonic() < deadline, f"no progress in {hang_guard_s} s: a hang"
        time.sleep(0.005)


def _proc(pid, name):
    try:
        return Path(f"/proc/{pid}/{name}").read_bytes().decode("utf-8", "replace")
    except (FileNotFoundError, ProcessLookupError):
        return None


def _workers(pid) -> list[int]:
    """The campaign's worker processes: children of pid spawned by multiprocessing (not
    its resource tracker)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            stat, cmdline = _proc(entry.name, "stat"), _proc(entry.name, "cmdline")
            if (
                stat
                and cmdline
                and int(stat.rsplit(")", 1)[1].split()[1]) == pid
                and "--multiprocessing-fork" in cmdline
            ):
                found.append(int(entry.name))
    return found


def _status_mask(pid, field) -> int:
    status = _proc(pid, "status") or ""
    match = re.search(rf"^{field}:\s*([0-9a-f]+)$", status, re.MULTILINE)
    return int(match[1], 16) if match else 0


def _bit(signum) -> int:
    return 1 << (signum - 1)


def _gone_or_dying(pid) -> bool:
    """Exited, or a fatal signal is on its way (Linux: a process sent SIGTERM has SIGKILL
    pending on its threads until it exits, then is flagged exiting, then a zombie)."""
    stat = _proc(pid, "stat")
    if stat is None:
        return True
    fields = stat.rsplit(")", 1)[1].split()
    exiting = int(fields[6]) & 0x4  # PF_EXITING
    pending = _status_mask(pid, "SigPnd") | _status_mask(pid, "ShdPnd")
    return (
        fields[0] in ("Z", "X")
        or bool(exiting)
        or bool(pending & (_bit(signal.SIGKILL) | _bit(signal.SIGTERM)))
    )


def _interrupt_lines(process):
    """SIGINT to the campaign's process group; returns its stderr lines after the header
    (the one it prints on start)."""
    os.killpg(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=600)  # a hang guard only
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr, stderr
    lines = stderr.strip().splitlines()
    assert lines[0].startswith("campaign "), stderr
    return lines[1:]


@pytest.mark.slow
def test_interrupt_and_resume_give_the_same_csv_as_one_run(tmp_path, capsys):
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) once the first row is
    in runs.csv, then --resume, against one uninterrupted run of the same command line."""
    args = [
        "campaign",
        str(CAMPAIGN),
        "--runs",
        "4",
        "--batch-size",
        "2",
        "--workers",
        "2",
        "--no-progress",
    ]
    one = tmp_path / "one"
    assert main(args + ["--out", str(one)]) == 0
    printed = capsys.readouterr().out
    assert "success" in printed and "95 % Wilson interval" in printed
    for name in ("runs.csv", "campaign.json", "summary.json", "histograms.png"):
        assert (one / name).stat().st_size > 0

    cut = tmp_path / "cut"
    process = _start_campaign(args + ["--out", str(cut)])
    _wait_until(process, lambda: len(read_rows(cut / "runs.csv")) >= 1)
    workers = _workers(process.pid)
    assert len(workers) == 2
    lines = _interrupt_lines(process)
    # The busy workers were stopped with the campaign, not left to finish their flights.
    assert all(_gone_or_dying(pid) for pid in workers)
    finished = len(read_rows(cut / "runs.csv"))
    assert len(lines) == 1, lines
    if finished < 4:  # the signal landed while runs were in progress: the count is the file's
        assert lines[0].startswith(
            f"quad-drake campaign: interrupted: {finished} of 4 runs "
            f"are in {cut / 'runs.csv'}; finish with: "
        ), lines
        assert lines[0].endswith("--resume --batch-size 2 --workers 2"), lines
    else:  # after the last row, while the summary was written
        assert lines[0].startswith("quad-drake campaign: interrupted"), lines

    assert main(args + ["--out", str(cut), "--resume"]) == 0
    assert comparable(cut / "runs.csv") == comparable(one / "runs.csv")


@pytest.mark.slow
def test_ctrl_c_while_the_workers_start_is_one_line(tmp_path):
    """SIGINT to the process group as soon as both workers' Python is up (it has set what
    SIGINT does) and the parent handles SIGINT again: the workers are still importing, and
    only the parent reports."""
    out = tmp_path / "cut"
    process = _start_campaign(
        [
            "campaign",
            str(CAMPAIGN),
            "--runs",
            "4",
            "--batch-size",
            "2",
            "--workers",
            "2",
            "--no-progress",
            "--out",
            str(out),
        ]
    )

    def sigint_set(pid):  # caught (a KeyboardInterrupt handler) or ignored
        return (_status_mask(pid, "SigCgt") | _status_mask(pid, "SigIgn")) & _bit(signal.SIGINT)

    def started():
        workers = _workers(process.pid)
        return (
            len(workers) == 2
            and all(sigint_set(pid) for pid in workers)
            and not _status_mask(process.pid, "SigIgn") & _bit(signal.SIGINT)
        )

    _wait_until(process, started)
    workers = _workers(process.pid)
    for pid in workers:  # born ignoring it: never a KeyboardInterrupt while they import
        assert not _status_mask(pid, "SigCgt") & _bit(signal.SIGINT), pid
    lines = _interrupt_lines(process)
    assert lines == [
        f"quad-drake campaign: interrupted: 0 of 4 runs are in {out / 'runs.csv'}; "
        f"finish with: quad-drake campaign {CAMPAIGN} --runs 4 --seed 0 --out {out} "
        f"--resume --batch-size 2 --workers 2"
    ], lines
    assert all(_gone_or_dying(pid) for pid in workers)
    assert read_rows(out / "runs.csv") == {}


@pytest.mark.slow
def test_resume_refuses_another_campaign_and_a_rerun_refuses_to_overwrite(local_campaign, capsys):
    _, _, out = local_campaign
    batch = ["--batch-size", str(BATCH)]
    assert (
        main(["campaign", str(CAMPAIGN), "--runs", "21", *batch, "--out", str(out), "--resume"])
        == 2
    )
    assert "holds another campaign (runs 20 there, 21 here)" in capsys.readouterr().err
    assert main(["campaign", str(CAMPAIGN), "--runs", "20", "--out", str(out), "--resume"]) == 2
    assert "holds another campaign (batch_size 8 there, 32 here)" in capsys.readouterr().err
    assert main(["campaign", str(CAMPAIGN), "--runs", "20", *batch, "--out", str(out)]) == 2
    assert "already holds a campaign: add --resume" in capsys.readouterr().err
    # Resuming a finished campaign runs nothing and leaves its rows as they are.
    before = (out / "runs.csv").read_bytes()
    assert (
        main(
            [
                "campaign",
                str(CAMPAIGN),
                "--runs",
                "20",
                *batch,
                "--out",
                str(out),
                "--resume",
                "--no-progress",
            ]
        )
        == 0
    )
    assert (out / "runs.csv").read_bytes() == before


def test_write_scenario_gives_the_run_to_fly_again(tmp_path, capsys):
    assert (
        main(
            [
                "campaign",
                str(CAMPAIGN),
                "--seed",
                "5",
                "--out",
                str(tmp_path),
                "--write-scenario",
                "3",
            ]
        )
        == 0
    )
    path = tmp_path / "run_3.yaml"
    assert capsys.readouterr().out.strip() == str(path)
    campaign = load_campaign(CAMPAIGN)
    drawn = draw_scenario(campaign.config, campaign.scenario, run_seed(5, 3))
    assert yaml_dump_typed(load_scenario(path)) == yaml_dump_typed(drawn)


def test_without_dask_the_scheduler_option_says_what_to_install(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    out = tmp_path / "out"
    assert (
        main(["campaign", str(CAMPAIGN), "--out", str(out), "--scheduler", "tcp://127.0.0.1:1"])
        == 2
    )
    assert "pip install 'quad-drake[dask]'" in capsys.readouterr().err
    assert not out.exists()
    with pytest.raises(CampaignError, match="not installed"):
        run_campaign(load_campaign(CAMPAIGN), out, scheduler="tcp://127.0.0.1:1")


def test_a_bad_campaign_file_is_one_line_naming_it(tmp_path, capsys):
    path = write_campaign(tmp_path, "variations: [{field: wind.gust.intensity, value: 1}]\n")
    assert main(["campaign", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"quad-drake campaign: error: {path}: variations[0]")
    assert "unknown field 'wind.gust'" in err and "\n" not in err
