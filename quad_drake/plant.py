"""Quadrotor rigid-body plant (equations.md §1) as a scalar-generic Drake system."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.kinds import PLANT_MODELS
from quad_drake.laws import bind, quaternion_body, rigid_body, rotation, target_for, warm_up
from quad_drake.laws.layout import vehicle_vector
from quad_drake.laws.rigid_body import euler_rate_coupling, inverse_euler_rate_map
from quad_drake.params import QuadrotorParams

__all__ = [
    "QuadrotorPlant",
    "QuadrotorPlant_",
    "PLANT_MODELS",
    "STATE_NAMES",
    "QUATERNION_STATE_NAMES",
    "KINEMATICS_NAMES",
    "ROTOR_NAMES",
    "quadrotor_derivatives",
    "thrust_and_torques",
    "euler_rate_coupling",
    "inverse_euler_rate_map",
    "state_size",
    "plant_state_from_euler",
    "euler_states",
    "KinematicsFromEuler",
    "KinematicsFromEuler_",
]

#: The Euler 12-state's order (the same as pydrake.examples.QuadrotorPlant): the
#: state of the "newton_euler" and "paper" models, and every plant's "state" output.
STATE_NAMES = (
    "x",
    "y",
    "z",
    "roll",
    "pitch",
    "yaw",
    "xdot",
    "ydot",
    "zdot",
    "rolldot",
    "pitchdot",
    "yawdot",
)
#: The "quaternion" model's state: position, unit quaternion (w, x, y, z; body to
#: world), velocity, body rates.
QUATERNION_STATE_NAMES = (
    "x",
    "y",
    "z",
    "qw",
    "qx",
    "qy",
    "qz",
    "xdot",
    "ydot",
    "zdot",
    "p",
    "q",
    "r",
)
#: The "kinematics" output: position, velocity, the rotation's columns, body rates.
KINEMATICS_NAMES = (
    "x",
    "y",
    "z",
    "xdot",
    "ydot",
    "zdot",
    "R00",
    "R10",
    "R20",
    "R01",
    "R11",
    "R21",
    "R02",
    "R12",
    "R22",
    "p",
    "q",
    "r",
)
ROTOR_NAMES = ("omega1", "omega2", "omega3", "omega4")
_NO_DISTURBANCE, _STILL_AIR = np.zeros(6), np.zeros(3)


def state_size(model: str) -> int:
    """The number of continuous states of the plant ``model`` (12, or 13 for quaternion)."""
    return rotation.N_QUATERNION_STATE if model == "quaternion" else 12


def plant_state_from_euler(x, model: str) -> np.ndarray:
    """The plant state of ``model`` that the Euler 12-state ``x`` describes (any scalar)."""
    x = np.asarray(x)
    x = x.astype(float) if x.dtype != object else x
    if model != "quaternion":
        return x.copy()
    q = rotation.quaternion_from_euler(x[3], x[4], x[5])
    rates = rotation.kinematics_from_euler(x)[15:]
    return np.array([*x[:3], *q, *x[6:9], *rates], dtype=x.dtype)


def euler_states(states, model: str) -> np.ndarray:
    """The Euler view (12, N) of the plant states (state_size(model), N) of ``model``."""
    states = np.asarray(states, float)
    if model != "quaternion":
        return states[:12]
    view = bind(rotation.euler_view, "numba")
    return np.array([view(column) for column in np.ascontiguousarray(states.T)]).reshape(-1, 12).T


def thrust_and_torques(rotor_speeds, params: QuadrotorParams):
    """Eq. 10 on squared speeds: (U1 [N], U2 [N], U3 [N], U4 [N m], Omega_r [rad/s])."""
    w = rotor_speeds
    v = vehicle_vector(params)
    U = rigid_body.thrust_and_torques(w[0] * w[0], w[1] * w[1], w[2] * w[2], w[3] * w[3], v)
    return (*U, rigid_body.rotor_speed_sum(w[0], w[1], w[2], w[3], v))


def quadrotor_derivatives(
    state,
    rotor_speeds,
    disturbance,
    params: QuadrotorParams,
    model: str = "newton_euler",
    wind_velocity=(0.0, 0.0, 0.0),
):
    """Time derivative of the plant state (equations.md §1.4, §1.5 or §10), any scalar.

    state: for "newton_euler" and "paper" [x, y, z, roll, pitch, yaw, xdot,
    ydot, zdot, rolldot, pitchdot, yawdot] in m, rad, m/s, rad/s (world
    frame, z up, ZYX); for "quaternion" QUATERNION_STATE_NAMES (m, -, m/s,
    rad/s); rotor_speeds: omega_1..4 [rad/s]; disturbance: world force [N]
    then body torque [N m]; model: "newton_euler" (exact rigid body), "paper"
    (small-angle Eq. 11, corrected) or "quaternion" (the exact rigid body
    without a singularity); wind_velocity [m/s] (world), which params.aero's
    aerodynamics (§11) see. The laws: quad_drake.laws.rigid_body and
    quad_drake.laws.quaternion_body.
    """
    if model not in PLANT_MODELS:
        raise ValueError(f"model = {model!r}: valid models are {', '.join(PLANT_MODELS)}")
    w = rotor_speeds
    if model == "quaternion":
        return np.array(
            quaternion_body.quaternion_body_derivatives(
                state, w[0], w[1], w[2], w[3], disturbance, wind_velocity, vehicle_vector(params)
            )
        )
    return np.array(
        rigid_body.rigid_body_derivatives(
            state,
            w[0],
            w[1],
            w[2],
            w[3],
            disturbance,
            wind_velocity,
            vehicle_vector(params),
            model == "paper",
        )
    )


@TemplateSystem.define("QuadrotorPlant_")
def QuadrotorPlant_(T):

    class Impl(LeafSystem_[T]):
        """Quadrotor rigid body driven by rotor speeds (equations.md §1).

        .. pydrake_system::

            name: QuadrotorPlant
            input_ports:
            - rotor_speeds
            - disturbance
            - wind_velocity
            output_ports:
            - state
            - kinematics
            - specific_force

        - rotor_speeds (4): omega_1..4 [rad/s], in the airframe's rotor order
          (params.rotor_angles, rotor_spins). OS4: rotor 1 front (+x_B), 2
          right, 3 rear, 4 left; rotors 1 and 3 spin clockwise seen from above.
        - disturbance (6): world-frame force [N] then body-frame torque [N m];
          unconnected means zero.
        - wind_velocity (3): the air's velocity [m/s], world frame; the
          aerodynamics of params.aero (§11) act on the airspeed relative to it.
          Unconnected means still air; without aerodynamic coefficients it is
          not read.
        - state (12): the Euler view [x, y, z, roll, pitch, yaw, xdot, ydot,
          zdot, rolldot, pitchdot, yawdot] (m, rad, m/s, rad/s; world frame z
          up, ZYX Euler angles). For the Euler models it is the continuous
          state itself; for "quaternion" it is computed from it
          (laws.rotation.euler_view; its rates are singular at 90 deg pitch).
        - kinematics (18): [p (3) m, v (3) m/s, R's columns (9), body rates
          (3) rad/s] (KINEMATICS_NAMES), the view without a singularity
          (laws.rotation).
        - specific_force (3): R^T (a + g e_z) [m/s^2], body frame: what an
          accelerometer at the centre of mass measures (quad_drake.sensors).
        state and kinematics depend on the state only (no direct feedthrough);
        specific_force on the inputs too.

        Continuous state: the Euler 12-state for ``model`` "newton_euler" (the
        full rigid body with gyroscopic rotor term, §1.4) or "paper" (the
        small-angle model of Eq. 11, corrected); for "quaternion" (§10) the 13
        of QUATERNION_STATE_NAMES, the quaternion's norm held at 1 by a
        stabilizing term in its rate (laws.rotation.quaternion_rate).
        """

        def _construct(
            self, params: QuadrotorParams | None = None, model: str = "newton_euler", converter=None
        ):
            LeafSystem_[T].__init__(self, converter)
            if model not in PLANT_MODELS:
                raise ValueError(
                    f"QuadrotorPlant model = {model!r}: valid models are {', '.join(PLANT_MODELS)}"
                )
            self.params = (params or QuadrotorParams()).validate()
            self.model = model
            target = target_for(T)
            self._vehicle = np.array(vehicle_vector(self.params))
            self._quaternion = model == "quaternion"
            self.state_size = state_size(model)
            at_rest = plant_state_from_euler(np.zeros(12), model)
            if self._quaternion:
                self._law = law = bind(quaternion_body.quaternion_body_derivatives, target)
                self._kinematics = bind(rotation.kinematics_from_quaternion, target)
                self._euler_view = bind(rotation.euler_view, target)
                warm_up(
                    law, at_rest, 0.0, 0.0, 0.0, 0.0, _NO_DISTURBANCE, _STILL_AIR, self._vehicle
                )
                warm_up(self._euler_view, at_rest)
            else:
                law, paper = bind(rigid_body.rigid_body_derivatives, target), model == "paper"
                self._law = lambda x, w0, w1, w2, w3, d, a, v: law(
                    x, w0, w1, w2, w3, d, a, v, paper
                )
                self._kinematics = bind(rotation.kinematics_from_euler, target)
                warm_up(
                    law,
                    at_rest,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    _NO_DISTURBANCE,
                    _STILL_AIR,
                    self._vehicle,
                    paper,
                )
            warm_up(self._kinematics, at_rest)
            # Evaluated at the sensors' rates only: pydrake.math, no compile at start-up.
            self._specific_force = bind(rotation.specific_force, "drake")
            self.rotor_speeds_input_port = self.DeclareVectorInputPort("rotor_speeds", 4)
            self.disturbance_input_port = self.DeclareVectorInputPort("disturbance", 6)
            self.wind_velocity_input_port = self.DeclareVectorInputPort("wind_velocity", 3)
            state_index = self.DeclareContinuousState(BasicVector_[T](at_rest))
            state_only = {self.xc_ticket()}
            if self._quaternion:
                self.state_output_port = self.DeclareVectorOutputPort(
                    "state",
                    12,
                    lambda context, output: output.SetFromVector(
                        np.array(self._euler_view(self._state(context)))
                    ),
                    state_only,
                )
            else:
                self.state_output_port = self.DeclareStateOutputPort("state", state_index)
            self.kinematics_output_port = self.DeclareVectorOutputPort(
                "kinematics",
                rotation.N_KINEMATICS,
                lambda context, output: output.SetFromVector(
                    np.array(self._kinematics(self._state(context)))
                ),
                state_only,
            )
            self.specific_force_output_port = self.DeclareVectorOutputPort(
                "specific_force", 3, self._calc_specific_force
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.model, converter=converter)

        @staticmethod
        def _state(context):
            return context.get_continuous_state_vector().CopyToVector()

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = self._state(context)
            w = self.rotor_speeds_input_port.Eval(context)
            port = self.disturbance_input_port
            dist = port.Eval(context) if port.HasValue(context) else _NO_DISTURBANCE
            port = self.wind_velocity_input_port
            air = port.Eval(context) if port.HasValue(context) else _STILL_AIR
            derivatives.get_mutable_vector().SetFromVector(
                np.array(self._law(x, w[0], w[1], w[2], w[3], dist, air, self._vehicle))
            )

        def _calc_specific_force(self, context, output):
            # From the derivative itself. Plain scalars (tolist): Drake also evaluates this on
            # a context it has allocated but not yet filled (NaN), where NumPy would warn.
            at = 7 if self._quaternion else 6
            a = self.EvalTimeDerivatives(context).CopyToVector()[at : at + 3].tolist()
            output.SetFromVector(
                np.array(
                    self._specific_force(
                        self._kinematics(self._state(context)), *a, self.params.gravity
                    )
                )
            )

        def plant_state_from_euler(self, x) -> np.ndarray:
            """This plant's state for the Euler 12-state ``x`` (module function)."""
            return plant_state_from_euler(x, self.model)

        def SetFromEuler(self, context, x) -> None:
            """Sets ``context``'s state to the attitude and motion of the Euler 12-state x."""
            context.SetContinuousState(self.plant_state_from_euler(x))

        def hover_rotor_speeds(self) -> np.ndarray:
            """The four equal rotor speeds that hold the vehicle still [rad/s]."""
            return np.full(4, self.params.hover_rotor_speed())

    return Impl


QuadrotorPlant = QuadrotorPlant_[None]


@TemplateSystem.define("KinematicsFromEuler_")
def KinematicsFromEuler_(T):

    class Impl(LeafSystem_[T]):
        """The kinematics view of an Euler 12-state (laws.rotation.kinematics_from_euler).

        .. pydrake_system::

            name: KinematicsFromEuler
            input_ports:
            - state
            output_ports:
            - kinematics

        - state (12): an Euler 12-state (STATE_NAMES), e.g. a sensor's measurement.
        - kinematics (18): KINEMATICS_NAMES, what QuadrotorPlant's kinematics
          output gives for that state. Stateless, direct feedthrough.
        """

        def _construct(self, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._law = bind(rotation.kinematics_from_euler, target_for(T))
            warm_up(self._law, np.zeros(12))
            self.state_input_port = self.DeclareVectorInputPort("state", 12)
            self.kinematics_output_port = self.DeclareVectorOutputPort(
                "kinematics",
                rotation.N_KINEMATICS,
                lambda context, output: output.SetFromVector(
                    np.array(self._law(self.state_input_port.Eval(context)))
                ),
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, converter=converter)

    return Impl


KinematicsFromEuler = KinematicsFromEuler_[None]
