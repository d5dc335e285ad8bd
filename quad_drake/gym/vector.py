"""Vector environments: many navigation episodes stepped together.

``make_vector_env`` is ``gymnasium.make_vec`` with its arguments checked, in one of
VECTORIZATION_MODES:

* "vector_entry_point": BatchedNavigationVectorEnv (quad_drake.gym.batched_vector), the
  ids' vector entry point: the N vehicles are one BatchedVehicle (their states stacked in
  one continuous state, the fused vehicle's law looped over them in one compiled kernel)
  and one Drake Simulator advances them all by the control period; each vehicle's
  observation, reward and ending are the single environment's functions, and each
  vehicle restarts on its own (autoreset_mode "next_step" by default). It needs every
  episode of the campaign to fly the same simulated vehicle.
* "sync": Gymnasium's SyncVectorEnv (one process, the environments stepped in turn);
* "async": Gymnasium's AsyncVectorEnv (one worker process each).

In every mode ``reset(seed=s)`` gives environment i the seed s + i, and the same seeds and
actions give the same episodes: the batched environment agrees with SyncVectorEnv to the
bit until a vehicle's first autoreset and to rounding after it (docs/guide/gym.md).
"""

from __future__ import annotations

import gymnasium

from quad_drake.gym.registration import ENV_IDS, register_envs

__all__ = ["make_vector_env", "VECTORIZATION_MODES"]

#: What make_vector_env can build.
VECTORIZATION_MODES = ("vector_entry_point", "sync", "async")


def make_vector_env(
    env_id: str = "quad_drake/Waypoint-v0",
    num_envs: int = 2,
    *,
    vectorization_mode: str = "vector_entry_point",
    **env_kwargs,
) -> gymnasium.vector.VectorEnv:
    """``num_envs`` episodes of the environment ``env_id`` (ENV_IDS) with ``env_kwargs``
    (QuadrotorNavigationEnv's arguments) as one vector environment: by default the
    batched one (BatchedNavigationVectorEnv), or "sync" / "async" over single
    environments (VECTORIZATION_MODES)."""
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
