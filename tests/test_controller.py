"""Integral backstepping controller: closed-loop physics and behaviour."""

import dataclasses
import math

import numpy as np
import pytest
from sim_helpers import fly, quintic_move, step_reference

from quad_drake import ConfigError, QuadrotorParams
from quad_drake.analysis import label_modes, linearize_closed_loop_at_hover
from quad_drake.controller import (
    AttitudeLoop,
    AttitudeReferenceSolver,
    BacksteppingGains,
    IntegralBacksteppingController,
    PositionLoop,
    RotorMixer,
)
from quad_drake.controller.attitude_reference import solve_attitude_reference
from quad_drake.controller.mixer import mix

P = QuadrotorParams()
G = BacksteppingGains()
WMIN, WMAX = P.min_rotor_speed, P.max_rotor_speed


def char_poly_roots(c_a, c_b, lam):
    """Roots of s^3 + (c+c')s^2 + (cc'+1+lambda)s + lambda c' (equations.md §2.1)."""
    return np.sort_complex(np.roots([1, c_a + c_b, c_a * c_b + 1 + lam, lam * c_b]))


@pytest.mark.parametrize(
    "gains",
    [
        BacksteppingGains(),
        BacksteppingGains(c7=2.0, c8=4.5, lambda4=0.5, c5=4.0, c6=7.0, lambda3=2.0),
        BacksteppingGains(paper_faithful=True),
    ],
)
def test_closed_loop_hover_eigenvalues(gains):
    lin = linearize_closed_loop_at_hover(P, gains)
    assert lin.A.shape == (18, 18), lin.state_names
    ev, labels = label_modes(lin)
    assert np.all(ev.real < 0), ev
    for channel, axis in (("z", "z"), ("yaw", "yaw")):
        got = np.sort_complex(
            np.array([e for e, l in zip(ev, labels) if l.startswith(channel + " ")])
        )
        np.testing.assert_allclose(
            got,
            char_poly_roots(*gains.channel(axis)),
            atol=1e-8,
            err_msg=f"{channel} eigenvalues vs the §2.1 polynomial",
        )


def test_g_rec_matches_reference_spectrum():
    """equations.md §6: G_rec gives max Re = -0.0399 and the x-y attitude pair -35.022."""
    g_rec = BacksteppingGains(
        c7=3, c8=3, c9=3, c10=3, c11=3, c12=3, lambda4=1, lambda5=1, lambda6=1
    )
    ev = linearize_closed_loop_at_hover(P, g_rec).eigenvalues
    assert max(ev.real) == pytest.approx(-0.0399, abs=1e-4)
    assert min(ev.real) == pytest.approx(-35.022, abs=1e-3)


def test_scalar_conversion_and_feedthrough():
    ctrl = IntegralBacksteppingController(P, G)
    assert ctrl.num_continuous_states() == 6
    ctrl.ToAutoDiffXd()
    ctrl.ToSymbolic()
    for system in (
        PositionLoop(G),
        AttitudeReferenceSolver(P, G),
        AttitudeLoop(P, G),
        RotorMixer(P),
    ):
        system.ToAutoDiffXd()
        system.ToSymbolic()
    pos = PositionLoop(G)
    out = pos.acceleration_command_output_port.get_index()
    assert pos.HasDirectFeedthrough(pos.state_input_port.get_index(), out)
    # The anti-windup input feeds only the integrator: no algebraic loop with the mixer.
    assert not pos.HasDirectFeedthrough(pos.rotor_saturation_input_port.get_index(), out)
    att = AttitudeLoop(P, G)
    assert not att.HasDirectFeedthrough(
        att.rotor_saturation_input_port.get_index(), att.torques_output_port.get_index()
    )


def test_mixer_inverts_eq10_and_flags_clipping():
    rng = np.random.default_rng(0)
    for _ in range(100):
        w = rng.uniform(50, 250, 4)
        U = P.mixing_matrix() @ w**2
        w_back, clip = mix(U, P)
        np.testing.assert_allclose(w_back, w, rtol=1e-10)
        assert clip == 0.0
    w_back, clip = mix([20.0, 0, 0, 0], P)  # 20 N > 4 Kf w_max^2 = 8.46 N
    np.testing.assert_allclose(w_back, WMAX)
    assert clip == pytest.approx(4 * (20.0 / (4 * P.Kf) - WMAX**2))


def _independent_request(U, vehicle=P):
    """Squared rotor speeds for U1..U4, from Eq. 10 solved numerically (not the code's inverse)."""
    return np.linalg.solve(vehicle.mixing_matrix(), np.asarray(U, float))


