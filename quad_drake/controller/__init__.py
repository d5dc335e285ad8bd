"""Integral backstepping controller (Bouabdallah 2007) as a Drake diagram of the paper's Fig. 1."""

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Multiplexer

from quad_drake.controller.attitude import AttitudeLoop, AttitudeLoop_
from quad_drake.controller.attitude_derivatives import (
    CommandFilter,
    CommandFilter_,
    FlatnessFeedforward,
    FlatnessFeedforward_,
)
from quad_drake.controller.attitude_reference import (
    AttitudeReferenceSolver,
    AttitudeReferenceSolver_,
)
from quad_drake.controller.gains import ATTITUDE_DERIVATIVE_MODES, BacksteppingGains
from quad_drake.controller.mixer import RotorMixer, RotorMixer_
from quad_drake.controller.position import PositionLoop, PositionLoop_
from quad_drake.controller.rotor_loop import RotorSpeedLoop, RotorSpeedLoop_, check_motor_model
from quad_drake.params import QuadrotorParams

__all__ = [
    "IntegralBacksteppingController",
    "BacksteppingGains",
    "ATTITUDE_DERIVATIVE_MODES",
    "PositionLoop",
    "PositionLoop_",
    "AttitudeReferenceSolver",
    "AttitudeReferenceSolver_",
    "AttitudeLoop",
    "AttitudeLoop_",
    "RotorMixer",
    "RotorMixer_",
    "CommandFilter",
    "CommandFilter_",
    "FlatnessFeedforward",
    "FlatnessFeedforward_",
    "RotorSpeedLoop",
    "RotorSpeedLoop_",
]


