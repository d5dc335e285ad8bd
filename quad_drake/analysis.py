"""Linear analysis around hover: Drake's Linearize (AutoDiffXd), controllability, eigenvalues."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.primitives import ControllabilityMatrix, Linearize

from quad_drake.params import QuadrotorParams
from quad_drake.plant import ROTOR_NAMES, STATE_NAMES, QuadrotorPlant

__all__ = [
    "LinearModel", "linearize_plant_at_hover", "controllability_rank",
    "format_matrix", "format_eigenvalues", "mode_table",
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


def linearize_plant_at_hover(params: QuadrotorParams | None = None, *,
                             model: str = "newton_euler",
                             position=(0.0, 0.0, 0.0), yaw: float = 0.0
                             ) -> LinearModel:
    """Linearizes QuadrotorPlant at hover with Drake's Linearize (AutoDiffXd).

    The operating point is zero velocity and attitude (except ``yaw`` [rad])
    at ``position`` [m], with every rotor at the hover speed [rad/s]; the
    disturbance input is left unconnected (zero). Inputs are rotor speeds.
    """
    plant = QuadrotorPlant(params, model=model)
    context = plant.CreateDefaultContext()
    x0 = np.zeros(12)
    x0[0:3] = position
    x0[5] = yaw
    u0 = plant.hover_rotor_speeds()
    context.SetContinuousState(x0)
    plant.rotor_speeds_input_port.FixValue(context, u0)
    lin = Linearize(
        plant, context,
        input_port_index=plant.rotor_speeds_input_port.get_index(),
        output_port_index=plant.state_output_port.get_index(),
        equilibrium_check_tolerance=1e-9)
    return LinearModel(A=lin.A(), B=lin.B(), state_names=STATE_NAMES,
                       input_names=ROTOR_NAMES, x0=x0, u0=u0)


def thrust_torque_input_matrix(model: LinearModel, params: QuadrotorParams) -> np.ndarray:
    """B expressed for inputs (U1 [N], U2 [N], U3 [N], U4 [N m]) instead of omega.

    omega_i = sqrt((Minv U)_i), so d omega / d U = diag(1 / (2 omega_h)) Minv.
    """
    domega_dU = np.diag(1.0 / (2.0 * model.u0)) @ params.inverse_mixing_matrix()
    return model.B @ domega_dU


def format_matrix(M: np.ndarray, row_names, col_names, *, width: int = 10,
                  precision: int = 4) -> str:
    """A table with labelled rows and columns; exact zeros print as '0'."""
    name_w = max(len(n) for n in row_names) + 1
    head = " " * name_w + "".join(f"{c:>{width}}" for c in col_names)
    lines = [head]
    for name, row in zip(row_names, M):
        cells = []
        for v in row:
            cells.append(f"{'0':>{width}}" if v == 0 else f"{v:>{width}.{precision}g}")
        lines.append(f"{name:<{name_w}}" + "".join(cells))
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
        rows.append({"eigenvalue": complex(ev), "damping_ratio": zeta,
                     "time_constant": tau,
                     "label": labels[i] if labels is not None else ""})
    return rows


def format_eigenvalues(eigenvalues: np.ndarray, labels=None) -> str:
    lines = [f"{'eigenvalue [1/s]':>26} {'damping':>8} {'tau [s]':>9}  mode"]
    for row in mode_table(eigenvalues, labels):
        ev = row["eigenvalue"]
        txt = f"{ev.real:.5g}" if ev.imag == 0 else f"{ev.real:.5g} {ev.imag:+.5g}j"
        lines.append(f"{txt:>26} {row['damping_ratio']:>8.3f} "
                     f"{row['time_constant']:>9.4g}  {row['label']}")
    return "\n".join(lines)