def test_clip_mixer_clips_each_rotor_and_sums_the_clipping():
    lo, hi = WMIN**2, WMAX**2
    rng = np.random.default_rng(7)
    clipped_cases = 0
    for _ in range(500):
        U = np.array(
            [rng.uniform(0, 12), rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-0.3, 0.3)]
        )
        request = _independent_request(U)
        w, clip = mix(U, P, mode="clip")
        np.testing.assert_allclose(w**2, np.clip(request, lo, hi), rtol=1e-9, atol=1e-6)
        assert clip == pytest.approx(
            np.abs(request - np.clip(request, lo, hi)).sum(), rel=1e-9, abs=1e-6
        )
        clipped_cases += clip > 0
    assert 0 < clipped_cases < 500, clipped_cases  # both cases occur
    with pytest.raises(
        ValueError, match="mixer mode = 'bogus': valid modes are desaturating, clip$"
    ):
        mix([1.0, 0, 0, 0], P, mode="bogus")


# A vehicle whose rotors cannot stop: the lower limit is not zero, so terms in
# lo can no longer vanish from the formulas.
P_IDLE = QuadrotorParams(min_rotor_speed=60.0).validate()


@pytest.mark.parametrize("vehicle", [P, P_IDLE], ids=["os4", "idle_60"])
def test_desaturating_mixer_gives_up_yaw_then_thrust_never_roll_pitch_direction(vehicle):
    lo, hi = vehicle.min_rotor_speed**2, vehicle.max_rotor_speed**2
    rng = np.random.default_rng(1)
    M = vehicle.mixing_matrix()
    for _ in range(2000):
        U = np.array(
            [rng.uniform(0, 12), rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-0.3, 0.3)]
        )
        w, clip = mix(U, vehicle)
        s = w**2
        assert np.all(s >= lo - 1e-6) and np.all(s <= hi + 1e-6), (U, w)
        request = _independent_request(U, vehicle)
        if np.all((request >= lo) & (request <= hi)):
            np.testing.assert_allclose(s, request, rtol=1e-9, atol=1e-6)
            assert clip < 1e-6
            continue
        got = M @ s
        assert clip == pytest.approx(np.abs(request - s).sum(), rel=1e-9, abs=1e-6)
        # Roll and pitch keep their direction: the delivered (U2, U3) is a
        # non-negative multiple of the requested one.
        cross = got[1] * U[2] - got[2] * U[1]
        assert abs(cross) <= 1e-9 * (1 + np.hypot(*U[1:3]) ** 2), (U, got)
        assert got[1:3] @ U[1:3] >= -1e-12
    # At hover thrust, a yaw torque far beyond reach gives way completely to
    # roll, pitch and thrust, which are delivered exactly.
    hover = vehicle.mass * vehicle.gravity
    U = np.array([hover, 0.2, -0.1, 5.0])
    got = M @ mix(U, vehicle)[0] ** 2
    np.testing.assert_allclose(got[:3], U[:3], rtol=1e-9)
    assert 0 < got[3] < U[3]
    # The paper's per-rotor clipping pins the rotors at (max, min, max, min)
    # instead and loses roll and pitch.
    clipped = M @ mix(U, vehicle, mode="clip")[0] ** 2
    assert abs(clipped[1] - U[1]) > 0.1 and abs(clipped[2] - U[2]) > 0.05, clipped
    # A thrust request beyond the rotors is lowered, with roll and pitch kept.
    U = np.array([20.0, 0.3, 0.0, 0.0])
    got = M @ mix(U, vehicle)[0] ** 2
    assert got[0] < vehicle.max_thrust() and got[1] == pytest.approx(0.3, rel=1e-9)


def test_acceleration_shortfall_is_zero_exactly_when_no_limit_acts():
    from quad_drake.controller.attitude_reference import acceleration_shortfall

    assert acceleration_shortfall([1.0, -0.5, 0.3], P, G) == 0.0
    tan_limit = math.tan(G.tilt_limit)
    # Horizontal demand beyond the tilt limit at g: the excess is what is removed.
    shortfall = acceleration_shortfall([2 * P.gravity * tan_limit, 0.0, 0.0], P, G)
    assert shortfall == pytest.approx(P.gravity * tan_limit, rel=1e-12)
    # A fall faster than g - min_vertical_acceleration is clamped.
    assert acceleration_shortfall([0.0, 0.0, -P.gravity], P, G) == pytest.approx(
        G.min_vertical_acceleration
    )


