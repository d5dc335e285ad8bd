"""Automatic tuning of the integral backstepping gains (BacksteppingGains).

The paper tuned its gains with Simulink Response Optimization and did not
publish them. Here a derivative-free search (scipy.optimize.minimize,
adaptive Nelder-Mead by default, or Powell) minimizes the cost below over
the log of the tuned gains, within bounds::

    from quad_drake.tuning import TuningConfig, tune_gains
    result = tune_gains(TuningConfig(seed=0))   # result.gains, .cost, .breakdown, .history

    python -m quad_drake.tuning [--seed N] [--out FILE] [--quick]

The shipped gains, quad_drake/gains/tuned.yaml (load_tuned_gains()), are the
output of TuningConfig() (seed 0, 120 evaluations, about 65 s on a shared
2-core machine); the file's comments give the cost, its terms, the settings
and the date.

Tuned parameters (TuningConfig.tuned, names from PARAMETERS; "=" ties gains)
----------------------------------------------------------------------------
c7, c8, lambda4 (z); c9=c11, c10=c12, lambda5=lambda6 (x = y); c1=c3, c2=c4
(roll = pitch); c5, c6 (yaw). The attitude and yaw integral gains keep
their start values (no flight below has a torque disturbance for them to
act on); every gain not tuned, and every switch, is TuningConfig.start's.

Flights
-------
All with the fused backend, the paper scenario's vehicle, plant model and
simulator settings (RK3, error control at accuracy 1e-4, max step 50 ms),
figures from the 10 ms samples:

1. ``mission``: the bundled paper_forest mission (planned once per tuning,
   then flown as quad_drake.mission.fly flies it: from rest on the ground,
   quintic reference, 5 s hold at the goal; 37.5 s).
2. ``x_step``, ``z_step``: from rest and level at hover, (0, 0, 2) m, the
   reference jumps to +1 m in x (z) and stays there for 10 s. No y step:
   x = y are tied and OS4 is symmetric (Ixx = Iyy).
3. ``yaw_step``: the same hover, yaw reference 45 deg for 10 s (flown only
   when a yaw gain is tuned).
4. ``combined1``, ``combined2``, ``combined3`` (TuningConfig.combined_steps):
   the same hover, 10 s each, the position reference jumps by 2 m along x
   with the yaw reference at 30 deg (combined1), by 4 m along
   (1, -1, -1)/sqrt(3) with 30 deg (combined2), and by 4 m along x with
   90 deg (combined3). They guard the flight envelope (quad_drake.envelope,
   nine directions): a large step saturates the commanded tilt at the
   solver's 35 deg, and a stiff attitude loop then overshoots it. The
   gains tuned without them (c1=c3 = 56, c2=c4 = 29) flew 34.97 deg on the
   1 m x step but 43.9 deg on combined1 and 51.0 deg on combined2, the
   worst cells of the 30 deg sweep at 2 m and 4 m, and held only its 1 m
   steps; tuned with those two alone (c1=c3 = 35) they held the 30 deg
   sweep to 4 m but flew 38.9 deg on combined3, the worst cell with a
   90 deg yaw step. The default gains fly 35.00, 34.98 and 35.04 deg.

Cost (dimensionless; weights TuningConfig.weights, all 1 for the performance terms)
-----------------------------------------------------------------------------------
Performance terms, each a figure divided by a fixed scale:

- ``mission_rms``: RMS of |p - p_d| on the mission / 0.1 mm;
- ``mission_max``: max of |p - p_d| on the mission / 1 mm;
- ``<step>_iae``: integral of the absolute error over the step flight,
  divided by the step size, / 1 s: the error is |p - p_d| [m] (3-D, so
  the cross-axis errors count) for the x and z steps and |yaw - yaw_d|
  [rad] for the yaw step; trapezoidal rule. (A first-order lag of time
  constant tau scores tau.)

Constraints, each a penalty that is zero exactly when it holds and grows
linearly with the excess (TuningConfig.constraints, weights 10):

- overshoot: the stepped coordinate's peak beyond the step, / step size,
  must be <= 10 % on every step flight; 10 per percentage point above;
- tilt: acos(cos roll cos pitch) must stay <= the gains' tilt_limit_deg
  (35 deg) on every flight; 10 per degree above. On the combined steps
  the limit is tilt_limit_deg + Constraints.combined_tilt_slack_deg
  (1 deg: 36 deg, tighter than the envelope's 3 deg slack, a margin for
  the directions not flown); 10 per degree above. The combined steps
  score nothing else (no IAE, overshoot or saturation: a 4 m step
  saturates the rotors by design), except a failure;
- rotor saturation: the fraction of samples with a commanded rotor speed at
  its lower or upper limit (compute_metrics' saturated_fraction) must be
  <= 5 % on each x, z, yaw step flight and 0 on the mission; 10 per
  percentage point above;
- collision: the mission's min clearance (compute_metrics: vehicle sphere
  to obstacles along the flown path) must be >= 0; 10 per cm below;
- failure: a flight that diverges (leaves the envelope, or its reference
  box by more than 5 m) or stalls (the watchdog's deterministic step
  limits; its wall-time test is off so that load on the machine cannot
  change a verdict) scores 1e5 x (2 - t_stop / duration) and nothing else:
  large, finite, and smaller the longer it flew.

The cost is the sum of the terms (Evaluation.breakdown names each). The
default gains score 3.003 (mission 0.588 + 0.521, steps 0.672 + 0.685 +
0.539, no penalty); the shipped gains 2.314 (mission 0.356 + 0.359, steps
0.516 + 0.613 + 0.471, no penalty; combined steps 35.00, 34.94 and 35.06
deg).

Search
------
The variable is log(gain) for each tuned parameter, clipped to its bounds
(DEFAULT_BOUNDS) and each gain rounded to 6 significant digits before it is
flown (so a written file holds exactly the scored gains). The start gains
are evaluated first; the seed draws the initial simplex's orientation (a
random orthonormal basis, steps of initial_step = 0.5 in log-gain) or
Powell's initial directions; the search stops after max_evaluations flown
gain sets and returns the cheapest one evaluated (never worse than the
start). Simulations are deterministic, so a config reproduces its result.
"""

from quad_drake.lazy import lazy_exports

__all__ = [
    "TuningConfig",
    "CostWeights",
    "Constraints",
    "PARAMETERS",
    "DEFAULT_TUNED",
    "DEFAULT_BOUNDS",
    "METHODS",
    "tune_gains",
    "TuningResult",
    "evaluate_gains",
    "Evaluation",
    "cost_breakdown",
    "make_flights",
    "TuningFlights",
    "FlightFigures",
    "gains_at",
    "parameters_of",
    "SHIPPED_GAINS_PATH",
    "load_tuned_gains",
    "gains_yaml",
    "write_gains",
]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "config": (
            "DEFAULT_BOUNDS",
            "DEFAULT_TUNED",
            "METHODS",
            "PARAMETERS",
            "Constraints",
            "CostWeights",
            "TuningConfig",
        ),
        "cost": ("Evaluation", "cost_breakdown", "evaluate_gains", "make_flights"),
        "flights": ("FlightFigures", "TuningFlights"),
        "optimize": ("TuningResult", "gains_at", "parameters_of", "tune_gains"),
        "output": ("SHIPPED_GAINS_PATH", "gains_yaml", "load_tuned_gains", "write_gains"),
    },
)
