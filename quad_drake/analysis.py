"""Linear analysis around hover: Drake's Linearize (AutoDiffXd), controllability, eigenvalues."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.forwarddiff import jacobian
from pydrake.systems.primitives import ControllabilityMatrix, Linearize

from quad_drake.laws import bind, rotation
from quad_drake.params import QuadrotorParams
from quad_drake.plant import ROTOR_NAMES, STATE_NAMES, QuadrotorPlant, plant_state_from_euler
from quad_drake.recording import state_indices

__all__ = [
    "LinearModel",
    "linearize_plant_at_hover",
    "controllability_rank",
    "format_matrix",
    "format_eigenvalues",
    "format_open_loop_spectrum",
    "jordan_blocks_at_zero",
    "integrator_chains",
    "closed_loop_data",
    "mode_table",
    "thrust_torque_input_matrix",
    "build_hover_loop",
    "continuous_state_names",
    "linearize_closed_loop_at_hover",
    "label_modes",
    "closed_loop_report",
    "NotAnEquilibrium",
    "ClosedLoopUnstable",
]


@dataclass
class LinearModel:
    """xdot = A (x - x0) + B (u - u0), with the names of states and inputs."""

    A: np.ndarray
    B: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    x0: np.ndarray = field(repr=False)
    u0: np.ndarray = field(repr=False)

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A, sorted by real part (most negative first)."""
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((ev.imag, ev.real))]

    def controllability_rank(self, tol: float | None = None) -> int:
        return controllability_rank(self.A, self.B, tol=tol)


def controllability_rank(A: np.ndarray, B: np.ndarray, tol: float | None = None) -> int:
    """Rank of [B, AB, ..., A^(n-1) B] (Drake's ControllabilityMatrix).

    The columns are scaled to unit norm before the SVD so that physical units
    (B entries of 0.02 and 90 side by side) do not decide the numerical rank.
    """
    C = ControllabilityMatrix(_as_linear_system(A, B))
    norms = np.linalg.norm(C, axis=0)
    C = C[:, norms > 0] / norms[norms > 0]
    if C.size == 0:
        return 0
    s = np.linalg.svd(C, compute_uv=False)
    if tol is None:
        tol = max(C.shape) * np.finfo(float).eps * s[0] * 1e3
    return int(np.sum(s > tol))


def _as_linear_system(A, B):
    from pydrake.systems.primitives import LinearSystem

    n, m = B.shape
    return LinearSystem(A, B, np.zeros((0, n)), np.zeros((0, m)))


def linearize_plant_at_hover(
    params: QuadrotorParams | None = None,
    *,
    model: str = "newton_euler",
    position=(0.0, 0.0, 0.0),
    yaw: float = 0.0,
) -> LinearModel:
    """Linearizes QuadrotorPlant at hover with Drake's Linearize (AutoDiffXd).

    The operating point is zero velocity and attitude (except ``yaw`` [rad])
    at ``position`` [m], with every rotor at the hover speed [rad/s]; the
    disturbance input is left unconnected (zero). Inputs are rotor speeds.

    The result is in the Euler 12 coordinates (STATE_NAMES) for every model:
    the quaternion plant's 13 are reduced to these minimal coordinates with
    the exact tangent maps of its Euler view (equations.md §10.3), A = T A_q
    T+ and B = T B_q with T = d(euler_view)/dx_q and T+ =
    d(plant_state_from_euler)/dx, which drops the quaternion norm's own mode.
    """
    plant = QuadrotorPlant(params, model=model)
    context = plant.CreateDefaultContext()
    x0 = np.zeros(12)
    x0[0:3] = position
    x0[5] = yaw
    u0 = plant.hover_rotor_speeds()
    plant.SetFromEuler(context, x0)
    plant.rotor_speeds_input_port.FixValue(context, u0)
    lin = Linearize(
        plant,
        context,
        input_port_index=plant.rotor_speeds_input_port.get_index(),
        output_port_index=plant.state_output_port.get_index(),
        equilibrium_check_tolerance=1e-9,
    )
    A, B = lin.A(), lin.B()
    if model == "quaternion":
        T, T_plus = _euler_tangent_maps(plant, x0)
        A, B = T @ A @ T_plus, T @ B
    return LinearModel(A=A, B=B, state_names=STATE_NAMES, input_names=ROTOR_NAMES, x0=x0, u0=u0)


