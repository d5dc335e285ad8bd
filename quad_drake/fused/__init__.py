"""The fused fast path: plant and controller in one LeafSystem (scenario backend: fused).

- equations.py: the closed loop's time derivative as one numba-compiled
  function, transcribed from the modular systems (which stay the source of truth).
- system.py: FusedQuadrotorLoop, the LeafSystem around it, with the ports
  and logged outputs of QuadrotorPlant and IntegralBacksteppingController.
"""

from quad_drake.fused.system import FusedQuadrotorLoop, check_fused_supported

__all__ = ["FusedQuadrotorLoop", "check_fused_supported"]