class IntegralBacksteppingController(Diagram):
    """The two-loop integral backstepping controller of the paper's Fig. 1.

    PositionLoop -> AttitudeReferenceSolver -> [CommandFilter] -> AttitudeLoop
    -> RotorMixer, with FlatnessFeedforward feeding the attitude loop when
    gains.attitude_derivatives == "flatness". The state also feeds the solver
    and the feed-forward (the measured heading, gains.heading); the mixer's
    rotor_saturation feeds back to both loops and the solver's
    acceleration_shortfall to the position loop (anti-windup). With
    gains.rotor_speed_loop a RotorSpeedLoop turns the mixer's speeds into motor
    commands through the vehicle's motor lag (equations.md §14).

    .. pydrake_system::

        name: IntegralBacksteppingController
        input_ports:
        - state
        - reference
        - yaw_reference
        - reference_jerk_snap (flatness mode or rotor-speed loop only)
        - reference_crackle (rotor-speed loop only)
        - measured_rotor_speeds (rotor-speed loop only)
        output_ports:
        - rotor_speeds
        - thrust_and_torques
        - attitude_reference

    - state (12): the plant's state.
    - reference (9): desired position [m], velocity [m/s], acceleration [m/s^2].
    - yaw_reference (1): desired yaw [rad].
    - reference_jerk_snap (6): desired jerk [m/s^3] and snap [m/s^4]; exists
      only in "flatness" mode (and not when gains.paper_faithful) or with the
      rotor-speed loop.
    - reference_crackle (3) [m/s^5], measured_rotor_speeds (4) [rad/s]: the
      rotor-speed loop's (gains.rotor_speed_loop) extra inputs.
    - rotor_speeds (4): commanded rotor speeds [rad/s], within the limits (the
      rotor-speed loop's motor commands when it is on).
    - thrust_and_torques (4): U1 [N], U2 [N], U3 [N], U4 [N m] as requested
      (before the mixer meets the rotor limits).
    - attitude_reference (3): the desired roll, pitch, yaw [rad] the
      attitude loop tracks.

    State: the six integrals (3 in PositionLoop, 3 in AttitudeLoop), plus 4
    filter states in "filter" mode. Every leaf converts to AutoDiffXd, so the
    closed loop can be linearized, and all but the RotorSpeedLoop to Expression.
    """

    def __init__(
        self, params: QuadrotorParams | None = None, gains: BacksteppingGains | None = None
    ):
        Diagram.__init__(self)
        self.params = (params or QuadrotorParams()).validate()
        self.gains = (gains or BacksteppingGains()).validate()
        mode = self.gains.effective_attitude_derivatives
        b = DiagramBuilder()
        position = b.AddNamedSystem("position_loop", PositionLoop(self.gains))
        solver = b.AddNamedSystem(
            "attitude_reference_solver", AttitudeReferenceSolver(self.params, self.gains)
        )
        attitude = b.AddNamedSystem("attitude_loop", AttitudeLoop(self.params, self.gains))
        mux = b.AddNamedSystem("thrust_torque_mux", Multiplexer([1, 3]))
        mixer = b.AddNamedSystem(
            "rotor_mixer", RotorMixer(self.params, mode=self.gains.effective_mixer)
        )

        b.ExportInput(position.state_input_port, "state")
        b.ConnectInput("state", attitude.state_input_port)
        b.ConnectInput("state", solver.state_input_port)
        b.ExportInput(position.reference_input_port, "reference")
        b.ExportInput(solver.yaw_reference_input_port, "yaw_reference")
        b.Connect(position.acceleration_command_output_port, solver.acceleration_command_input_port)
        attitude_reference = solver.attitude_reference_output_port
        if mode == "filter":
            filt = b.AddNamedSystem("command_filter", CommandFilter(self.gains))
            b.Connect(attitude_reference, filt.attitude_reference_input_port)
            attitude_reference = filt.attitude_reference_output_port
            b.Connect(
                filt.attitude_reference_derivatives_output_port,
                attitude.attitude_reference_derivatives_input_port,
            )
        elif mode == "flatness":
            ff = b.AddNamedSystem(
                "flatness_feedforward", FlatnessFeedforward(self.params, self.gains)
            )
            b.ConnectInput("reference", ff.reference_input_port)
            b.ConnectInput("yaw_reference", ff.yaw_reference_input_port)
            b.ConnectInput("state", ff.state_input_port)
            b.ExportInput(ff.reference_jerk_snap_input_port, "reference_jerk_snap")
            b.Connect(
                ff.attitude_reference_derivatives_output_port,
                attitude.attitude_reference_derivatives_input_port,
            )
        b.Connect(attitude_reference, attitude.attitude_reference_input_port)
        b.Connect(solver.thrust_output_port, attitude.thrust_input_port)
        b.Connect(solver.thrust_output_port, mux.get_input_port(0))
        b.Connect(attitude.torques_output_port, mux.get_input_port(1))
        b.Connect(mux.get_output_port(), mixer.thrust_and_torques_input_port)
        b.Connect(mixer.rotor_saturation_output_port, position.rotor_saturation_input_port)
        b.Connect(mixer.rotor_saturation_output_port, attitude.rotor_saturation_input_port)
        if not self.gains.paper_faithful:
            b.Connect(
                solver.acceleration_shortfall_output_port,
                position.acceleration_shortfall_input_port,
            )
        rotor_speeds = mixer.rotor_speeds_output_port
        if self.gains.rotor_speed_loop:
            check_motor_model(self.gains, self.params)
            loop = b.AddNamedSystem("rotor_speed_loop", RotorSpeedLoop(self.params, self.gains))
            b.ConnectInput("state", loop.state_input_port)
            b.ConnectInput("reference", loop.reference_input_port)
            b.ConnectInput("yaw_reference", loop.yaw_reference_input_port)
            if mode == "flatness":
                b.ConnectInput("reference_jerk_snap", loop.reference_jerk_snap_input_port)
            else:
                b.ExportInput(loop.reference_jerk_snap_input_port, "reference_jerk_snap")
            b.ExportInput(loop.reference_crackle_input_port, "reference_crackle")
            b.ExportInput(loop.measured_rotor_speeds_input_port, "measured_rotor_speeds")
            b.Connect(position.integrals_output_port, loop.position_integrals_input_port)
            b.Connect(attitude.integrals_output_port, loop.attitude_integrals_input_port)
            rotor_speeds = loop.rotor_speed_commands_output_port
        b.ExportOutput(rotor_speeds, "rotor_speeds")
        b.ExportOutput(mux.get_output_port(), "thrust_and_torques")
        b.ExportOutput(attitude_reference, "attitude_reference")
        b.BuildInto(self)
        self.set_name("integral_backstepping_controller")

        self.state_input_port = self.GetInputPort("state")
        self.reference_input_port = self.GetInputPort("reference")
        self.yaw_reference_input_port = self.GetInputPort("yaw_reference")
        rotor_loop = self.gains.rotor_speed_loop
        self.reference_jerk_snap_input_port = (
            self.GetInputPort("reference_jerk_snap") if mode == "flatness" or rotor_loop else None
        )
        self.reference_crackle_input_port = (
            self.GetInputPort("reference_crackle") if rotor_loop else None
        )
        self.measured_rotor_speeds_input_port = (
            self.GetInputPort("measured_rotor_speeds") if rotor_loop else None
        )
        self.rotor_speeds_output_port = self.GetOutputPort("rotor_speeds")
        self.thrust_and_torques_output_port = self.GetOutputPort("thrust_and_torques")
        self.attitude_reference_output_port = self.GetOutputPort("attitude_reference")
        self.position_loop, self.attitude_loop, self.rotor_mixer = position, attitude, mixer
        self.attitude_reference_solver = solver

    @property
    def needs_jerk_snap(self) -> bool:
        """Whether the reference_jerk_snap input exists and must be connected."""
        return self.reference_jerk_snap_input_port is not None

    @property
    def needs_crackle(self) -> bool:
        """Whether the reference_crackle input exists and must be connected."""
        return self.reference_crackle_input_port is not None


# Peer controllers with the same ports (quad_drake.simulation.add_tracking_loop's controller=).
from quad_drake.controller.geometric import (  # noqa: E402
    GeometricConfig,
    GeometricController,
    GeometricController_,
)
from quad_drake.controller.lqr import LqrConfig, LqrController, LqrController_  # noqa: E402

__all__ += [
    "LqrConfig",
    "LqrController",
    "LqrController_",
    "GeometricConfig",
    "GeometricController",
    "GeometricController_",
]