def thrust_torque_input_matrix(model: LinearModel, params: QuadrotorParams) -> np.ndarray:
    """B expressed for inputs (U1 [N], U2 [N], U3 [N], U4 [N m]) instead of omega.

    omega_i = sqrt((Minv U)_i), so d omega / d U = diag(1 / (2 omega_h)) Minv.
    """
    domega_dU = np.diag(1.0 / (2.0 * model.u0)) @ params.inverse_mixing_matrix()
    return model.B @ domega_dU


def format_matrix(
    M: np.ndarray,
    row_names,
    col_names,
    *,
    width: int = 0,
    precision: int = 4,
    zero_tolerance: float = 1e-12,
) -> str:
    """A table with labelled rows and aligned columns, two spaces apart at least.

    Entries within zero_tolerance * max|M| of zero (the round-off of an
    AutoDiff linearization, e.g. 2e-17 next to 37.25) print as 0. width: the
    least column width (default: what the widest entry or name needs).
    """
    M = np.asarray(M, float)
    scale = float(np.max(np.abs(M))) if M.size else 0.0
    cells = [
        ["0" if abs(v) <= zero_tolerance * scale else f"{v:.{precision}g}" for v in row]
        for row in M
    ]
    width = max([width, *(len(c) for c in col_names), *(len(c) for row in cells for c in row)])
    name_w = max(len(n) for n in row_names)
    lines = [" " * name_w + "".join(f"  {c:>{width}}" for c in col_names)]
    for name, row in zip(row_names, cells):
        lines.append(f"{name:<{name_w}}" + "".join(f"  {c:>{width}}" for c in row))
    return "\n".join(lines)


def jordan_blocks_at_zero(A: np.ndarray, tolerance: float = 1e-9) -> list[int]:
    """Sizes of the Jordan blocks of A at eigenvalue 0, largest first.

    From the ranks of the powers of A: the number of blocks of size >= k is
    rank(A^(k-1)) - rank(A^k). Ranks use ``tolerance`` relative to max|A|.
    """
    A = np.asarray(A, float)
    n = A.shape[0]
    scale = max(float(np.max(np.abs(A))), 1.0)
    ranks, power = [n], np.eye(n)
    for _ in range(n):
        power = power @ A
        ranks.append(int(np.linalg.matrix_rank(power, tol=tolerance * scale ** (len(ranks)))))
        if ranks[-1] == ranks[-2]:
            break
    at_least = [ranks[k - 1] - ranks[k] for k in range(1, len(ranks))]
    sizes = []
    for k, count in enumerate(at_least, start=1):
        exactly = count - (at_least[k] if k < len(at_least) else 0)
        sizes += [k] * exactly
    return sorted(sizes, reverse=True)


def integrator_chains(A: np.ndarray, state_names) -> list[list[str]] | None:
    """The integrator chains of a nilpotent A whose states each drive at most one other.

    A chain starts at a state no other state drives (an input-driven rate)
    and follows A[i, j] != 0 (state j drives state i). None when A is not
    made of such chains.
    """
    A = np.asarray(A, float)
    drives = A != 0
    if np.any(drives.sum(axis=0) > 1) or np.any(drives.sum(axis=1) > 1):
        return None
    chains = []
    for top in np.flatnonzero(~drives.any(axis=1)):
        chain, j = [state_names[top]], int(top)
        while drives[:, j].any():
            j = int(np.flatnonzero(drives[:, j])[0])
            chain.append(state_names[j])
        chains.append(chain)
    if sum(len(c) for c in chains) != A.shape[0]:
        return None
    return sorted(chains, key=len, reverse=True)


