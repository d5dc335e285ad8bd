"""Many environments at once: Gymnasium's vector environments over QuadrotorNavigationEnv.

``make_vector_env`` is ``gymnasium.make_vec`` with its arguments checked: a
SyncVectorEnv (one process, the environments stepped in turn) or an AsyncVectorEnv (one
worker process each). ``reset(seed=s)`` gives environment i the seed s + i.

Why not a vector environment on the batched backend (quad_drake.batched): its
BatchedQuadrotorLoops integrates N closed loops in one compiled derivative, but each loop
is the plant *with the project's integral-backstepping controller* tracking a planned
reference; it has no input for an external action, and its missions end at their own
times. A vector environment on it would need a batched vehicle system instead: N plant
states (and motor states) with a (4 N) action input, the derivative of
quad_drake.gym.laws.vehicle_derivatives looped over the N vehicles in one compiled kernel,
termination judged per vehicle, and a reset of one vehicle's slice of the shared state
while the others fly on (the dynamics do not depend on time, so one Simulator clock can
serve episodes that started at different times).
"""

from __future__ import annotations

import gymnasium

from quad_drake.gym.registration import ENV_IDS, register_envs

__all__ = ["make_vector_env", "VECTORIZATION_MODES"]

#: What make_vector_env can build.
VECTORIZATION_MODES = ("sync", "async")


def make_vector_env(
    env_id: str = "quad_drake/Waypoint-v0",
    num_envs: int = 2,
    *,
    vectorization_mode: str = "sync",
    **env_kwargs,
) -> gymnasium.vector.VectorEnv:
    """``num_envs`` copies of the environment ``env_id`` (ENV_IDS), each made with
    ``env_kwargs`` (QuadrotorNavigationEnv's arguments), as one vector environment."""
    register_envs()
    if env_id not in ENV_IDS:
        raise ValueError(
            f"make_vector_env: env_id = {env_id!r}: valid ids are {', '.join(ENV_IDS)}"
        )
    if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
        raise ValueError(f"make_vector_env: num_envs = {num_envs!r}: must be an integer >= 1")
    if vectorization_mode not in VECTORIZATION_MODES:
        raise ValueError(
            f"make_vector_env: vectorization_mode = {vectorization_mode!r}: valid modes are "
            f"{', '.join(VECTORIZATION_MODES)}"
        )
    return gymnasium.make_vec(
        env_id, num_envs=num_envs, vectorization_mode=vectorization_mode, **env_kwargs
    )
