"""FusedQuadrotorLoop: plant and controller in one LeafSystem with a compiled derivative."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.controller.rotor_loop import check_rotor_loop
from quad_drake.laws import bind, closed_loop, warm_up
from quad_drake.laws.backstepping import backstepping_states
from quad_drake.laws.closed_loop import (
    CONTROLLER_BACKSTEPPING,
    CONTROLLER_GEOMETRIC,
    CONTROLLER_LQR,
    N_OUTPUTS,
)
from quad_drake.laws.geometric import N_GEOMETRIC
from quad_drake.laws.layout import backstepping_switches, gain_vector, vehicle_vector
from quad_drake.laws.rotation import (
    N_KINEMATICS,
    euler_view,
    kinematics_from_euler,
    kinematics_from_quaternion,
    specific_force,
)
from quad_drake.params import QuadrotorParams
from quad_drake.plant import PLANT_MODELS, plant_state_from_euler, state_size

__all__ = [
    "FusedQuadrotorLoop",
    "loop_parameters",
    "initial_loop_state",
    "reads_jerk_snap",
    "reads_crackle",
]


def _controller_parameters(controller) -> tuple:
    """closed_loop's (kind, K (4, 15), k (N_GEOMETRIC), switch, states) for ``controller``:
    None (integral backstepping), an LqrController or a GeometricController (float)."""
    from quad_drake.controller.lqr import LqrController

    K, k = np.zeros((4, 15)), np.zeros(N_GEOMETRIC)
    if controller is None:
        return CONTROLLER_BACKSTEPPING, K, k, 0, 0
    states = 3 if controller._integral else 0
    if isinstance(controller, LqrController):
        gain, _, use_js = controller.law_parameters
        K[:, : gain.shape[1]] = gain
        return CONTROLLER_LQR, K, k, int(use_js), states
    _, gains, source = controller.law_parameters
    return CONTROLLER_GEOMETRIC, K, np.array(gains, float), int(source), states


def loop_parameters(
    params: QuadrotorParams,
    gains: BacksteppingGains,
    plant_params: QuadrotorParams,
    model: str,
    motor_time_constant: float,
    controller=None,
) -> np.ndarray:
    """closed_loop's packed parameters (laws.closed_loop.pack_parameters) for the
    controller's vehicle model ``params`` (a peer ``controller``'s own instead), ``gains``,
    the simulated vehicle ``plant_params``, the plant ``model`` and the motor lag [s]."""
    if controller is not None:
        params = controller.params
    kind, K, k, switch, states = _controller_parameters(controller)
    return closed_loop.pack_parameters(
        np.array(vehicle_vector(params)),
        np.array(gain_vector(gains)),
        np.array(backstepping_switches(gains, params), dtype=np.int64),
        np.array(vehicle_vector(plant_params)),
        model == "paper",
        model == "quaternion",
        motor_time_constant,
        kind,
        K,
        k,
        switch,
        states,
    )


def reads_jerk_snap(gains: BacksteppingGains, controller=None) -> bool:
    """Whether the controller (backstepping with ``gains``, or a peer) reads the
    reference's jerk and snap."""
    if controller is not None:
        return controller.needs_jerk_snap
    return gains.effective_attitude_derivatives == "flatness"


def reads_crackle(gains: BacksteppingGains, controller=None) -> bool:
    """Whether the controller reads the reference's crackle: the backstepping law with the
    rotor-speed loop (laws.rotor_loop)."""
    return controller is None and gains.rotor_speed_loop


def initial_loop_state(parameters: np.ndarray, hover_rotor_speed: float) -> np.ndarray:
    """The closed loop's state at rest for its packed ``parameters`` (loop_parameters):
    zeros, and the rotors at ``hover_rotor_speed`` [rad/s] when there is a motor lag."""
    if parameters[closed_loop.P_KIND] == CONTROLLER_BACKSTEPPING:
        controller = backstepping_states(parameters[closed_loop.P_S : closed_loop.P_PV])
    else:
        controller = int(parameters[closed_loop.P_STATES])
    motor = parameters[closed_loop.P_TAU] > 0
    quaternion = parameters[closed_loop.P_QUATERNION] != 0
    plant = closed_loop.plant_size(quaternion)
    x0 = np.zeros(plant + controller + (4 if motor else 0))
    x0[:plant] = plant_state_from_euler(
        np.zeros(12), "quaternion" if quaternion else "newton_euler"
    )
    if motor:
        x0[-4:] = hover_rotor_speed
    return x0