def format_open_loop_spectrum(lin) -> str:
    """The open-loop eigenvalues; a nilpotent A as its Jordan structure and chains."""
    A = np.asarray(lin.A, float)
    if np.max(np.abs(lin.eigenvalues)) > 1e-9 * max(float(np.max(np.abs(A))), 1.0):
        return format_eigenvalues(lin.eigenvalues)
    blocks = jordan_blocks_at_zero(A)
    lines = [
        f"all {A.shape[0]} eigenvalues are 0: A is nilpotent (A^{blocks[0]} = 0), with "
        f"Jordan blocks of sizes {', '.join(map(str, blocks))} at 0:"
    ]
    chains = integrator_chains(A, lin.state_names)
    if chains is None:
        return "\n".join(lines)
    lines[0] = lines[0][:-1] + ", integrator chains driven by the rotors:"
    for chain in chains:
        lines.append(f"  {' -> '.join(chain)}  ({len(chain)} integrators)")
    return "\n".join(lines)


def mode_table(eigenvalues: np.ndarray, labels=None) -> list[dict]:
    """Per eigenvalue: real/imag part [1/s], damping ratio, time constant [s], label.

    The damping ratio is -Re/|lambda| (1 for a real stable root); the time
    constant is -1/Re (inf when Re = 0).
    """
    rows = []
    for i, ev in enumerate(eigenvalues):
        mag = abs(ev)
        zeta = -ev.real / mag if mag > 0 else float("nan")
        tau = -1.0 / ev.real if ev.real != 0 else float("inf")
        rows.append(
            {
                "eigenvalue": complex(ev),
                "damping_ratio": zeta,
                "time_constant": tau,
                "label": labels[i] if labels is not None else "",
            }
        )
    return rows


def format_eigenvalues(eigenvalues: np.ndarray, labels=None) -> str:
    """Eigenvalue, damping ratio, time constant and mode per row ("—" where undefined)."""
    lines = [f"{'eigenvalue [1/s]':>26} {'damping':>8} {'tau [s]':>9}  mode"]
    for row in mode_table(eigenvalues, labels):
        ev = row["eigenvalue"]
        txt = f"{ev.real:.5g}" if ev.imag == 0 else f"{ev.real:.5g} {ev.imag:+.5g}j"
        zeta = "—" if not np.isfinite(row["damping_ratio"]) else f"{row['damping_ratio']:.3f}"
        tau = "—" if not np.isfinite(row["time_constant"]) else f"{row['time_constant']:.4g}"
        lines.append(f"{txt:>26} {zeta:>8} {tau:>9}  {row['label']}".rstrip())
    return "\n".join(lines)


# ---- closed loop -----------------------------------------------------------

#: Channels used to label closed-loop modes. At hover x couples only with
#: pitch and y only with roll, so those pairs form one channel each.
_CHANNEL_OF_STATE = {}
for _channel, _states in {
    "x-pitch": ("x", "xdot", "chi_x", "pitch", "pitchdot", "chi_pitch", "pitch_f", "pitch_f_dot"),
    "y-roll": ("y", "ydot", "chi_y", "roll", "rolldot", "chi_roll", "roll_f", "roll_f_dot"),
    "z": ("z", "zdot", "chi_z"),
    "yaw": ("yaw", "yawdot", "chi_yaw"),
}.items():
    _CHANNEL_OF_STATE.update(dict.fromkeys(_states, _channel))
#: The motor lag's four states, and the rotor-speed combinations that act on
#: one channel each at hover (rows orthonormal): the sum on z, 3 - 1 on
#: pitch, 4 - 2 on roll, 1 - 2 + 3 - 4 on yaw (the mixing matrix's rows).
_MOTOR_STATES = tuple(f"{n}_actual" for n in ROTOR_NAMES)
_ROTOR_COMBINATIONS = {
    "rotors_sum": ("z", (0.5, 0.5, 0.5, 0.5)),
    "rotors_3-1": ("x-pitch", (-(0.5**0.5), 0.0, 0.5**0.5, 0.0)),
    "rotors_4-2": ("y-roll", (0.0, -(0.5**0.5), 0.0, 0.5**0.5)),
    "rotors_13-24": ("yaw", (0.5, -0.5, 0.5, -0.5)),
}
_CHANNEL_OF_STATE.update({n: c for n, (c, _) in _ROTOR_COMBINATIONS.items()})
_STATE_NAMES_OF_SYSTEM = {
    "plant": STATE_NAMES,
    "position_loop": ("chi_x", "chi_y", "chi_z"),
    "attitude_loop": ("chi_roll", "chi_pitch", "chi_yaw"),
    "command_filter": ("roll_f", "pitch_f", "roll_f_dot", "pitch_f_dot"),
    "motor_dynamics": _MOTOR_STATES,
    "disturbance_observer": ("a_ext_x", "a_ext_y", "a_ext_z"),
    # The peers' position-error integrals (world frame: x, y, z).
    "lqr_controller": ("chi_x", "chi_y", "chi_z"),
    "geometric_controller": ("chi_x", "chi_y", "chi_z"),
}


