"""Physical parameters of the quadrotor (OS4 by default).

No `from __future__ import annotations` here: Drake's yaml_load_typed reads the
dataclass field types at run time and needs real types, not strings.
"""

import dataclasses
import math
import os
from dataclasses import dataclass, field

import numpy as np

from quad_drake.config import (
    ConfigError,
    check_finite,
    check_nonnegative,
    check_positive,
    check_types,
    load_validated,
)

__all__ = ["QuadrotorParams", "AeroCoefficients", "AeroConfig", "SYMMETRY_TOLERANCE_DEG"]

#: How far [deg] adjacent rotors may be from 90 deg apart (QuadrotorParams.validate): loose
#: enough for angles written to 12 digits, tight enough that the mixer's inverse of the
#: mixing matrix, which assumes 90 deg, stays exact to ~1e-11.
SYMMETRY_TOLERANCE_DEG = 1e-9


@dataclass
class AeroCoefficients:
    """Rotor and body aerodynamic coefficients (docs/equations.md §11), all zero: none.

    The model is RotorPy's (``rotorpy.vehicles.multirotor``, Folk et al.
    2023), per rotor i with v_i its hub's velocity relative to the air in the
    body frame and omega_i its speed [rad/s]:

    Fields (SI units):
        drag_x, drag_y, drag_z: body parasitic drag c_D per body axis,
            D = -|v| diag(c_Dx, c_Dy, c_Dz) v [N/(m/s)^2 = kg/m].
        rotor_drag_inplane: k_d, in-plane rotor (H-force) drag
            H_i,xy = -k_d omega_i v_i,xy [N/((rad/s) (m/s)) = kg/rad].
        rotor_drag_axial: k_z, induced-inflow drag along the rotor axis
            H_i,z = -k_z omega_i v_i,z [kg/rad].
        translational_lift: k_h, extra thrust k_h (v_i,x^2 + v_i,y^2) [kg/m].
        flapping: k_flap, blade-flapping moment
            M_i = -k_flap omega_i (v_i x e_z) [N m/((rad/s) (m/s)) = kg m/rad].
    """

    drag_x: float = 0.0  # kg/m
    drag_y: float = 0.0  # kg/m
    drag_z: float = 0.0  # kg/m
    rotor_drag_inplane: float = 0.0  # kg/rad
    rotor_drag_axial: float = 0.0  # kg/rad
    translational_lift: float = 0.0  # kg/m
    flapping: float = 0.0  # kg m/rad

    def validate(self, name: str = "aero") -> "AeroCoefficients":
        """Raises ConfigError naming the first negative or non-finite coefficient."""
        for f in dataclasses.fields(self):
            check_nonnegative(name, f.name, getattr(self, f.name))
        return self


@dataclass
class AeroConfig:
    """The scenario's ``aero:`` block: whether the simulated vehicle's aerodynamics act.

    enabled: the plant evaluates vehicle.aero's rotor and body aerodynamics
    (docs/equations.md §11) relative to the air, the wind acting through them
    (the wind block's own drag, wind.drag_coefficient, is then not applied:
    the parasitic drag is vehicle.aero's). Off by default, as in the paper.
    """

    enabled: bool = False  # whether vehicle.aero's rotor and body aerodynamics act

    def validate(self, vehicle: "QuadrotorParams", name: str = "aero") -> "AeroConfig":
        """Raises ConfigError when enabled for a vehicle without any coefficient."""
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"{name}.enabled = {self.enabled!r}: must be true or false")
        if self.enabled and not vehicle.has_aero:
            raise ConfigError(
                f"{name}.enabled = true, but vehicle.aero's coefficients are all zero: "
                f"give them (docs/equations.md §11) or choose an airframe that has them"
            )
        return self