@pytest.mark.slow
def test_quintic_tracking_default_and_paper_faithful():
    traj = quintic_move([0, 0, 0], [25, 18, 10], 20.0, hold=5.0)
    results = {}
    for name, gains in (("default", G), ("paper_faithful", BacksteppingGains(paper_faithful=True))):
        r = fly(traj, gains=gains)
        results[name] = r["position_error"].max()
        assert WMIN <= r["rotor_speeds"].min() and r["rotor_speeds"].max() <= WMAX
    assert results["default"] < 0.005, f"max error {results['default'] * 100:.4f} cm >= 0.5 cm"
    assert results["paper_faithful"] < 0.05, (
        f"paper-faithful max error {results['paper_faithful'] * 100:.3f} cm >= 5 cm"
    )
    # The paper's position law has no acceleration feed-forward (docs/equations.md, Eq 14), so
    # it trails the quintic by about a centimetre (measured 1.28 cm; 0.06 cm with one).
    assert results["paper_faithful"] > 0.005, results


@pytest.mark.slow
@pytest.mark.parametrize("axis,target", [(0, 1.0), (1, 1.0), (2, 1.0), (5, np.radians(45))])
def test_steps_from_hover(axis, target):
    start = np.zeros(12)
    start[2] = 2.0
    goal = start[:3].copy()
    yaw = 0.0
    if axis < 3:
        goal[axis] += target
    else:
        yaw = target
    r = fly(step_reference(goal, 20.0), x0=start, yaw=yaw)
    signal = r["state"][axis] - start[axis]
    final = signal[-1]
    tol = 0.01 if axis < 3 else np.radians(1)
    assert abs(final - target) < tol, f"axis {axis}: final {final} vs {target}"
    overshoot = (signal.max() - target) / target
    assert overshoot < 0.10, f"axis {axis}: overshoot {overshoot * 100:.1f} %"
    assert WMIN <= r["rotor_speeds"].min() and r["rotor_speeds"].max() <= WMAX


@pytest.mark.slow
def test_integral_action_rejects_constant_force():
    hold = step_reference([0.0, 0.0, 2.0], 30.0)
    x0 = np.zeros(12)
    x0[2] = 2.0
    force = [0.3, 0.0, 0.3, 0, 0, 0]
    with_i = fly(hold, x0=x0, disturbance=force)["position_error"][-1]
    no_i = fly(
        hold,
        x0=x0,
        disturbance=force,
        gains=BacksteppingGains(lambda4=0, lambda5=0, lambda6=0, lambda1=0, lambda2=0, lambda3=0),
    )["position_error"][-1]
    assert with_i < 1e-3, f"steady-state error {with_i * 1000:.3f} mm with integral action"
    # Without it the error settles at F/(m K_P) with K_P = 1 + c c' (§2.1, lambda = 0).
    c, c_prime, _ = G.channel("x")
    assert G.channel("z")[:2] == (c, c_prime)
    expected = np.hypot(0.3, 0.3) / P.mass / (1 + c * c_prime)
    assert no_i == pytest.approx(expected, rel=0.05)
    assert no_i > 20 * with_i


@pytest.mark.slow
def test_model_mismatch():
    plant = P.replace(mass=P.mass * 1.15, Ixx=P.Ixx * 1.3, Iyy=P.Iyy * 1.3, Izz=P.Izz * 1.3)
    traj = quintic_move([0, 0, 0], [25, 18, 10], 20.0, hold=10.0)
    r = fly(traj, plant_params=plant)
    assert r["position_error"].max() < 0.15, r["position_error"].max()
    assert r["position_error"][-1] < 1e-3, r["position_error"][-1]


@pytest.mark.slow
def test_gyroscopic_compensation_with_large_rotor_inertia():
    """A 10 deg yaw step during the move drives Omega_r to ~256 rad/s without clipping.

    With Jr ten times larger in plant and controller the roll/pitch tracking
    error must stay within 2x of the nominal one; without the compensation
    term it grows clearly (measured 1.74x), which shows the term is doing work.
    """
    traj = quintic_move([0, 0, 0], [25, 18, 10], 20.0, hold=2.0)

    def roll_pitch_error(params, gains=G):
        r = fly(traj, params=params, gains=gains, yaw=np.radians(10))
        w = r["rotor_speeds"]
        assert np.abs(w[0] - w[1] + w[2] - w[3]).max() > 200  # large Omega_r [rad/s]
        assert WMIN < w.min() and w.max() < WMAX  # and no clipping
        return np.abs(r["attitude_reference"][:2] - r["state"][3:5]).max()

    heavy = P.replace(Jr=10 * P.Jr)
    nominal = roll_pitch_error(P)
    compensated = roll_pitch_error(heavy)
    uncompensated = roll_pitch_error(heavy, BacksteppingGains(gyro_compensation=False))
    assert compensated < 2 * nominal, (compensated, nominal)
    assert uncompensated > 1.3 * compensated, (uncompensated, compensated)


