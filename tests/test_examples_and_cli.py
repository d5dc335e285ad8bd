"""Every example runs as a script, and the CLI commands work end to end."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, MPLBACKEND="Agg")


def run(args, cwd, timeout=900):
    proc = subprocess.run(
        [sys.executable, *args], cwd=cwd, env=ENV, capture_output=True, text=True, timeout=timeout
    )
    assert proc.returncode == 0, f"{args} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


@pytest.mark.slow
@pytest.mark.parametrize(
    "example,args,expected",
    [
        (
            "paper_forest.py",
            ["--quick"],
            ["mission_diagram.dot", "fig5_position.png", "metrics.json"],
        ),
        ("hover_linearization.py", [], []),
        ("step_responses.py", ["--quick"], ["step_x.png", "step_yaw.png", "attitude_tracking.png"]),
        ("render_diagrams.py", [], ["mission_diagram.dot", "controller_diagram.dot"]),
        ("compare_controllers.py", ["--quick"], []),
        ("flight_envelope.py", ["--quick", "--workers", "1"], []),
        ("disturbance_cases.py", ["--quick"], []),
        ("vehicle_models.py", ["--quick"], []),
        ("airframe_missions.py", ["--no-envelope"], []),
        ("real_conditions.py", ["--quick"], []),
        (
            "online_comparison.py",
            ["--quick", "--workers", "1"],
            ["runs.csv", "summary.md", "online_comparison.png"],
        ),
    ],
)
def test_example_runs(tmp_path, example, args, expected):
    out = tmp_path / "out"
    takes_out = example not in (
        "hover_linearization.py",
        "compare_controllers.py",
        "flight_envelope.py",
        "disturbance_cases.py",
        "vehicle_models.py",
        "airframe_missions.py",
        "real_conditions.py",
    )
    extra = ["--out", str(out)] if takes_out else []
    stdout = run([str(ROOT / "examples" / example), *args, *extra], cwd=tmp_path)
    for name in expected:
        assert (out / name).stat().st_size > 0, name
    if example in ("vehicle_models.py", "airframe_missions.py", "real_conditions.py"):
        # The header and a row per flight: 2 winds x 2 plants x aero off/on; 4 airframes;
        # 2 conditions.
        rows = [line for line in stdout.splitlines() if line.startswith("| ")]
        count = {"vehicle_models.py": 8, "airframe_missions.py": 4, "real_conditions.py": 2}
        assert len(rows) == 1 + count[example], stdout
        assert "(collision)" not in stdout
    if example == "hover_linearization.py":
        assert "controllability rank 12 of 12" in stdout
        assert "(stable)" in stdout and "NOT stable" not in stdout


@pytest.mark.slow
def test_compare_pipelines_quick(tmp_path):
    """compare_pipelines --quick: every pipeline flies the paper forest mission (planned
    by its own planner and trajectory, flown by its own controller) without collision; the
    pass-through trajectories are faster than the rest-to-rest quintics; the tuned gains
    track at least as well as the default ones; the table and the JSON agree."""
    out = tmp_path / "cmp"
    stdout = run(
        [str(ROOT / "examples" / "compare_pipelines.py"), "--quick", "--out", str(out)],
        cwd=tmp_path,
        timeout=1800,
    )
    rows = {r["pipeline"]: r["nominal"] for r in json.loads((out / "comparison.json").read_text())}
    table = [line for line in stdout.splitlines() if line.startswith("| ")]
    assert len(rows) == 6 and len(table) == 7  # the header and six rows
    for name, m in rows.items():
        assert not m["collision"] and m["min_clearance_m"] > 0, name
        assert m["final_position_error_m"] < 0.01, name
    paper = rows["grid + quintic + backstepping (paper)"]
    for name in ("grid + min-snap + backstepping", "GCS + backstepping"):
        assert rows[name]["flight_time_s"] < paper["flight_time_s"], name
    # GCS's solve is inside its planning time; min-snap's QPs come after the grid's.
    assert rows["GCS + backstepping"]["trajectory_time_s"] == 0.0
    assert rows["grid + min-snap + backstepping"]["trajectory_time_s"] > 0.0
    assert paper["trajectory_time_s"] == 0.0
    tuned = rows["grid + quintic + backstepping, tuned gains"]
    assert tuned["max_position_error_m"] <= paper["max_position_error_m"]
    assert (out / "comparison.md").read_text().strip() in stdout


@pytest.mark.slow
def test_cli_linearize_open_and_closed_loop(tmp_path):
    out = run(["-m", "quad_drake.cli", "linearize"], cwd=tmp_path)
    assert "controllability rank: 12 of 12" in out
    out = run(["-m", "quad_drake.cli", "linearize", "--closed-loop"], cwd=tmp_path)
    assert "18 states" in out and "(stable)" in out


@pytest.mark.slow
def test_cli_fly_without_replay(tmp_path):
    scenario = tmp_path / "short.yaml"
    src = (ROOT / "quad_drake" / "scenarios" / "paper_forest.yaml").read_text()
    scenario.write_text(src + "hold_time: 0.5\n")
    run(
        [
            "-m",
            "quad_drake.cli",
            "fly",
            str(scenario),
            "--out",
            str(tmp_path / "o"),
            "--no-replay",
            "--integrator",
            "runge_kutta5",
            "--accuracy",
            "1e-4",
            "--paper-faithful",
            "--gains",
            "tuned",
        ],
        cwd=tmp_path,
    )
    metrics = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert metrics["integrator"] == "runge_kutta5" and metrics["accuracy"] == 1e-4
    # --gains replaces the controller block; --paper-faithful still applies to it.
    assert metrics["controller"]["paper_faithful"] is True
    assert not (tmp_path / "o" / "replay.html").exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    "args,message",
    [
        (["fly", "missing.yaml"], "missing.yaml"),
        (["fly", "--integrator", "leapfrog", "--no-replay"], "integration_scheme = 'leapfrog'"),
        (["linearize", "--params", "bad.yaml"], "bad.yaml"),
        (["fly", "--accuracy", "1e-300", "--no-replay"], "simulator.accuracy = 1e-300"),
        (
            ["plan", "--resolution", "0.01"],
            "planner.resolution = 0.01 m gives a 3001 x 2301 x 1201",
        ),
        (["plan", "--resolution", "-1"], "resolution"),
        (
            ["plan", "--planner", "gcs", "--trajectory", "min_snap"],
            "trajectory.kind = 'min_snap' cannot be combined with planner.kind = 'gcs'",
        ),
        (
            ["fly", "--controller", "lqr", "--gains", "tuned", "--no-replay"],
            "--gains sets the backstepping controller, but controller_kind = 'lqr' flies",
        ),
        (["fly", "--gains", "nonexistent.yaml", "--no-replay"], "nonexistent.yaml"),
    ],
)
def test_cli_bad_input_is_a_clear_error(tmp_path, args, message):
    (tmp_path / "bad.yaml").write_text("mass: -1\n")
    proc = subprocess.run(
        [sys.executable, "-m", "quad_drake.cli", *args],
        cwd=tmp_path,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr


@pytest.mark.slow
def test_benchmark_quick(tmp_path):
    """bench_simulation --quick: every configuration runs and the table reaches the README."""
    readme = tmp_path / "README.md"
    readme.write_text(
        "hand-written\n\n<!-- bench_simulation: begin -->\nold\n"
        "<!-- bench_simulation: end -->\n\nafter\n"
    )
    stdout = run(
        [
            str(ROOT / "benchmarks" / "bench_simulation.py"),
            "--quick",
            "--output-dir",
            str(tmp_path),
        ],
        cwd=tmp_path,
        timeout=600,
    )
    text = readme.read_text()
    assert text.startswith("hand-written\n") and text.endswith("\nafter\n")
    assert "\nold\n" not in text
    assert (tmp_path / "work_precision.png").stat().st_size > 0
    errors = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        # The first table's rows (7 columns): method, tolerance, error, ...
        if len(cells) == 7 and cells[0].startswith(("solve_ivp", "Drake modular", "Drake fused")):
            errors[cells[0]] = float(cells[2])
    assert len(errors) == 10, stdout
    # The Python and compiled right-hand sides are the same equations: the same
    # solver at the same tolerance must land on the same solution.
    for method in ("RK23", "RK45", "DOP853", "LSODA"):
        python = errors[f"solve_ivp {method}, Python"]
        compiled = errors[f"solve_ivp {method}, compiled"]
        assert python == pytest.approx(compiled, rel=1e-2, abs=1e-12), method
    # The fused diagram is the modular one, compiled: same steps, same error.
    assert errors["Drake fused, RK3"] == pytest.approx(
        errors["Drake modular, RK3"], rel=1e-2, abs=1e-12
    )
