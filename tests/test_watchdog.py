"""Stiff or diverging loops end early with a clear error."""

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from quad_drake.controller import BacksteppingGains
from quad_drake.simulation import (
    SimulationStalled,
    Watchdog,
    add_tracking_loop,
    constant_reference,
    simulate,
)

ROOT = Path(__file__).resolve().parents[1]
STIFF = {f"c{i}": 1e6 for i in range(1, 13)}


def test_stiff_gains_stop_the_simulation_with_the_logs_kept():
    """Gains of 1e6 trip the step-count test within one window of steps, a verdict that is
    the same on any machine (the wall-time test, 5 min late, only guards against a hang)."""
    watchdog = Watchdog(grace_wall_time=300.0)
    b = DiagramBuilder()
    loop = add_tracking_loop(
        b, trajectory=constant_reference([0.5, 0.0, 1.0], 10.0), gains=BacksteppingGains(**STIFF)
    )
    diagram = b.Build()
    x0 = np.zeros(12)
    x0[:3] = (0.0, 0.0, 1.0)
    with pytest.raises(SimulationStalled, match="too high for the integrator") as info:
        simulate(diagram, loop, duration=10.0, initial_state=x0, watchdog=watchdog)
    assert f"{watchdog.step_window} steps advanced the simulation by" in str(info.value)
    # One window of steps, each shorter than 1 / max_steps_per_sim_second on average.
    stopped = float(re.search(r"stalled at t = ([0-9.]+) s", str(info.value))[1])
    assert stopped < watchdog.step_window / watchdog.max_steps_per_sim_second
    assert len(info.value.logs.time) >= 1
    assert info.value.logs.state.shape[0] == 12


def test_the_watchdog_leaves_a_normal_run_alone():
    """A healthy 1 m step under a strict watchdog (no grace time) still finishes."""
    b = DiagramBuilder()
    loop = add_tracking_loop(b, trajectory=constant_reference([1.0, 0.0, 1.0], 3.0))
    diagram = b.Build()
    x0 = np.zeros(12)
    x0[2] = 1.0
    logs, stats = simulate(
        diagram,
        loop,
        duration=3.0,
        initial_state=x0,
        watchdog=Watchdog(grace_wall_time=0.0, window_wall_time=0.5),
    )
    assert logs.time[-1] == pytest.approx(3.0)


@pytest.mark.slow
def test_cli_fly_with_gains_of_1e6_ends_in_one_line_early_in_the_flight(tmp_path):
    """The default watchdog stops the stiff loop within one window of integrator steps of
    the start (whichever of its tests trips first), with one error line."""
    scenario = tmp_path / "stiff.yaml"
    scenario.write_text(
        "world: {}\ncontroller: {" + ", ".join(f"{k}: 1.0e6" for k in STIFF) + "}\n"
    )
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "quad_drake.cli",
            "fly",
            str(scenario),
            "--no-replay",
            "--out",
            str(tmp_path / "out"),
        ],
        cwd=tmp_path,
        env=dict(os.environ, MPLBACKEND="Agg"),
        capture_output=True,
        text=True,
        timeout=600,
    )  # a hang guard only
    assert proc.returncode == 3, proc.stderr
    errors = [line for line in proc.stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and "too high for the integrator" in errors[0], proc.stderr
    assert "Traceback" not in proc.stderr
    stopped = float(re.search(r"stalled at t = ([0-9.]+) s", errors[0])[1])
    assert stopped < Watchdog.step_window / Watchdog.max_steps_per_sim_second, errors[0]


@pytest.mark.slow
@pytest.mark.parametrize(
    "gains_yaml,message",
    [
        # A position loop faster than the attitude loop: the cascade is unstable.
        (
            "c7: 100\nc8: 100\nc9: 100\nc10: 100\nc11: 100\nc12: 100\n",
            "the closed loop is unstable at hover: eigenvalue",
        ),
        ("c1: 1.0e6\nc2: 1.0e6\nc9: 1.0e6\n", "the closed loop is unstable at hover"),
        # A floor on g + Uz above g: hover thrust is never commanded.
        (
            "min_vertical_acceleration: 12.0\n",
            "is not an equilibrium of the closed loop: d/dt zdot",
        ),
    ],
)
def test_cli_linearize_closed_loop_reports_bad_loops_in_one_line(tmp_path, gains_yaml, message):
    (tmp_path / "gains.yaml").write_text(gains_yaml)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "quad_drake.cli",
            "linearize",
            "--closed-loop",
            "--gains",
            "gains.yaml",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode in (2, 3), proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    errors = proc.stderr.strip().splitlines()
    assert len(errors) == 1 and message in errors[0], proc.stderr