def test_flatness_feedforward_is_zero_where_the_solver_limits_act():
    """A reference falling faster than 0.8 g: the solver clamps g + Uz, so the
    unlimited flatness angles (and their pole at g + a_z = 0) must not be fed forward."""
    from quad_drake.controller import FlatnessFeedforward

    ff = FlatnessFeedforward(P, G)
    ctx = ff.CreateDefaultContext()
    # The angles are differentiated at the measured heading, like the solver's.
    ff.yaw_reference_input_port.FixValue(ctx, [0.0])
    state = np.zeros(12)
    state[5] = 0.4
    ff.state_input_port.FixValue(ctx, state)
    ff.reference_jerk_snap_input_port.FixValue(ctx, [0.1, 0.2, 1.0, 0.3, 0.1, 1.0])
    for a_z in (-P.gravity, -9.0, -20.0):
        ff.reference_input_port.FixValue(ctx, np.r_[np.zeros(6), 0.5, 0.0, a_z])
        out = ff.attitude_reference_derivatives_output_port.Eval(ctx)
        np.testing.assert_array_equal(out, np.zeros(6), err_msg=f"a_z = {a_z}")
    # Within the limits the output is the derivative of the solver's angles:
    # compare with central differences of solve_attitude_reference along the reference.
    a, j = np.array([0.5, -0.3, 0.4]), np.array([0.1, 0.2, -0.3])
    ff.reference_input_port.FixValue(ctx, np.r_[np.zeros(6), a])
    ff.reference_jerk_snap_input_port.FixValue(ctx, np.r_[j, np.zeros(3)])
    out = ff.attitude_reference_derivatives_output_port.Eval(ctx)
    h = 1e-6
    plus = solve_attitude_reference(a + h * j, 0.4, P, G)
    minus = solve_attitude_reference(a - h * j, 0.4, P, G)
    np.testing.assert_allclose(
        out[:2],
        [(plus[1] - minus[1]) / (2 * h), (plus[2] - minus[2]) / (2 * h)],
        rtol=1e-6,
        atol=1e-9,
    )


@pytest.mark.slow
def test_descent_within_the_envelope_is_tracked_and_flatness_helps():
    """10 m -> 0.5 m in 3 s: peak a_z = -6.1 m/s^2, within what the solver allows
    (g - min_vertical_acceleration). Both laws track it without dipping below the
    final altitude; the flatness feed-forward cuts the error (measured 0.1 vs 1.7 mm)."""
    descent = quintic_move([0.3, 0, 10], [0, 0, 0.5], 3.0, hold=3.0)
    errors = {}
    for mode in ("flatness", "zero"):
        r = fly(descent, gains=BacksteppingGains(attitude_derivatives=mode), accuracy=1e-5)
        errors[mode] = r["position_error"].max()
        assert r["state"][2].min() > 0.49, (mode, r["state"][2].min())
    assert errors["zero"] < 5e-3 and errors["flatness"] < 0.2 * errors["zero"], errors


@pytest.mark.slow
def test_descent_beyond_free_fall_recovers():
    """Reference peak a_z ~ -14 m/s^2 (beyond free fall, out of reach): the solver's limits
    act, the vehicle trails the reference by metres (the map has no ground), and both laws
    recover to the goal during the hold; the feed-forward must not make it worse."""
    descent = quintic_move([0.3, 0, 10], [0, 0, 0.5], 2.0, hold=3.0)
    errors = {}
    for mode in ("flatness", "zero"):
        r = fly(descent, gains=BacksteppingGains(attitude_derivatives=mode), accuracy=1e-5)
        errors[mode] = r["position_error"].max()
        assert r["position_error"][-1] < 0.01, (mode, r["position_error"][-1])
        assert np.degrees(np.abs(r["state"][3:5])).max() < G.tilt_limit_deg + 3.0
    assert errors["flatness"] <= 1.05 * errors["zero"], errors


def test_jerk_and_snap_are_zero_after_the_trajectory_ends():
    """Drake clamps a PiecewisePolynomial past its end; the loop must not feed the end jerk."""
    from pydrake.systems.framework import DiagramBuilder

    from quad_drake.simulation import add_tracking_loop

    traj = quintic_move([0, 0, 0], [25, 18, 10], 20.0, hold=1.0).slice(0, 1)  # no hold
    assert np.linalg.norm(traj.derivative(3).value(25.0)) > 0.1  # what Drake would hold
    builder = DiagramBuilder()
    add_tracking_loop(builder, trajectory=traj)
    diagram = builder.Build()
    source = diagram.GetSubsystemByName("jerk_snap_source")
    ctx = diagram.CreateDefaultContext()
    ctx.SetTime(25.0)
    js = source.get_output_port().Eval(source.GetMyContextFromRoot(ctx))
    np.testing.assert_array_equal(js, np.zeros(6))
    ctx.SetTime(10.0)
    js = source.get_output_port().Eval(source.GetMyContextFromRoot(ctx))
    np.testing.assert_allclose(js[:3], traj.derivative(3).value(10.0).ravel())


