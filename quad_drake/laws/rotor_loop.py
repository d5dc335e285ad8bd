"""The rotor-speed loop: integral backstepping carried one step further, through the
motors' first-order lag (docs/equations.md §14).

The backstepping law's rotor speeds become the desired ones w_d(x, chi, r(t)). With
the motor model w' = (w_cmd - w) / tau, the command

    w_cmd = w + tau (w_d' + k_w (w_d - w))

makes the rotor-speed error e = w_d - w obey e' = -k_w e, so the rotors follow w_d as
an instant rotor would once e has decayed. w_d' is the derivative of the whole law
along the model's flow: the plant's Euler derivative at the measured rotor speeds
(no disturbance, still air: what the controller cannot know), the controller states'
derivatives, and the reference moved along its own Taylor series, which needs the
crackle. A central difference of the law along that flow gives it to O(h^2)
(h = ROTOR_LOOP_STEP); it is the same law evaluated twice more, so nothing is
transcribed.
"""

from quad_drake.laws.backstepping import backstepping
from quad_drake.laws.binding import law
from quad_drake.laws.layout import G_ROTOR_GAIN, V_HI, V_LO, V_MOTOR_TAU
from quad_drake.laws.rigid_body import rigid_body_derivatives
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["ROTOR_LOOP_STEP", "shifted_reference", "rotor_speed_command", "motor_aware_speeds"]

# Step [s] of the central difference along the flow: truncation error h^2/6 w_d''',
# rounding error eps |w| / h ~ 3e-10 rad/s^2 at 260 rad/s. Nothing is integrated over it:
# the law is only evaluated at x +- h x'.
ROTOR_LOOP_STEP = 1e-4


@law
def shifted_reference(ref, js, h, ref_out, js_out):
    """The reference at t + h from its values at t, into ref_out (9) and js_out (9).

    ref: position [m], velocity [m/s], acceleration [m/s^2]; js: jerk [m/s^3], snap
    [m/s^4], crackle [m/s^5]. The Taylor series to the crackle is exact on a
    polynomial of degree <= 5 (a quintic segment); across a break it continues the
    current segment, so the rotor-speed loop sees the jump of the next segment's snap
    as a jump of w_d, which k_w closes.
    """
    for r in range(3):
        p, v, a = ref[r], ref[3 + r], ref[6 + r]
        j, s, c = js[r], js[3 + r], js[6 + r]
        ref_out[r] = p + h * (v + h * (a / 2 + h * (j / 6 + h * (s / 24 + h * c / 120))))
        ref_out[3 + r] = v + h * (a + h * (j / 2 + h * (s / 6 + h * c / 24)))
        ref_out[6 + r] = a + h * (j + h * (s / 2 + h * c / 6))
        js_out[r] = j + h * (s + h * c / 2)
        js_out[3 + r] = s + h * c
        js_out[6 + r] = c


@law
def rotor_speed_command(desired, rate, measured, tau, gain, v):
    """w_cmd = w + tau (w_d' + k_w (w_d - w)) [rad/s] within the rotor limits.

    desired: w_d [rad/s]; rate: w_d' [rad/s^2]; measured: w [rad/s]; tau: the
    motor's time constant [s]; gain: k_w [1/s]; v: the vehicle vector.
    """
    command = measured + tau * (rate + gain * (desired - measured))
    return sm.min(sm.max(command, sm.sqrt(v[V_LO])), sm.sqrt(v[V_HI]))


@law
def _shifted_speeds(
    x, xe, ref, js, yaw_ref, cv, g, s, base, end, xdot, flow, h, xs, es, rs, jss, xdots, outs
):
    """The backstepping law's rotor speeds at the loop moved by h along the flow."""
    for i in range(base, end):
        xs[i] = x[i] + h * xdot[i]
    for i in range(12):
        es[i] = xe[i] + h * flow[i]
    shifted_reference(ref, js, h, rs, jss)
    w0, w1, w2, w3, _end = backstepping(xs, es, rs, jss, yaw_ref, cv, g, s, base, xdots, outs)
    return w0, w1, w2, w3


@law
def motor_aware_speeds(x, xe, ref, js, yaw_ref, measured, cv, g, s, base, xdot, out):
    """The rotor-speed loop's motor commands [rad/s] and where the controller's states end.

    As laws.backstepping.backstepping (its states' derivatives into xdot, its logged
    outputs into out), with js (9) ending in the crackle [m/s^5] and measured (4) the
    rotor speeds [rad/s] the motors have. cv[V_MOTOR_TAU] is the controller's model of
    the lag [s], g[G_ROTOR_GAIN] k_w [1/s].
    """
    w0, w1, w2, w3, end = backstepping(x, xe, ref, js, yaw_ref, cv, g, s, base, xdot, out)
    flow = rigid_body_derivatives(
        xe,
        measured[0],
        measured[1],
        measured[2],
        measured[3],
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0),
        cv,
        False,
    )
    h = ROTOR_LOOP_STEP
    xs, es, rs, jss, xdots, outs = (
        x.copy(),
        xe.copy(),
        ref.copy(),
        js.copy(),
        xdot.copy(),
        out.copy(),
    )
    p0, p1, p2, p3 = _shifted_speeds(
        x, xe, ref, js, yaw_ref, cv, g, s, base, end, xdot, flow, h, xs, es, rs, jss, xdots, outs
    )
    m0, m1, m2, m3 = _shifted_speeds(
        x, xe, ref, js, yaw_ref, cv, g, s, base, end, xdot, flow, -h, xs, es, rs, jss, xdots, outs
    )
    tau, k = cv[V_MOTOR_TAU], g[G_ROTOR_GAIN]
    return (
        rotor_speed_command(w0, (p0 - m0) / (2 * h), measured[0], tau, k, cv),
        rotor_speed_command(w1, (p1 - m1) / (2 * h), measured[1], tau, k, cv),
        rotor_speed_command(w2, (p2 - m2) / (2 * h), measured[2], tau, k, cv),
        rotor_speed_command(w3, (p3 - m3) / (2 * h), measured[3], tau, k, cv),
        end,
    )