class FusedQuadrotorLoop(LeafSystem):
    """Plant and integral backstepping controller as one system (the fast path).

    .. pydrake_system::

        name: FusedQuadrotorLoop
        input_ports:
        - reference
        - yaw_reference
        - reference_jerk_snap (flatness mode only)
        - reference_crackle (rotor-speed loop only)
        - disturbance
        - measured_state
        - wind_velocity
        output_ports:
        - state
        - kinematics
        - specific_force
        - rotor_speeds
        - thrust_and_torques
        - attitude_reference
        - actual_rotor_speeds (with motor lag only)

    The ports mean what they mean on QuadrotorPlant and
    IntegralBacksteppingController: reference (9) [m, m/s, m/s^2],
    yaw_reference (1) [rad], reference_jerk_snap (6) [m/s^3, m/s^4],
    reference_crackle (3) [m/s^5], disturbance (6) world force [N] then body torque [N m] (unconnected:
    zero), measured_state (12) the Euler 12-state as the controller sees it (a
    sensor's output; unconnected: the true state); state (12) the plant's
    Euler view (QuadrotorPlant's "state"), kinematics (18) and specific_force
    (3) [m/s^2] as QuadrotorPlant's, wind_velocity (3) [m/s] the air's
    velocity the aerodynamics see (unconnected: still air), rotor_speeds (4)
    the commanded speeds [rad/s], thrust_and_torques (4)
    U1..U4 [N, N, N, N m],
    attitude_reference (3) [rad]; actual_rotor_speeds (4) [rad/s] are the
    motor lag's states.

    The controller is the integral backstepping one of ``params`` and
    ``gains``, or ``controller``: a (float) LqrController or
    GeometricController, whose law and parameters it takes.

    Continuous state: the plant's first (12, or 13 for model "quaternion":
    QuadrotorPlant's state, so whatever reads the plant's state from the
    context reads them), then the controller's (backstepping:
    the position and attitude integrals (3 + 3) and the command filter's 4 in
    "filter" mode; a peer: its 3 integrals if it has them), and the 4 actual
    rotor speeds when motor_time_constant > 0 (default: the plant's hover
    speed). The derivative is quad_drake.laws.closed_loop.closed_loop, the
    composition of the laws the modular systems evaluate, compiled with
    numba. Float only: for linearization use the modular diagram.
    """

    def __init__(
        self,
        params: QuadrotorParams | None = None,
        gains: BacksteppingGains | None = None,
        *,
        plant_params: QuadrotorParams | None = None,
        model: str = "newton_euler",
        motor_time_constant: float = 0.0,
        controller=None,
    ):
        LeafSystem.__init__(self)
        if model not in PLANT_MODELS:
            raise ValueError(
                f"FusedQuadrotorLoop model = {model!r}: valid models are {', '.join(PLANT_MODELS)}"
            )
        if not (motor_time_constant >= 0 and math.isfinite(motor_time_constant)):
            raise ValueError(
                f"FusedQuadrotorLoop motor_time_constant = "
                f"{motor_time_constant!r}: must be a finite number >= 0 (s)"
            )
        self.params = (params or QuadrotorParams()).validate()
        self.gains = g = (gains or BacksteppingGains()).validate()
        self.plant_params = (plant_params or self.params).validate()
        self.model = model
        self.controller = controller
        if controller is not None:  # the peer's own vehicle model
            self.params = controller.params
        self._law = bind(closed_loop.packed_closed_loop, "numba")
        self._outputs_law = bind(closed_loop.closed_loop_outputs, "numba")
        self.motor_time_constant = float(motor_time_constant)
        check_rotor_loop(g, self.params, self.motor_time_constant, controller)
        self._parameters = loop_parameters(
            self.params, g, self.plant_params, model, self.motor_time_constant, controller
        )

        self.reference_input_port = self.DeclareVectorInputPort("reference", 9)
        self.yaw_reference_input_port = self.DeclareVectorInputPort("yaw_reference", 1)
        self.reference_jerk_snap_input_port = (
            self.DeclareVectorInputPort("reference_jerk_snap", 6)
            if reads_jerk_snap(g, controller)
            else None
        )
        self.reference_crackle_input_port = (
            self.DeclareVectorInputPort("reference_crackle", 3)
            if reads_crackle(g, controller)
            else None
        )
        self.disturbance_input_port = self.DeclareVectorInputPort("disturbance", 6)
        self.measured_state_input_port = self.DeclareVectorInputPort("measured_state", 12)
        self.wind_velocity_input_port = self.DeclareVectorInputPort("wind_velocity", 3)
        x0 = initial_loop_state(self._parameters, self.plant_params.hover_rotor_speed())
        self._n = n = x0.size
        self.state_size = state_size(model)
        self.DeclareContinuousState(BasicVector(x0))
        self._zeros3, self._zeros6, self._true_state = np.zeros(3), np.zeros(6), np.zeros(0)
        self._js = np.zeros(9)  # the law's jerk, snap and crackle
        self._xdot, self._outputs_scratch = np.empty(n), np.empty(N_OUTPUTS)
        # Compile (or load from numba's cache) now, at build time: a first
        # compile inside a simulation would take seconds of its wall time.
        for xm in (self._true_state, np.zeros(12)):
            self._law(
                x0,
                xm,
                np.zeros(9),
                self._js,
                0.0,
                self._zeros6,
                self._zeros3,
                self._parameters,
                np.empty(n),
                np.empty(N_OUTPUTS),
            )
        warm_up(
            self._outputs_law,
            x0[None, :].copy(),
            np.zeros((1, 0)),
            np.zeros((1, 9)),
            np.zeros((1, 9)),
            0.0,
            np.zeros((1, 6)),
            np.zeros((1, 3)),
            self._parameters,
            np.empty(n),
            np.empty((1, N_OUTPUTS)),
        )
        self._euler_view = bind(euler_view, "numba") if model == "quaternion" else None
        if self._euler_view is not None:
            warm_up(self._euler_view, x0)
        # One evaluation per context gives the derivative and all three logged
        # outputs: [xdot (n), rotor_speeds, thrust_and_torques, attitude_reference].
        self._evaluation = self.DeclareCacheEntry(
            "fused closed-loop evaluation",
            ValueProducer(
                allocate=lambda: AbstractValue.Make(np.zeros(n + N_OUTPUTS)), calc=self._evaluate
            ),
        )
        state_only = {self.xc_ticket()}
        self.state_output_port = self.DeclareVectorOutputPort(
            "state", 12, self._calc_state, prerequisites_of_calc=state_only
        )
        for name, size, start in (
            ("rotor_speeds", 4, n),
            ("thrust_and_torques", 4, n + 4),
            ("attitude_reference", 3, n + 8),
        ):
            port = self.DeclareVectorOutputPort(
                name,
                size,
                lambda context, output, a=start, b=start + size: output.SetFromVector(
                    self._evaluation.Eval(context)[a:b]
                ),
            )
            setattr(self, f"{name}_output_port", port)
        # The plant's kinematics view and specific force, as QuadrotorPlant's (the sensors').
        quaternion = model == "quaternion"
        self._kinematics = bind(
            kinematics_from_quaternion if quaternion else kinematics_from_euler, "numba"
        )
        warm_up(self._kinematics, x0)
        # Evaluated at the sensors' rates only: pydrake.math, no compile at start-up.
        self._specific_force = bind(specific_force, "drake")
        self._velocity_at = 7 if quaternion else 6
        self.kinematics_output_port = self.DeclareVectorOutputPort(
            "kinematics",
            N_KINEMATICS,
            lambda context, output: output.SetFromVector(
                np.array(self._kinematics(context.get_continuous_state_vector().CopyToVector()))
            ),
            prerequisites_of_calc=state_only,
        )
        self.specific_force_output_port = self.DeclareVectorOutputPort(
            "specific_force", 3, self._calc_specific_force
        )
        self.actual_rotor_speeds_output_port = None
        if self.motor_time_constant > 0:
            motor_at = n - 4
            self.actual_rotor_speeds_output_port = self.DeclareVectorOutputPort(
                "actual_rotor_speeds",
                4,
                lambda context, output: output.SetFromVector(
                    context.get_continuous_state_vector().CopyToVector()[motor_at:]
                ),
                prerequisites_of_calc=state_only,
            )

    @property
    def needs_jerk_snap(self) -> bool:
        """Whether the reference_jerk_snap input exists and must be connected."""
        return self.reference_jerk_snap_input_port is not None

    @property
    def needs_crackle(self) -> bool:
        """Whether the reference_crackle input exists and must be connected."""
        return self.reference_crackle_input_port is not None

    def hover_rotor_speeds(self) -> np.ndarray:
        """The four equal rotor speeds that hold the simulated vehicle still [rad/s]."""
        return np.full(4, self.plant_params.hover_rotor_speed())

    def output_sampler(self, reference, jerk_snap, yaw: float, disturbance=None):
        """A compiled evaluation of the logged outputs at many points, for StepRecorder.

        reference: the position PiecewisePolynomial of the reference source
        (its first and second derivatives are taken as TrajectorySource does);
        jerk_snap: the jerk and snap PiecewisePolynomial (flatness law only,
        else None); yaw: the constant yaw reference [rad]; disturbance: the
        constant 6-vector or None. Returns f(times (N,), states (n, N)) ->
        {"reference", "rotor_speeds", "thrust_and_torques", "attitude_reference"}
        and "actual_rotor_speeds" with motor lag: the values the reference
        source's and this system's output ports give, without a port
        evaluation per point (measured_state unconnected).
        """
        derivatives = [reference, reference.derivative(1), reference.derivative(2)]
        snap = jerk_snap.derivative(1) if self.needs_jerk_snap else None
        crackle = jerk_snap.derivative(2) if self.needs_crackle else None
        dist = np.zeros(6) if disturbance is None else np.asarray(disturbance, float)

        def sample(times, states):
            count = len(times)
            refs = np.ascontiguousarray(np.vstack([d.vector_values(times) for d in derivatives]).T)
            jss = np.zeros((count, 9))
            if self.needs_jerk_snap:
                jss[:, 0:3], jss[:, 3:6] = (
                    jerk_snap.vector_values(times).T,
                    snap.vector_values(times).T,
                )
            if self.needs_crackle:
                jss[:, 6:9] = crackle.vector_values(times).T
            outputs = np.empty((count, N_OUTPUTS))
            rows = np.ascontiguousarray(states.T)
            self._outputs_law(
                rows,
                np.zeros((count, 0)),
                refs,
                jss,
                float(yaw),
                np.ascontiguousarray(np.tile(dist, (count, 1))),
                np.zeros((count, 3)),
                self._parameters,
                np.empty(self._n),
                outputs,
            )
            data = {
                "reference": refs.T,
                "rotor_speeds": outputs[:, 0:4].T,
                "thrust_and_torques": outputs[:, 4:8].T,
                "attitude_reference": outputs[:, 8:11].T,
            }
            if self.motor_time_constant > 0:
                data["actual_rotor_speeds"] = states[self._n - 4 :]
            return data

        return sample

    def _evaluate(self, context, value):
        """The cache entry's calc: xdot and the logged outputs into the value's array."""
        result = value.get_mutable_value()
        self._evaluate_into(context, result[: self._n], result[self._n :])

    def _evaluate_into(self, context, xdot, outputs):
        x = context.get_continuous_state_vector().CopyToVector()
        js = self._js
        if self.needs_jerk_snap:
            js[0:6] = self.reference_jerk_snap_input_port.Eval(context)
        if self.needs_crackle:
            js[6:9] = self.reference_crackle_input_port.Eval(context)
        port = self.disturbance_input_port
        dist = port.Eval(context) if port.HasValue(context) else self._zeros6
        port = self.measured_state_input_port
        xm = port.Eval(context) if port.HasValue(context) else self._true_state
        port = self.wind_velocity_input_port
        air = port.Eval(context) if port.HasValue(context) else self._zeros3
        self._law(
            x,
            xm,
            self.reference_input_port.Eval(context),
            js,
            self.yaw_reference_input_port.Eval(context)[0],
            dist,
            air,
            self._parameters,
            xdot,
            outputs,
        )

    def _calc_specific_force(self, context, output):
        # The derivative from the one evaluation of the closed loop.
        at = self._velocity_at
        a = self._evaluation.Eval(context)[at : at + 3].tolist()
        output.SetFromVector(
            np.array(
                self._specific_force(
                    self._kinematics(context.get_continuous_state_vector().CopyToVector()),
                    *a,
                    self.plant_params.gravity,
                )
            )
        )

    def _calc_state(self, context, output):
        x = context.get_continuous_state_vector().CopyToVector()
        output.SetFromVector(x[:12] if self._euler_view is None else np.array(self._euler_view(x)))

    def DoCalcTimeDerivatives(self, context, derivatives):
        # Computed here rather than through the outputs' cache entry: during a simulation
        # only the derivative is asked for (the logs are sampled afterwards), and the
        # entry's bookkeeping would cost more than the compiled law.
        self._evaluate_into(context, self._xdot, self._outputs_scratch)
        derivatives.get_mutable_vector().SetFromVector(self._xdot)