def rotation(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = (
        np.cos(roll),
        np.sin(roll),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(yaw),
        np.sin(yaw),
    )
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def test_attitude_reference_solver_random_commands():
    rng = np.random.default_rng(42)
    n = 4000
    commands = np.concatenate(
        [
            rng.normal(scale=3.0, size=(n // 2, 3)),  # ordinary
            rng.normal(scale=100.0, size=(n // 4, 3)),  # huge
            np.column_stack(
                [rng.normal(size=(n // 8, 2)), rng.uniform(-50, -9.806, n // 8)]
            ),  # falling
            np.tile([0.0, 0.0, -P.gravity], (n // 8, 1)),  # exactly zero thrust
        ]
    )
    yaws = rng.uniform(-np.pi, np.pi, len(commands))
    tilt = G.tilt_limit
    a_max = P.max_thrust() / P.mass
    exact = 0
    for U, yaw in zip(commands, yaws):
        U1, roll, pitch = solve_attitude_reference(U, yaw, P, G)
        assert np.isfinite([U1, roll, pitch]).all(), (U, yaw)
        assert np.arccos(np.cos(roll) * np.cos(pitch)) <= tilt + 1e-12, (U, yaw)
        assert 4 * P.Kf * WMIN**2 <= U1 <= P.max_thrust() * (1 + 1e-12)
        az = P.gravity + U[2]
        if (
            az >= G.min_vertical_acceleration
            and np.hypot(U[0], U[1]) <= az * np.tan(tilt)
            and np.linalg.norm([U[0], U[1], az]) <= a_max
        ):
            achieved = rotation(roll, pitch, yaw) @ [0, 0, U1 / P.mass] - [0, 0, P.gravity]
            np.testing.assert_allclose(achieved, U, atol=1e-9)
            exact += 1
    assert exact > 1000, exact


def test_solver_system_matches_function_at_nonzero_yaw():
    solver = AttitudeReferenceSolver(P, G)
    ctx = solver.CreateDefaultContext()
    solver.acceleration_command_input_port.FixValue(ctx, [1.0, 0.5, 0.0])
    solver.yaw_reference_input_port.FixValue(ctx, [0.3])
    state = np.zeros(12)
    state[5] = 0.3
    solver.state_input_port.FixValue(ctx, state)
    att = solver.attitude_reference_output_port.Eval(ctx)
    # equations.md §0 example: theta_d = 6.42 deg for Ux=1, Uy=0.5, Uz=0, yaw=0.3.
    assert np.degrees(att[1]) == pytest.approx(6.42, abs=0.005)
    assert att[2] == pytest.approx(0.3)


@pytest.mark.parametrize("heading", ["measured", "reference"])
def test_solver_thrust_direction_at_the_measured_heading(heading):
    """While the vehicle still points 90 deg away from the yaw reference, the
    thrust of R(roll_d, pitch_d, measured yaw) must point along the commanded
    acceleration; solved at the yaw reference (the paper) it points elsewhere."""
    gains = BacksteppingGains(heading=heading)
    solver = AttitudeReferenceSolver(P, gains)
    ctx = solver.CreateDefaultContext()
    command = np.array([2.0, -1.0, 0.5])
    solver.acceleration_command_input_port.FixValue(ctx, command)
    solver.yaw_reference_input_port.FixValue(ctx, [0.0])
    state = np.zeros(12)
    state[5] = math.pi / 2
    solver.state_input_port.FixValue(ctx, state)
    roll, pitch, _ = solver.attitude_reference_output_port.Eval(ctx)
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(state[5]), math.sin(state[5])
    # Third column of R_z(yaw) R_y(pitch) R_x(roll), written out independently.
    body_z = np.array([cr * sp * cy + sr * sy, cr * sp * sy - sr * cy, cr * cp])
    wanted = np.array([command[0], command[1], P.gravity + command[2]])
    angle = math.degrees(math.acos(body_z @ wanted / np.linalg.norm(wanted)))
    if heading == "measured":
        assert angle < 1e-9, angle
    else:
        assert angle > 10.0, angle


@pytest.mark.parametrize(
    "field,value",
    [
        ("c1", 0.0),
        ("c9", -2.0),
        ("lambda2", float("nan")),
        ("lambda5", -1.0),
        ("tilt_limit_deg", 95.0),
        ("attitude_derivatives", "magic"),
    ],
)
def test_bad_gains_name_the_gain(field, value):
    with pytest.raises(ConfigError, match=field):
        BacksteppingGains(**{field: value}).validate()


def test_gains_yaml(tmp_path):
    good = tmp_path / "g.yaml"
    good.write_text("c7: 2.0\npaper_faithful: true\n")
    g = BacksteppingGains.from_yaml(good)
    assert (g.c7, g.paper_faithful, g.c1) == (2.0, True, 25.0)
    bad = tmp_path / "bad.yaml"
    bad.write_text("c13: 1.0\n")
    with pytest.raises(ConfigError, match="bad.yaml.*unknown field 'c13'"):
        BacksteppingGains.from_yaml(bad)
    bad.write_text("c3: -1.0\n")
    with pytest.raises(ConfigError, match="c3 = -1.0"):
        BacksteppingGains.from_yaml(bad)


def test_yaw_step_across_pi_turns_the_short_way():
    """From -3 rad to +3 rad the short way is 0.28 rad through +-pi, not 6 rad through 0."""
    x0 = np.zeros(12)
    x0[2], x0[5] = 1.0, -3.0
    run = fly(step_reference([0.0, 0.0, 1.0], 6.0), x0=x0, yaw=3.0)
    yaw = np.angle(np.exp(1j * run["state"][5]))  # wrapped to (-pi, pi]
    assert np.min(np.abs(yaw)) > 2.9, "the yaw passed near 0: it turned the long way"
    assert abs(np.angle(np.exp(1j * (run["state"][5, -1] - 3.0)))) < math.radians(0.5)
    # A short turn barely disturbs the position (the long one left 4.5 m of error).
    assert np.max(run["position_error"]) < 0.01


@pytest.mark.parametrize(
    "axis,channel,other",
    [
        ("x", "x-pitch", "y-roll"),
        ("y", "y-roll", "x-pitch"),
        ("pitch", "x-pitch", "y-roll"),
        ("roll", "y-roll", "x-pitch"),
    ],
)
def test_each_gain_moves_only_its_own_channel(axis, channel, other):
    """Hover modes: changing the gains of one axis moves that channel's eigenvalues only
    (a law that used the x gains for y, or pitch's for roll, would move the other)."""
    index = {"roll": 1, "pitch": 2, "x": 5, "y": 6}[axis]
    changed = BacksteppingGains(
        **{
            f"c{2 * index - 1}": 1.7 * G.channel(axis)[0],
            f"lambda{index}": 0.6 * G.channel(axis)[2],
        }
    )

    def spectrum(gains, name):
        ev, labels = label_modes(linearize_closed_loop_at_hover(P, gains))
        return np.sort_complex(
            np.array([e for e, l in zip(ev, labels) if l.startswith(name + " ")])
        )

    assert np.max(np.abs(spectrum(changed, channel) - spectrum(G, channel))) > 0.05
    np.testing.assert_allclose(spectrum(changed, other), spectrum(G, other), atol=1e-9)
    # Roll and pitch (and x and y) are symmetric for the OS4 (Ixx = Iyy).
    np.testing.assert_allclose(spectrum(G, "x-pitch"), spectrum(G, "y-roll"), atol=1e-9)


@pytest.mark.parametrize("wn,zeta", [(40.0, 1.0), (25.0, 0.5)])
def test_command_filter_step_is_the_second_order_response(wn, zeta):
    """A roll/pitch step through the command filter against the analytic second-order
    step response with natural frequency wn and damping ratio zeta."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

    from quad_drake.controller.attitude_derivatives import CommandFilter

    builder = DiagramBuilder()
    step = np.array([0.2, -0.1, 0.7])
    source = builder.AddSystem(ConstantVectorSource(step))
    filt = builder.AddSystem(
        CommandFilter(BacksteppingGains(filter_bandwidth=wn, filter_damping=zeta))
    )
    builder.Connect(source.get_output_port(), filt.attitude_reference_input_port)
    angles = LogVectorOutput(filt.attitude_reference_output_port, builder, 1e-3)
    rates = LogVectorOutput(filt.attitude_reference_derivatives_output_port, builder, 1e-3)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.get_mutable_integrator().set_target_accuracy(1e-9)
    simulator.AdvanceTo(0.5)
    context = simulator.get_context()
    t = angles.FindLog(context).sample_times()
    if zeta < 1:
        wd = wn * math.sqrt(1 - zeta**2)
        unit = 1 - np.exp(-zeta * wn * t) * (
            np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)
        )
        unit_rate = wn / math.sqrt(1 - zeta**2) * np.exp(-zeta * wn * t) * np.sin(wd * t)
    else:  # critical damping
        unit = 1 - np.exp(-wn * t) * (1 + wn * t)
        unit_rate = wn**2 * t * np.exp(-wn * t)
    got, got_rates = angles.FindLog(context).data(), rates.FindLog(context).data()
    for k in (0, 1):
        np.testing.assert_allclose(got[k], step[k] * unit, atol=1e-6)
        np.testing.assert_allclose(got_rates[k], step[k] * unit_rate, atol=1e-4)
    np.testing.assert_allclose(got[2], step[2])  # yaw passes through


def test_solver_thrust_never_below_what_idling_rotors_give():
    """Rotors that cannot go below 120 rad/s give at least 4 Kf w_min^2 of thrust: a command
    for less (a fast descent) gets exactly that floor, level."""
    vehicle = QuadrotorParams(min_rotor_speed=120.0).validate()
    floor = 4 * vehicle.Kf * vehicle.min_rotor_speed**2
    assert floor / vehicle.mass > G.min_vertical_acceleration  # the floor is what binds
    U1, roll, pitch = solve_attitude_reference([0.0, 0.0, -vehicle.gravity + 0.5], 0.0, vehicle, G)[
        :3
    ]
    assert U1 == pytest.approx(floor, rel=1e-12) and roll == 0.0 and pitch == 0.0
    # Above the floor the thrust is the commanded one: m |(Ux, Uy, g + Uz)|.
    U1, _, _ = solve_attitude_reference([1.0, -0.5, 0.3], 0.0, vehicle, G)[:3]
    assert U1 == pytest.approx(vehicle.mass * np.linalg.norm([1.0, -0.5, vehicle.gravity + 0.3]))


@pytest.mark.parametrize("gyro", [True, False])
@pytest.mark.parametrize("law", ["exact", "small_angle"])
def test_attitude_law_inverts_the_plants_rotational_dynamics(law, gyro):
    """The torques the law gives for desired Euler accelerations nu, flown by the plant
    (quad_drake.plant, an independent module) with the rotor speeds they mix to, produce
    those accelerations: exactly for the exact law at any attitude, and up to the
    small-angle model's error near level for the paper's law. Rates of about 1 rad/s and
    a rotor inertia 20 times OS4's make the Coriolis and gyroscopic terms matter."""
    from quad_drake.laws.attitude import _exact_base, _exact_torques, _small_angle_torques
    from quad_drake.laws.layout import vehicle_vector
    from quad_drake.plant import quadrotor_derivatives

    # Ixx != Iyy, so that the yaw coupling (Ix - Iy) p q does not vanish either.
    os4 = QuadrotorParams()
    vehicle = QuadrotorParams(Jr=(20 * os4.Jr if gyro else 0.0), Ixx=0.8 * os4.Ixx).validate()
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(50):
        state = np.zeros(12)
        angle = 0.5 if law == "exact" else 1e-4
        state[3:6] = rng.uniform(-angle, angle, 3)
        state[9:12] = rng.uniform(-1.2, 1.2, 3)
        nu = rng.uniform(-2.0, 2.0, 3)
        v = vehicle_vector(vehicle)
        if law == "exact":
            base = _exact_base(state.tolist(), *nu, v)

            def torques(omega_r, base=base, v=v):
                return _exact_torques(base, omega_r, v, gyro)
        else:

            def torques(omega_r, state=state, nu=nu, v=v):
                return _small_angle_torques(state.tolist(), *nu, omega_r, v, gyro)

        U1 = vehicle.mass * vehicle.gravity
        omega_r = 0.0
        for _ in range(30):  # the gyroscopic fixed point, to convergence
            w, clip = mix([U1, *torques(omega_r)], vehicle)
            omega_r = w[0] - w[1] + w[2] - w[3]
        assert clip == 0.0, "the test must stay within the rotor limits"
        model = "newton_euler" if law == "exact" else "paper"
        accelerations = quadrotor_derivatives(
            state.tolist(), w.tolist(), [0.0] * 6, vehicle, model
        )[9:12]
        worst = max(worst, float(np.max(np.abs(np.array(accelerations) - nu))))
    assert worst < 1e-6, worst


@pytest.mark.parametrize("paper_faithful", [False, True])
def test_attitude_law_on_the_reference_flies_the_reference_accelerations(paper_faithful):
    """On the reference (angles and rates equal to it, no integral), attitude_law's torques,
    mixed and flown by the plant, give exactly the reference's angular accelerations: the
    law feeds them forward and cancels the couplings and the rotors' gyroscopic torque. Its
    two fixed-point passes on the rotor speed sum leave about 6e-8 rad/s^2 with the OS4's
    rotor inertia (with 20 times that inertia two passes are not enough: 4e-2)."""
    from quad_drake.controller.attitude import attitude_law
    from quad_drake.plant import quadrotor_derivatives

    os4 = QuadrotorParams()
    vehicle = QuadrotorParams(Ixx=0.8 * os4.Ixx).validate()  # Ixx != Iyy: the yaw coupling
    gains = BacksteppingGains(paper_faithful=paper_faithful)
    rng = np.random.default_rng(12)
    worst = 0.0
    for _ in range(30):
        reference = rng.uniform(-1e-4, 1e-4, 3) if paper_faithful else rng.uniform(-0.5, 0.5, 3)
        rates, accelerations = rng.uniform(-1.2, 1.2, 3), rng.uniform(-2.0, 2.0, 3)
        state = np.zeros(12)
        state[3:6], state[9:12] = reference, rates
        thrust = vehicle.mass * vehicle.gravity
        U = attitude_law(
            state.tolist(),
            reference.tolist(),
            [*rates, *accelerations],
            [0.0, 0.0, 0.0],
            thrust,
            vehicle,
            gains,
        )
        w, clip = mix([thrust, *U], vehicle)
        assert clip == 0.0
        model = "paper" if paper_faithful else "newton_euler"
        flown = quadrotor_derivatives(state.tolist(), w.tolist(), [0.0] * 6, vehicle, model)
        worst = max(worst, float(np.max(np.abs(np.array(flown[9:12]) - accelerations))))
        # Without the compensation the law ignores the rotors' inertia: it then flies the
        # reference exactly on a plant without one, and not on the real plant.
        U = attitude_law(
            state.tolist(),
            reference.tolist(),
            [*rates, *accelerations],
            [0.0, 0.0, 0.0],
            thrust,
            vehicle,
            BacksteppingGains(paper_faithful=paper_faithful, gyro_compensation=False),
        )
        w, _ = mix([thrust, *U], vehicle)
        inertia_free = dataclasses.replace(vehicle, Jr=0.0)
        flown = quadrotor_derivatives(state.tolist(), w.tolist(), [0.0] * 6, inertia_free, model)
        np.testing.assert_allclose(flown[9:12], accelerations, atol=1e-9)
    assert worst < 1e-6, worst


def test_flatness_derivatives_are_the_time_derivatives_of_the_solvers_angles():
    """Along a smooth reference acceleration a(t) with known jerk and snap, the flatness
    formulas give the central differences of the solver's roll_d(t) and pitch_d(t)."""
    from quad_drake.controller.attitude_derivatives import flatness_attitude_derivatives

    rng = np.random.default_rng(13)
    for _ in range(20):
        c = rng.uniform(-1.0, 1.0, (3, 4))  # a_i(t) = c0 + c1 t + c2 t^2 + c3 t^3
        yaw = float(rng.uniform(-math.pi, math.pi))
        t = float(rng.uniform(0.0, 1.0))

        def acceleration(s, k=0, c=c):
            powers = [[1, s, s * s, s**3], [0, 1, 2 * s, 3 * s * s], [0, 0, 2, 6 * s]][k]
            return c @ np.array(powers, float)

        def angles(s, yaw=yaw):
            _, roll, pitch = solve_attitude_reference(acceleration(s).tolist(), yaw, P, G)[:3]
            return np.array([roll, pitch])

        rates_and_accelerations = flatness_attitude_derivatives(
            acceleration(t), acceleration(t, 1), acceleration(t, 2), yaw, P.gravity
        )
        h = 1e-4
        first = (angles(t + h) - angles(t - h)) / (2 * h)
        second = (angles(t + h) - 2 * angles(t) + angles(t - h)) / h**2
        np.testing.assert_allclose(rates_and_accelerations[:2], first, atol=1e-7)
        np.testing.assert_allclose(rates_and_accelerations[2:], second, atol=1e-5)


def test_reference_within_limits_is_one_exactly_where_the_solver_changes_nothing():
    from quad_drake.controller.attitude_derivatives import reference_within_limits
    from quad_drake.controller.attitude_reference import acceleration_shortfall

    rng = np.random.default_rng(14)
    inside = 0
    for _ in range(2000):
        a = rng.uniform(-9.0, 9.0, 3)
        untouched = acceleration_shortfall(a.tolist(), P, G) == 0.0
        assert reference_within_limits(a.tolist(), P, G) == (1.0 if untouched else 0.0), a
        inside += untouched
    assert 100 < inside < 1900, inside  # both sides sampled
