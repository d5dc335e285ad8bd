"""The batched fast path (backend: batched): many missions integrated together.

- system.py: BatchedQuadrotorLoops, N closed loops in one LeafSystem whose
  derivative is quad_drake.laws.batch (the fused loop's laws, per mission);
- run.py: fly_batch, which plans each mission, integrates the batch with
  Drake's error-controlled integrators and judges each mission alone.
"""

from quad_drake.lazy import lazy_exports

__all__ = ["BatchedQuadrotorLoops", "MissionArrays", "BatchOutcome", "fly_batch"]
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "system": ("BatchedQuadrotorLoops", "MissionArrays"),
        "run": ("BatchOutcome", "fly_batch"),
    },
)