def build_hover_loop(
    params: QuadrotorParams | None = None,
    gains=None,
    *,
    model: str = "newton_euler",
    position=(0.0, 0.0, 1.0),
    yaw: float = 0.0,
    plant_params: QuadrotorParams | None = None,
    motor_time_constant: float = 0.0,
    controller=None,
):
    """Plant + IntegralBacksteppingController holding a constant reference.

    controller: a quad_drake.controller.select.ControllerChoice to close the
    loop with a peer controller instead (named "lqr_controller" or
    "geometric_controller"; ``gains`` is then unused).

    Returns (diagram, plant, controller). The reference is ``position`` [m]
    with zero velocity and acceleration, the yaw reference ``yaw`` [rad];
    jerk and snap (flatness mode) are zero. ``plant_params`` lets the plant
    differ from the controller's model (default: the same).
    ``motor_time_constant`` [s] > 0 puts a MotorDynamics lag (4 states,
    starting at the plant's hover speed) between controller and plant. Gains with a
    disturbance observer (equations.md §16) put it between reference and controller
    (3 states), fed by the plant's specific force, as add_tracking_loop does.
    """
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from quad_drake.controller import IntegralBacksteppingController
    from quad_drake.disturbances import MotorConfig

    # A negative or NaN lag is an error, not "no lag" (the test below would skip it).
    MotorConfig(time_constant=motor_time_constant).validate(name="motor")
    params = params or QuadrotorParams()
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", QuadrotorPlant(plant_params or params, model=model))
    if controller is not None and not controller.is_backstepping:
        ctrl = b.AddNamedSystem(f"{controller.kind}_controller", controller.build(params))
    else:
        ctrl = b.AddNamedSystem("controller", IntegralBacksteppingController(params, gains))
    ref = b.AddNamedSystem(
        "reference", ConstantVectorSource(np.concatenate([position, np.zeros(6)]))
    )
    yaw_src = b.AddNamedSystem("yaw_reference", ConstantVectorSource([yaw]))
    b.Connect(
        plant.kinematics_output_port
        if getattr(ctrl, "reads_kinematics", False)
        else plant.state_output_port,
        ctrl.state_input_port,
    )
    from quad_drake.controller.observer import add_observer

    bandwidth = getattr(getattr(ctrl, "gains", None), "disturbance_observer_bandwidth", 0.0)
    observer, reference = add_observer(
        b,
        params,
        bandwidth,
        ref.get_output_port(),
        plant.specific_force_output_port,
        plant.state_output_port,
    )
    b.Connect(reference, ctrl.reference_input_port)
    b.Connect(yaw_src.get_output_port(), ctrl.yaw_reference_input_port)
    if ctrl.needs_jerk_snap:
        js = b.AddNamedSystem("reference_jerk_snap", ConstantVectorSource(np.zeros(6)))
        b.Connect(js.get_output_port(), ctrl.reference_jerk_snap_input_port)
    if getattr(ctrl, "needs_crackle", False):
        crackle = b.AddNamedSystem("reference_crackle", ConstantVectorSource(np.zeros(3)))
        b.Connect(crackle.get_output_port(), ctrl.reference_crackle_input_port)
    rotor_speeds = ctrl.rotor_speeds_output_port
    measured_speeds = getattr(ctrl, "measured_rotor_speeds_input_port", None)
    if measured_speeds is not None:
        from quad_drake.controller.rotor_loop import check_rotor_loop

        check_rotor_loop(ctrl.gains, ctrl.params, motor_time_constant)
    if motor_time_constant > 0:
        from quad_drake.disturbances import MotorDynamics

        motor = b.AddNamedSystem(
            "motor_dynamics", MotorDynamics(motor_time_constant, plant.hover_rotor_speeds())
        )
        b.Connect(rotor_speeds, motor.rotor_speed_commands_input_port)
        rotor_speeds = motor.rotor_speeds_output_port
    if measured_speeds is not None:
        b.Connect(rotor_speeds, measured_speeds)  # the rotor-speed loop reads the motors
    if observer is not None:
        b.Connect(rotor_speeds, observer.rotor_speeds_input_port)
    b.Connect(rotor_speeds, plant.rotor_speeds_input_port)
    diagram = b.Build()
    diagram.set_name("hover_loop")
    return diagram, plant, ctrl


