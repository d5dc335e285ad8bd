"""Hover linearization with Drake's Linearize against the analytic A, B and finite differences."""

import numpy as np
import pytest

from quad_drake import QuadrotorParams, QuadrotorPlant
from quad_drake.analysis import (
    controllability_rank,
    format_matrix,
    format_open_loop_spectrum,
    integrator_chains,
    jordan_blocks_at_zero,
    linearize_plant_at_hover,
    thrust_torque_input_matrix,
)

P = QuadrotorParams()


def analytic_AB(p):
    """equations.md §1.6 in the plant's state order."""
    A = np.zeros((12, 12))
    A[0:6, 6:12] = np.eye(6)
    A[6, 4] = p.gravity  # xdd = +g pitch
    A[7, 3] = -p.gravity  # ydd = -g roll
    B_U = np.zeros((12, 4))
    B_U[8, 0] = 1 / p.mass
    B_U[9, 1] = p.arm_length / p.Ixx
    B_U[10, 2] = p.arm_length / p.Iyy
    B_U[11, 3] = 1 / p.Izz
    wh = p.hover_rotor_speed()
    B_w = B_U @ p.mixing_matrix() @ np.diag([2 * wh] * 4)
    return A, B_U, B_w


@pytest.mark.parametrize("model", ["newton_euler", "paper"])
def test_linearize_matches_analytic(model):
    lin = linearize_plant_at_hover(model=model, position=(1, 2, 3))
    A, B_U, B_w = analytic_AB(P)
    np.testing.assert_allclose(lin.A, A, atol=1e-12)
    np.testing.assert_allclose(lin.B, B_w, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(thrust_torque_input_matrix(lin, P), B_U, rtol=1e-9, atol=1e-9)
    # Spot values printed in equations.md §1.6.
    assert lin.B[8, 0] == pytest.approx(0.02406, abs=1e-5)
    assert lin.B[9, 3] == pytest.approx(0.47511, abs=1e-5)
    assert lin.B[11, 0] == pytest.approx(0.02726, abs=1e-5)


def test_linearize_matches_central_differences():
    lin = linearize_plant_at_hover()
    plant = QuadrotorPlant()
    ctx = plant.CreateDefaultContext()

    def f(x, u):
        ctx.SetContinuousState(x)
        plant.rotor_speeds_input_port.FixValue(ctx, u)
        return plant.EvalTimeDerivatives(ctx).CopyToVector()

    x0, u0 = lin.x0, lin.u0
    A_fd = np.column_stack([(f(x0 + h, u0) - f(x0 - h, u0)) / 2e-6 for h in np.eye(12) * 1e-6])
    B_fd = np.column_stack([(f(x0, u0 + h) - f(x0, u0 - h)) / 2e-4 for h in np.eye(4) * 1e-4])
    np.testing.assert_allclose(lin.A, A_fd, atol=1e-6)
    np.testing.assert_allclose(lin.B, B_fd, atol=1e-6)


def test_controllability_and_open_loop_eigenvalues():
    lin = linearize_plant_at_hover()
    assert lin.controllability_rank() == 12
    np.testing.assert_allclose(lin.eigenvalues, 0, atol=1e-9)  # 12 integrators
    # Remove the roll torque input: roll and y can no longer be driven.
    assert controllability_rank(lin.A, lin.B[:, [0, 2]]) < 12


def test_report_is_labelled():
    lin = linearize_plant_at_hover()
    text = format_matrix(lin.B, lin.state_names, lin.input_names)
    assert text.splitlines()[0].split() == ["omega1", "omega2", "omega3", "omega4"]
    assert text.splitlines()[9].split()[0] == "zdot"


def test_format_matrix_aligns_columns_and_prints_round_off_as_zero():
    M = np.array([[1.887, -2.453e-17, 5e-16], [-2.1e-16, 37.25, -1.968e-14]])
    lines = format_matrix(M, ["zdot", "rolldot"], ["U1", "U2", "U3"]).splitlines()
    assert len({len(line) for line in lines}) == 1, "columns are not aligned"
    cells = [line.split() for line in lines[1:]]
    assert cells == [["zdot", "1.887", "0", "0"], ["rolldot", "0", "37.25", "0"]]
    # Two spaces at least between columns, even for the widest entry.
    assert "  -1.5e+05" in format_matrix(np.array([[-1.5e5, 2.0]]), ["r"], ["a", "b"])


def test_jordan_blocks_of_a_disguised_nilpotent_matrix():
    J = np.zeros((6, 6))
    for i, j in ((0, 1), (1, 2), (3, 4)):  # blocks of sizes 3, 2 and 1
        J[i, j] = 1.0
    T = np.random.default_rng(5).normal(size=(6, 6))
    A = T @ J @ np.linalg.inv(T)
    assert jordan_blocks_at_zero(A) == [3, 2, 1]
    assert jordan_blocks_at_zero(np.zeros((4, 4))) == [1, 1, 1, 1]


def test_open_loop_spectrum_is_the_hover_integrator_chains():
    lin = linearize_plant_at_hover(QuadrotorParams())
    # At hover x is reached from pitch rate through pitch and x velocity (g), y from roll rate.
    assert integrator_chains(lin.A, lin.state_names) == [
        ["rolldot", "roll", "ydot", "y"],
        ["pitchdot", "pitch", "xdot", "x"],
        ["zdot", "z"],
        ["yawdot", "yaw"],
    ]
    text = format_open_loop_spectrum(lin)
    assert "all 12 eigenvalues are 0" in text and "4, 4, 2, 2" in text
    assert "nan" not in text and "inf" not in text


@pytest.mark.slow
def test_cli_linearize_json(tmp_path):
    import json
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "quad_drake.cli", "linearize", "--json"],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
    ).stdout
    data = json.loads(out)
    assert data["jordan_blocks_at_zero"] == [4, 4, 2, 2] and data["controllability_rank"] == 12
    A = np.array(data["A"])
    g = QuadrotorParams().gravity
    assert A[data["states"].index("xdot"), data["states"].index("pitch")] == pytest.approx(g)
    out = subprocess.run(
        [sys.executable, "-m", "quad_drake.cli", "linearize", "--closed-loop", "--json"],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
    ).stdout
    closed = json.loads(out)
    assert closed["stable"] and len(closed["modes"]) == len(closed["states"]) == 18
    assert all(m["real"] < 0 for m in closed["modes"])


@pytest.mark.slow
def test_peer_closed_loop_spectrum_is_the_lqr_design():
    """linearize --closed-loop --controller lqr: the diagram's hover modes are eig(A - B K)
    of the LQR's own design (the augmented plant linearization and Drake's gain)."""
    import json
    import subprocess
    import sys

    from quad_drake.controller.lqr import LqrConfig, design_lqr

    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "quad_drake.cli",
            "linearize",
            "--closed-loop",
            "--controller",
            "lqr",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    data = json.loads(out)
    assert data["controller"] == "lqr" and data["stable"]
    assert data["states"][12:] == ["chi_x", "chi_y", "chi_z"]
    design = design_lqr(QuadrotorParams(), LqrConfig())
    expected = np.sort_complex(np.linalg.eigvals(design.A_aug - design.B_aug @ design.K))
    got = np.sort_complex(np.array([m["real"] + 1j * m["imag"] for m in data["modes"]]))
    np.testing.assert_allclose(got, expected, atol=1e-7)