@dataclass
class QuadrotorParams:
    """Rigid-body and rotor parameters of a symmetric quadrotor.

    Symmetric: four rotors at arm_length from the centre of mass, 90 deg
    apart, adjacent ones spinning in opposite directions (a "+" or an X
    frame, in any rotor order; validate() refuses anything else). Defaults
    are the OS4 simulator set of Bouabdallah and Becker (EPFL ASL 2005-06),
    a "+" frame, as collected in ``docs/equations.md`` §5.1; the identified
    airframes of ``quad_drake/airframes`` load with ``airframe(name)``
    (equations.md §12).

    Fields (SI units):
        mass: total mass m [kg].
        arm_length: distance l from the centre of mass to each rotor axis [m].
        Ixx, Iyy, Izz: principal moments of inertia about the body axes [kg m^2].
        Jr: rotor (propeller + motor, reflected) inertia about its spin axis [kg m^2].
        Kf: thrust coefficient b, thrust = Kf * omega^2 [N s^2] (N per (rad/s)^2).
        Km: drag-moment coefficient d, moment = Km * omega^2 [N m s^2].
        min_rotor_speed, max_rotor_speed: rotor speed limits [rad/s].
        gravity: gravitational acceleration g [m/s^2].
        propeller_radius: propeller radius [m]; with arm_length it gives the
            vehicle radius used to inflate obstacles.
        rotor_angles: each rotor's azimuth [deg] from +x_B towards +y_B, in the
            airframe's own rotor order (the order of the rotor_speeds ports).
        rotor_spins: +1 clockwise seen from above (positive yaw reaction), -1
            counterclockwise, per rotor.
        motor_time_constant: the rotors' identified first-order lag [s].
        aero: rotor and body aerodynamic coefficients (AeroCoefficients).
    """

    mass: float = 0.53  # kg; OS4 glob.m "Total mass"
    arm_length: float = 0.232  # m; OS4 glob.m "Arm length"
    Ixx: float = 6.228e-3  # kg m^2; OS4 glob.m "Inertia components"
    Iyy: float = 6.228e-3  # kg m^2; OS4 glob.m
    Izz: float = 1.121e-2  # kg m^2; OS4 glob.m
    Jr: float = 6.01e-5  # kg m^2; OS4 glob.m "Rotor inertia" (6e-5 prop + 4e-7/4 motor)
    Kf: float = 3.13e-5  # N s^2; OS4 glob.m "thrust factor in hover"
    Km: float = 7.5e-7  # N m s^2; OS4 glob.m "drag factor in hover"
    min_rotor_speed: float = 0.0  # rad/s; assumption: rotors do not reverse, no idle published
    max_rotor_speed: float = 260.0  # rad/s; OS4 simulator manual V1.1 (2006)
    gravity: float = 9.806  # m/s^2; OS4 glob.m
    # m; assumption: the OS4 simulator files publish no propeller size; 0.15 m
    # (a 30 cm propeller) is the largest that fits the 0.232 m "+" frame
    # without adjacent discs overlapping (rotor spacing sqrt(2)*l = 0.328 m).
    propeller_radius: float = 0.15
    # deg; azimuth of each rotor's axis about the centre of mass, in the airframe's
    # own rotor order, measured from +x_B towards +y_B (counterclockwise seen from
    # above, z up). OS4 is a "+" frame: 1 front, 2 right, 3 rear, 4 left
    # (Bouabdallah 2007, Fig. 1).
    rotor_angles: list[float] = field(default_factory=lambda: [0.0, -90.0, 180.0, 90.0])
    # +1: the rotor spins clockwise seen from above (its drag reaction on the body is
    # +z_B, a positive yaw torque); -1: counterclockwise. OS4: rotors 1 and 3 clockwise.
    rotor_spins: list[int] = field(default_factory=lambda: [1, -1, 1, -1])
    # s; first-order lag from commanded to actual rotor speed, as identified (OS4:
    # 1/8.36 rad/s from systema.mdl, equations.md §5.1). Informational: the
    # scenario's ``motor`` block decides whether the lag is simulated.
    motor_time_constant: float = 0.1196
    aero: AeroCoefficients = field(default_factory=AeroCoefficients)  # none for OS4

    #: A scenario names an airframe instead of listing the fields (quad_drake.config):
    #: ``vehicle: crazyflie`` or ``vehicle: {airframe: crazyflie, mass: 0.031}``.
    YAML_PRESET_KEY = "airframe"

    # ---- the airframe library ------------------------------------------------
    @classmethod
    def airframe(cls, name: str) -> "QuadrotorParams":
        """The identified airframe ``name`` of quad_drake/airframes (quad_drake.airframes.
        AIRFRAMES: os4, crazyflie, ...), validated; ConfigError listing the names otherwise."""
        from quad_drake.airframes import load_airframe

        return load_airframe(name)

    @classmethod
    def yaml_preset(cls, name: str) -> "QuadrotorParams":
        """The config loader's hook for ``YAML_PRESET_KEY``: the airframe ``name``."""
        return cls.airframe(name)

    # ---- derived quantities -------------------------------------------------
    @property
    def vehicle_radius(self) -> float:
        """Radius of the disc that contains the frame and propellers [m]."""
        return self.arm_length + self.propeller_radius

    @property
    def has_aero(self) -> bool:
        """Whether any aerodynamic coefficient is nonzero (the plant then evaluates §11)."""
        return any(getattr(self.aero, f.name) != 0 for f in dataclasses.fields(self.aero))

    def without_aero(self) -> "QuadrotorParams":
        """A copy with every aerodynamic coefficient zero (the ideal rotors of §1.3)."""
        return dataclasses.replace(self, aero=AeroCoefficients())

    @property
    def inertia(self) -> np.ndarray:
        """Diagonal inertia matrix J [kg m^2]."""
        return np.diag([self.Ixx, self.Iyy, self.Izz])

    def hover_rotor_speed(self) -> float:
        """Rotor speed at which the four rotors carry the weight [rad/s]."""
        return math.sqrt(self.mass * self.gravity / (4.0 * self.Kf))

    def max_thrust(self) -> float:
        """Total thrust with all rotors at max_rotor_speed [N]."""
        return 4.0 * self.Kf * self.max_rotor_speed**2

    def mixing_matrix(self) -> np.ndarray:
        """M of Eq. 10 (equations.md §1.3): [U1, U2, U3, U4] = M @ omega**2.

        U1 is the total thrust [N], U2 and U3 the roll and pitch torques over
        the arm [N] (tau_x = l U2, tau_y = l U3), U4 the yaw torque [N m];
        omega**2 in (rad/s)^2, in the airframe's own rotor order. Column i is
        Kf (1, y_i/l, -x_i/l, 0) + Km (0, 0, 0, spin_i) for the hub (x_i, y_i)
        at rotor_angles[i] and its spin rotor_spins[i]; for OS4's "+" it is
        Eq. 10's matrix.
        """
        # Columns: Eq. 10 (quad_drake.laws.rigid_body) on unit squared speeds.
        return np.array(
            [self.thrust_and_torques_from_squared_speeds(e) for e in np.eye(4).tolist()]
        ).T

    def inverse_mixing_matrix(self) -> np.ndarray:
        """The inverse of mixing_matrix(): omega**2 = Minv @ U (quad_drake.laws.mixer)."""
        return np.array(
            [self.squared_speeds_from_thrust_and_torques(e) for e in np.eye(4).tolist()]
        ).T

    def thrust_and_torques_from_squared_speeds(self, squared_speeds) -> tuple:
        """mixing_matrix() @ omega**2 for any scalar type (quad_drake.laws.rigid_body)."""
        from quad_drake.laws.layout import vehicle_vector
        from quad_drake.laws.rigid_body import thrust_and_torques

        s0, s1, s2, s3 = squared_speeds
        return thrust_and_torques(s0, s1, s2, s3, vehicle_vector(self))

    def squared_speeds_from_thrust_and_torques(self, thrust_and_torques) -> tuple:
        """inverse_mixing_matrix() @ (U1, U2, U3, U4) for any scalar type [(rad/s)^2]."""
        from quad_drake.laws.layout import vehicle_vector
        from quad_drake.laws.mixer import squared_speeds

        U1, U2, U3, U4 = thrust_and_torques
        return squared_speeds(U1, U2, U3, U4, vehicle_vector(self))

    # ---- validation and loading --------------------------------------------
    def validate(self) -> "QuadrotorParams":
        """Raises ConfigError (a ValueError) naming the first non-physical field."""
        name = "QuadrotorParams"
        check_types(self, name)
        for f in (
            "mass",
            "arm_length",
            "Ixx",
            "Iyy",
            "Izz",
            "Kf",
            "Km",
            "max_rotor_speed",
            "gravity",
        ):
            check_positive(name, f, getattr(self, f))
        for f in ("Jr", "min_rotor_speed", "propeller_radius", "motor_time_constant"):
            check_nonnegative(name, f, getattr(self, f))
        for f in ("rotor_angles", "rotor_spins"):
            if len(getattr(self, f)) != 4:
                raise ConfigError(
                    f"{name}.{f} = {getattr(self, f)!r}: a quadrotor has 4 rotors, so 4 values"
                )
        for i, angle in enumerate(self.rotor_angles):
            check_finite(name, f"rotor_angles[{i}]", angle)
        for i, spin in enumerate(self.rotor_spins):
            if spin not in (1, -1):
                raise ConfigError(
                    f"{name}.rotor_spins[{i}] = {spin!r}: must be 1 (clockwise "
                    f"seen from above) or -1 (counterclockwise)"
                )
        self._check_symmetric_quad(name)
        self.aero.validate(f"{name}.aero")
        if self.min_rotor_speed >= self.max_rotor_speed:
            raise ConfigError(
                f"{name}.min_rotor_speed = {self.min_rotor_speed!r} must be < "
                f"max_rotor_speed = {self.max_rotor_speed!r}"
            )
        moments = {"Ixx": self.Ixx, "Iyy": self.Iyy, "Izz": self.Izz}
        for f, value in moments.items():
            others = sum(v for k, v in moments.items() if k != f)
            # Principal moments of a real body obey I_a <= I_b + I_c.
            if value > others * (1 + 1e-12):
                raise ConfigError(
                    f"{name}.{f} = {value!r} breaks the triangle inequality of "
                    f"inertia: it exceeds the sum of the other two ({others!r})"
                )
        if 4.0 * self.Kf * self.min_rotor_speed**2 >= self.mass * self.gravity:
            raise ConfigError(
                f"{name}.min_rotor_speed = {self.min_rotor_speed!r} rad/s cannot hover: "
                f"at that speed the thrust already carries the weight (hover speed "
                f"{math.sqrt(self.mass * self.gravity / (4 * self.Kf)):.4g} rad/s)"
            )
        if self.max_thrust() <= self.mass * self.gravity:
            raise ConfigError(
                f"{name}.max_rotor_speed = {self.max_rotor_speed!r} rad/s cannot "
                f"carry the weight: max thrust {self.max_thrust():.4g} N <= "
                f"m*g = {self.mass * self.gravity:.4g} N (mass {self.mass:g} kg, gravity "
                f"{self.gravity:g} m/s^2)"
            )
        return self

    def _check_symmetric_quad(self, name: str) -> None:
        """The laws' mixer (equations.md §1.3, §3.1) needs a symmetric quad: four rotors
        90 deg apart around the centre of mass (all at arm_length), adjacent ones spinning
        in opposite directions."""
        angles, spins = self.rotor_angles, self.rotor_spins
        around = sorted(range(4), key=lambda i: angles[i] % 360.0)
        for k in range(4):
            i, j = around[k], around[(k + 1) % 4]
            gap = (angles[j] - angles[i]) % 360.0
            if abs(gap - 90.0) > SYMMETRY_TOLERANCE_DEG:
                raise ConfigError(
                    f"{name}.rotor_angles = {list(angles)!r}: rotors {i + 1} and {j + 1} are "
                    f"{gap:.9g} deg apart; a symmetric quad (a '+' or an X, the only frames "
                    f"the mixer inverts) has its four rotors 90 deg apart"
                )
            if spins[i] == spins[j]:
                raise ConfigError(
                    f"{name}.rotor_spins = {list(spins)!r}: rotors {i + 1} and {j + 1} are "
                    f"neighbours (rotor_angles {angles[i]:g} and {angles[j]:g} deg) and spin "
                    f"the same way; a symmetric quad's adjacent rotors spin in opposite "
                    f"directions, or it has no yaw authority without rolling or pitching"
                )

    def replace(self, **changes) -> "QuadrotorParams":
        """A validated copy with some fields changed."""
        return dataclasses.replace(self, **changes).validate()

    @classmethod
    def from_yaml(cls, filename: str | os.PathLike) -> "QuadrotorParams":
        """Loads and validates parameters from a YAML file (missing fields keep defaults).

        ``airframe: NAME`` in the file starts from that airframe instead of OS4.
        """
        return load_validated(cls, filename)