def continuous_state_names(diagram) -> tuple[str, ...]:
    """Names of a diagram's continuous states in Drake's order (leaf systems depth-first)."""
    names = []

    def visit(system):
        children = system.GetSystems() if hasattr(system, "GetSystems") else None
        if children:
            for child in children:
                visit(child)
            return
        n = system.num_continuous_states()
        known = _STATE_NAMES_OF_SYSTEM.get(system.get_name())
        if n and known and len(known) == n:
            names.extend(known)
        else:
            names.extend(f"{system.get_name()}[{i}]" for i in range(n))

    visit(diagram)
    return tuple(names)


class NotAnEquilibrium(ValueError):
    """The hover operating point is not an equilibrium of the closed loop."""


def linearize_closed_loop_at_hover(
    params: QuadrotorParams | None = None,
    gains=None,
    *,
    model: str = "newton_euler",
    position=(0.0, 0.0, 1.0),
    yaw: float = 0.0,
    motor_time_constant: float = 0.0,
    equilibrium_tolerance: float = 1e-6,
    controller=None,
) -> LinearModel:
    """Linearizes plant + controller at hover with Drake's Linearize (AutoDiffXd).

    The operating point is the hover equilibrium: the plant at the reference,
    level, at rest, with the integrals at zero (and the motors, with
    ``motor_time_constant`` [s] > 0, at the hover speed: 4 more states; see
    build_hover_loop). Nothing is simulated, so stiff gains cannot stall it.
    controller: a ControllerChoice for a peer controller (see build_hover_loop).
    Raises NotAnEquilibrium (a ValueError) naming the state whose derivative
    is largest when some |derivative| exceeds ``equilibrium_tolerance``.
    """
    diagram, plant, _ = build_hover_loop(
        params,
        gains,
        model=model,
        position=position,
        yaw=yaw,
        motor_time_constant=motor_time_constant,
        controller=controller,
    )
    context = diagram.CreateDefaultContext()
    x_plant = np.zeros(12)
    x_plant[0:3] = position
    x_plant[5] = yaw
    plant.SetFromEuler(plant.GetMyMutableContextFromRoot(context), x_plant)
    names = continuous_state_names(diagram)
    residual = diagram.EvalTimeDerivatives(context).CopyToVector()
    worst = int(np.argmax(np.abs(residual)))
    if not abs(residual[worst]) <= equilibrium_tolerance:
        raise NotAnEquilibrium(
            f"hover at {list(position)} m, yaw {yaw:g} rad is not an equilibrium of the closed "
            f"loop: d/dt {names[worst]} = {residual[worst]:.3g} (tolerance "
            f"{equilibrium_tolerance:g})"
        )
    lin = Linearize(diagram, context, equilibrium_check_tolerance=equilibrium_tolerance)
    x0 = context.get_continuous_state_vector().CopyToVector()
    A, B = lin.A(), lin.B()
    if model == "quaternion":
        # The plant's 13 states to the 12 Euler coordinates, the others as they are.
        at = state_indices(diagram, plant)
        T_plant, T_plus_plant = _euler_tangent_maps(plant, x_plant)
        n = A.shape[0]
        T = np.zeros((n - 1, n))
        T_plus = np.zeros((n, n - 1))
        T[at.start : at.start + 12, at] = T_plant
        T_plus[at, at.start : at.start + 12] = T_plus_plant
        rest = [i for i in range(n) if not at.start <= i < at.stop]
        T[[at.start + 12 + k for k in range(len(rest))], rest] = 1.0
        T_plus[rest, [at.start + 12 + k for k in range(len(rest))]] = 1.0
        A, B = T @ A @ T_plus, T @ B
        x0 = np.concatenate([x0[: at.start], x_plant, x0[at.stop :]])
        names = names[: at.start] + STATE_NAMES + names[at.stop :]
    return LinearModel(A=A, B=B, state_names=names, input_names=(), x0=x0, u0=np.zeros(0))


