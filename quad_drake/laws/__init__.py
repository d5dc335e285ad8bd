"""The equations of the closed loop, each written once (docs/equations.md says which is where).

- rigid_body: the plant in Euler angles (Eq. 10 mixing, §1.4 and §1.5);
- quaternion_body: the same body in quaternion coordinates (§10);
- rotation: rotations, quaternions, Eq. 8's rate maps and the plant's two views (§10.2);
- aero: the rotor and body aerodynamics (§11);
- mixer: the inverse mixing within the rotor limits, and the integral freeze;
- position: the translational backstepping law (§2.1, §2.3);
- attitude_reference: the under-actuation solver (§3);
- attitude_derivatives: flatness feed-forward and command filter (§2.4);
- attitude: the rotational backstepping law (§2.2);
- backstepping: the whole backstepping controller, position loop to mixer, as one law;
- rotor_loop: the rotor-speed loop through the motor lag (§14);
- motor: the first-order motor lag;
- wind: the drag and the gust playback;
- sources: a sensor's measurement and a push's pulse;
- lqr, geometric: the peer controllers;
- reference: a packed piecewise polynomial and its derivatives;
- closed_loop: plant, controller and motor composed, the fused system's derivative;
- batch: many closed loops with their sources, the batched system's derivative.

binding.bind runs any of them on pydrake.math (float, AutoDiffXd,
Expression) or compiled with numba (float64).
"""

from quad_drake.laws.binding import TARGETS, bind, law, target_for, warm_up

__all__ = ["TARGETS", "bind", "law", "target_for", "warm_up"]
