"""BatchedVehicle: N vehicles under physical commands, stacked in one system with one kernel."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from quad_drake.gym import laws
from quad_drake.gym.rate_controller import BodyRateGains
from quad_drake.gym.vehicle_model import VehicleModel
from quad_drake.laws import bind
from quad_drake.laws.rotation import N_KINEMATICS
from quad_drake.params import QuadrotorParams

__all__ = ["BatchedVehicle", "MAX_VEHICLES"]

#: The most vehicles one BatchedVehicle stacks.
MAX_VEHICLES = 1_000_000


class BatchedVehicle(VehicleModel, LeafSystem):
    """``count`` vehicles under physical commands, as one system with one compiled derivative.

    .. pydrake_system::

        name: BatchedVehicle
        input_ports:
        - commands
        - disturbances
        output_ports:
        - states
        - kinematics
        - rotor_speeds

    Each vehicle is a FusedVehicle (the same level, vehicle, plant model, motor lag and
    rate gains for all); vehicle i's entries of a port are the i-th block of its size:

    - commands (4 count): per vehicle, ``level`` "thrust_rates": collective thrust [N],
      then the body-rate commands p, q, r [rad/s]; "rotor_speeds": the rotor speeds
      omega_1..4 [rad/s].
    - disturbances (6 count): per vehicle, world-frame force [N] then body-frame torque
      [N m]; unconnected: zero.
    - states (12 count): per vehicle, the plant's Euler view [x, y, z, roll, pitch, yaw,
      xdot, ydot, zdot, rolldot, pitchdot, yawdot] (m, rad, m/s, rad/s), as FusedVehicle's
      ``state``.
    - kinematics (18 count): per vehicle, FusedVehicle's kinematics view (position,
      velocity, R's columns, body rates).
    - rotor_speeds (4 count): per vehicle, the commanded rotor speeds [rad/s].

    Continuous state (count n): vehicle i's FusedVehicle state in entries
    [i n, (i + 1) n), n = ``vehicle_size``: the plant's (12, or 13 for model
    "quaternion"), then, when motor_time_constant > 0 [s], the 4 actual rotor speeds
    [rad/s] (default: every vehicle at rest at the origin, rotors at the simulated
    vehicle's hover speed). The derivative is quad_drake.gym.laws.
    batched_vehicle_derivatives, a loop of FusedVehicle's law (laws.vehicle_derivatives)
    over the vehicles, compiled with numba and compiled (or loaded from numba's cache) at
    construction. The vehicles do not interact, and the dynamics do not depend on time:
    one vehicle's slice may be set anew (``set_vehicle_state``) while the others fly on.
    No direct feedthrough to states and kinematics. Float only.
    """

    def __init__(
        self,
        count: int,
        level: str,
        params: QuadrotorParams | None = None,
        *,
        plant_params: QuadrotorParams | None = None,
        model: str = "newton_euler",
        motor_time_constant: float = 0.0,
        rate_gains: BodyRateGains | None = None,
    ):
        LeafSystem.__init__(self)
        if (
            isinstance(count, bool)
            or not isinstance(count, (int, np.integer))
            or not 1 <= count <= MAX_VEHICLES
        ):
            raise ValueError(
                f"BatchedVehicle count = {count!r}: must be an integer in 1..{MAX_VEHICLES}"
            )
        self.count = int(count)
        self._configure(
            "BatchedVehicle", level, params, plant_params, model, motor_time_constant, rate_gains
        )
        self._air = np.zeros(3)
        self._zero_disturbances = np.zeros(6 * self.count)
        one = self.initial_state(np.zeros(12))
        #: The size of one vehicle's slice of the continuous state.
        self.vehicle_size = n = one.size
        x0 = np.tile(one, self.count)
        self._xdot = np.empty(self.count * n)
        self._out = np.empty((self.count, laws.N_VEHICLE_OUTPUTS))
        self._law = bind(laws.batched_vehicle_derivatives, "numba")
        self._views = bind(laws.batched_vehicle_views, "numba")
        # Compiled (or loaded from numba's cache) now: a first compile inside a
        # simulation would spend seconds of its wall time.
        self._call(x0, np.zeros(4 * self.count), self._zero_disturbances, self._xdot, self._out)
        self._view_buffers = (np.empty(12 * self.count), np.empty(N_KINEMATICS * self.count))
        self._views(x0, self.count, n, self._quaternion, *self._view_buffers)
        self.commands_input_port = self.DeclareVectorInputPort("commands", 4 * self.count)
        self.disturbances_input_port = self.DeclareVectorInputPort("disturbances", 6 * self.count)
        self.DeclareContinuousState(BasicVector(x0))
        state_only = {self.xc_ticket()}
        self._view_cache = self.DeclareCacheEntry(
            "vehicle views",
            ValueProducer(
                allocate=lambda: AbstractValue.Make(
                    (np.zeros(12 * self.count), np.zeros(N_KINEMATICS * self.count))
                ),
                calc=self._calc_views,
            ),
            prerequisites_of_calc=state_only,
        )
        self.states_output_port = self.DeclareVectorOutputPort(
            "states",
            12 * self.count,
            lambda context, output: output.SetFromVector(self._view_cache.Eval(context)[0]),
            prerequisites_of_calc={self._view_cache.ticket()},
        )
        self.kinematics_output_port = self.DeclareVectorOutputPort(
            "kinematics",
            N_KINEMATICS * self.count,
            lambda context, output: output.SetFromVector(self._view_cache.Eval(context)[1]),
            prerequisites_of_calc={self._view_cache.ticket()},
        )
        self._evaluation = self.DeclareCacheEntry(
            "vehicle evaluation",
            ValueProducer(
                allocate=lambda: AbstractValue.Make(
                    (np.zeros(self.count * n), np.zeros((self.count, laws.N_VEHICLE_OUTPUTS)))
                ),
                calc=self._evaluate,
            ),
        )
        self.rotor_speeds_output_port = self.DeclareVectorOutputPort(
            "rotor_speeds",
            4 * self.count,
            lambda context, output: output.SetFromVector(
                self._evaluation.Eval(context)[1][:, :4].reshape(-1)
            ),
        )

    def _call(self, x, commands, dist, xdot, out) -> None:
        self._law(
            x,
            commands,
            self.count,
            self.vehicle_size,
            self._thrust_rates,
            self._k,
            self._cv,
            self._pv,
            self._paper,
            self._quaternion,
            self.motor_time_constant,
            dist,
            self._air,
            xdot,
            out,
        )

    def _inputs(self, context):
        port = self.disturbances_input_port
        dist = port.Eval(context) if port.HasValue(context) else self._zero_disturbances
        return self.commands_input_port.Eval(context), dist

    def _calc_views(self, context, value):
        states, kinematics = value.get_mutable_value()
        x = context.get_continuous_state_vector().CopyToVector()
        self._views(x, self.count, self.vehicle_size, self._quaternion, states, kinematics)

    def _evaluate(self, context, value):
        xdot, out = value.get_mutable_value()
        commands, dist = self._inputs(context)
        x = context.get_continuous_state_vector().CopyToVector()
        self._call(x, commands, dist, xdot, out)

    def DoCalcTimeDerivatives(self, context, derivatives):
        commands, dist = self._inputs(context)
        x = context.get_continuous_state_vector().CopyToVector()
        self._call(x, commands, dist, self._xdot, self._out)
        derivatives.get_mutable_vector().SetFromVector(self._xdot)

    def _check_index(self, index) -> int:
        if (
            isinstance(index, bool)
            or not isinstance(index, (int, np.integer))
            or not 0 <= index < self.count
        ):
            raise ValueError(
                f"BatchedVehicle vehicle index = {index!r}: must be an integer in "
                f"0..{self.count - 1}"
            )
        return int(index)

    def set_vehicle_state(self, context, index: int, euler_state) -> None:
        """Sets vehicle ``index``'s slice of this system's ``context`` to initial_state(
        ``euler_state``); the other vehicles' states are left as they are."""
        self.set_vehicle_states(context, [index], [euler_state])

    def set_vehicle_states(self, context, indices, euler_states) -> None:
        """set_vehicle_state for each of ``indices`` and its Euler 12-state, in one write."""
        n = self.vehicle_size
        state = context.get_mutable_continuous_state_vector()
        x = state.CopyToVector()
        for index, euler_state in zip(indices, euler_states, strict=True):
            i = self._check_index(index)
            x[i * n : (i + 1) * n] = self.initial_state(euler_state)
        state.SetFromVector(x)

    def vehicle_state(self, context, index: int) -> np.ndarray:
        """Vehicle ``index``'s slice of the continuous state in ``context`` (a copy)."""
        i, n = self._check_index(index), self.vehicle_size
        return context.get_continuous_state_vector().CopyToVector()[i * n : (i + 1) * n]