def _euler_tangent_maps(plant, x_euler):
    """(T, T+) at the Euler 12-state x_euler of a quaternion plant: T = d(euler_view)/dx_q
    (12 x 13) and T+ = d(plant_state_from_euler)/dx (13 x 12), both by AutoDiffXd."""
    view = bind(rotation.euler_view, "drake")
    T = jacobian(lambda x: np.array(view(x)), plant.plant_state_from_euler(x_euler))
    return T, jacobian(lambda x: plant_state_from_euler(x, "quaternion"), x_euler)


def label_modes(model: LinearModel) -> tuple[np.ndarray, list[str]]:
    """Eigenvalues of A, each labelled with the channel its mode lives in.

    States are grouped into channels (x-pitch, y-roll, z, yaw: at hover x
    couples only with pitch and y only with roll). When A has no entries
    between channels (true at hover), each eigenvalue is computed from its
    channel's block, so the label is exact even for the repeated eigenvalues
    of the symmetric x and y channels. Otherwise a mode is labelled by the
    channel holding most of its eigenvector. The state with the largest share
    of the eigenvector follows in brackets. With the motor lag, its states
    are first replaced by the rotor-speed combinations of _ROTOR_COMBINATIONS
    (an orthonormal change of coordinates), which belong to one channel each.
    """
    names, A = list(model.state_names), model.A
    if all(n in names for n in _MOTOR_STATES):
        motor = [names.index(n) for n in _MOTOR_STATES]
        T = np.eye(len(names))
        T[np.ix_(motor, motor)] = [row for _, row in _ROTOR_COMBINATIONS.values()]
        A = T @ A @ T.T
        for i, combination in zip(motor, _ROTOR_COMBINATIONS):
            names[i] = combination
    channels = [_CHANNEL_OF_STATE.get(n, n) for n in names]
    groups = {c: [i for i, ci in enumerate(channels) if ci == c] for c in dict.fromkeys(channels)}
    scale = max(np.max(np.abs(A)), 1.0)
    coupled = any(
        np.max(
            np.abs(A[np.ix_(rows, [j for j in range(len(names)) if j not in rows])]), initial=0.0
        )
        > 1e-9 * scale
        for rows in groups.values()
    )
    entries = []
    if not coupled:
        for channel, rows in groups.items():
            ev, vecs = np.linalg.eig(A[np.ix_(rows, rows)])
            for k in range(len(ev)):
                dominant = names[rows[int(np.argmax(np.abs(vecs[:, k])))]]
                entries.append((ev[k], f"{channel} ({dominant})"))
    else:
        ev, vecs = np.linalg.eig(A)
        for k in range(len(ev)):
            share = np.abs(vecs[:, k]) ** 2
            weight = {c: share[rows].sum() for c, rows in groups.items()}
            channel = max(weight, key=lambda c: weight[c])
            entries.append((ev[k], f"{channel} ({names[int(np.argmax(share))]})"))
    entries.sort(key=lambda e: (e[0].real, e[0].imag))
    return np.array([e[0] for e in entries]), [e[1] for e in entries]


class ClosedLoopUnstable(RuntimeError):
    """The closed loop has an eigenvalue with Re >= 0 at hover; ``report`` holds the table."""

    def __init__(self, message: str, report: str):
        super().__init__(message)
        self.report = report


