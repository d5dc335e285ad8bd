"""The fused fast path: plant and controller in one LeafSystem (scenario backend: fused).

- the derivative is quad_drake.laws.closed_loop, the composition of the
  laws the modular systems evaluate, compiled with numba;
- system.py: FusedQuadrotorLoop, the LeafSystem around it, with the ports
  and logged outputs of QuadrotorPlant and IntegralBacksteppingController.
"""

from quad_drake.fused.system import FusedQuadrotorLoop

__all__ = ["FusedQuadrotorLoop"]