def closed_loop_data(
    *,
    params: QuadrotorParams | None = None,
    gains=None,
    gains_file=None,
    model: str = "newton_euler",
    motor_time_constant: float = 0.0,
    controller=None,
) -> dict:
    """The closed-loop hover linearization and its labelled modes (see closed_loop_report).

    controller: a quad_drake.controller.select.ControllerChoice for a peer
    controller (default: integral backstepping with ``gains``).

    Keys: gains, linear_model, eigenvalues, labels, max_real_part [1/s],
    min_damping_ratio, and "json": the same as plain JSON-ready values.
    """
    from quad_drake.controller import BacksteppingGains

    if gains is None:
        gains = BacksteppingGains.from_yaml(gains_file) if gains_file else BacksteppingGains()
    lin = linearize_closed_loop_at_hover(
        params, gains, model=model, motor_time_constant=motor_time_constant, controller=controller
    )
    ev, labels = label_modes(lin)
    table = mode_table(ev, labels)
    worst = float(max(ev.real))
    zeta = float(min(r["damping_ratio"] for r in table))
    modes = [
        {
            "real": r["eigenvalue"].real,
            "imag": r["eigenvalue"].imag,
            "damping_ratio": r["damping_ratio"],
            "time_constant_s": r["time_constant"],
            "mode": r["label"],
        }
        for r in table
    ]
    kind = "backstepping" if controller is None else controller.kind
    return {
        "gains": gains,
        "controller": kind,
        "linear_model": lin,
        "eigenvalues": ev,
        "labels": labels,
        "max_real_part": worst,
        "min_damping_ratio": zeta,
        "json": {
            "loop": "closed",
            "model": model,
            "controller": kind,
            "motor_time_constant_s": motor_time_constant,
            "states": list(lin.state_names),
            "modes": modes,
            "max_real_part": worst,
            "min_damping_ratio": zeta,
            "stable": worst < 0,
        },
    }


def closed_loop_report(
    *,
    params: QuadrotorParams | None = None,
    gains=None,
    gains_file=None,
    model: str = "newton_euler",
    motor_time_constant: float = 0.0,
    raise_if_unstable: bool = False,
    data: dict | None = None,
) -> str:
    """Text report of the closed-loop hover linearization (eigenvalues by mode).

    ``motor_time_constant`` [s] > 0 includes the rotors' first-order lag.
    data: a closed_loop_data result to report (then the other arguments are
    not used). With ``raise_if_unstable``, an eigenvalue with Re >= 0 raises
    ClosedLoopUnstable (its message names the mode; ``report`` is the text).
    """
    if data is None:
        data = closed_loop_data(
            params=params,
            gains=gains,
            gains_file=gains_file,
            model=model,
            motor_time_constant=motor_time_constant,
        )
    gains, lin, facts = data["gains"], data["linear_model"], data["json"]
    ev, labels = data["eigenvalues"], data["labels"]
    worst, zeta, tau = (
        data["max_real_part"],
        data["min_damping_ratio"],
        facts["motor_time_constant_s"],
    )
    law = (
        f"integral backstepping, attitude derivatives "
        f"{gains.effective_attitude_derivatives!r}, paper_faithful={gains.paper_faithful}"
        if data.get("controller", "backstepping") == "backstepping"
        else {"lqr": "LQR about hover", "geometric": "geometric on SO(3)"}[data["controller"]]
    )
    lines = [
        f"closed loop (plant model {facts['model']!r} + {law}"
        + (f", motor lag {tau:g} s" if tau > 0 else "")
        + f") at hover: {len(lin.state_names)} states",
        "states: " + ", ".join(lin.state_names),
        "",
        format_eigenvalues(ev, labels),
        "",
        f"max real part {worst:.5g} 1/s ({'stable' if worst < 0 else 'NOT stable'}), "
        f"min damping ratio {zeta:.3f}",
    ]
    report = "\n".join(lines)
    if raise_if_unstable and worst >= 0:
        raise ClosedLoopUnstable(unstable_message(data), report)
    return report


def unstable_message(data: dict) -> str:
    """The mode with the largest real part, in words (for an unstable closed loop)."""
    ev, labels = data["eigenvalues"], data["labels"]
    k = int(np.argmax(ev.real))
    return (
        f"the closed loop is unstable at hover: eigenvalue {ev[k]:.5g} 1/s in the {labels[k]} mode"
    )
