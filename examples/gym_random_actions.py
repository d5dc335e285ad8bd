"""Random actions through a quad_drake.gym environment: how many steps per second.

Makes the environment with gymnasium.make, steps uniformly random actions (the action
space's own sampler, seeded), resetting on termination or truncation, and prints per
action level: the steps, the episodes that ended, their mean length, the wall time and
the steps per second of wall time and of CPU time (this process). The time of the
stepping loop includes the resets it does; building the environment and its first reset
are timed apart.

    python examples/gym_random_actions.py [--env quad_drake/Forest-v0] [--steps 10000]
        [--level thrust_rates|rotor_speeds|both] [--backend fused|modular] [--seed 0]
        [--vector N [N ...]] [--sync N] [--quick]

--vector N ... steps vector environments instead: for each N the batched one
(BatchedNavigationVectorEnv, gymnasium.make_vec's "vector_entry_point") with N vehicles,
then Gymnasium's SyncVectorEnv over --sync single environments (default 16; 0: none), each
for at least --steps vehicle-steps of random actions: ceil(steps / N) steps of all N
vehicles, and at least MIN_VECTOR_STEPS (500) steps so that episodes end and restart
(autoreset) as in training; it prints the vehicle-steps per second of wall and CPU time.

--quick steps a few hundred actions per level (a smoke test, not the measured figures).
"""

import argparse
import math
import sys
import time

import gymnasium
import numpy as np

import quad_drake.gym  # noqa: F401 (registers the ids)
from quad_drake.gym import ACTION_LEVELS, ENV_IDS

QUICK_STEPS = 300
#: The fewest steps of a vector environment (but in --quick): enough for its episodes to end
#: and restart, so that the resets weigh as they do in training.
MIN_VECTOR_STEPS = 500


def run(env_id: str, level: str, backend: str, steps: int, seed: int) -> dict:
    """Steps ``steps`` random actions; returns the counts and times (s)."""
    start = time.perf_counter()
    env = gymnasium.make(env_id, action_level=level, backend=backend)
    env.action_space.seed(seed)
    env.reset(seed=seed)
    build = time.perf_counter() - start
    episodes, lengths, length = 0, [], 0
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        length += 1
        if terminated or truncated:
            episodes += 1
            lengths.append(length)
            length = 0
            env.reset()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    env.close()
    return {
        "level": level,
        "steps": steps,
        "episodes": episodes,
        "mean_length": sum(lengths) / len(lengths) if lengths else float("nan"),
        "build_s": build,
        "wall_s": wall,
        "steps_per_s": steps / wall,
        "steps_per_cpu_s": steps / cpu if cpu > 0 else float("inf"),
    }


def run_vector(
    env_id: str,
    mode: str,
    level: str,
    num_envs: int,
    vehicle_steps: int,
    seed: int,
    min_steps: int = MIN_VECTOR_STEPS,
) -> dict:
    """Steps a vector environment (``mode``: "vector_entry_point" or "sync") of
    ``num_envs`` for at least ``vehicle_steps`` vehicle-steps and ``min_steps`` steps of
    random actions."""
    start = time.perf_counter()
    envs = gymnasium.make_vec(
        env_id, num_envs=num_envs, vectorization_mode=mode, action_level=level
    )
    envs.action_space.seed(seed)
    envs.reset(seed=seed)
    build = time.perf_counter() - start
    steps = max(math.ceil(vehicle_steps / num_envs), min_steps)
    episodes = 0
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        _, _, terminated, truncated, _ = envs.step(envs.action_space.sample())
        episodes += int(np.count_nonzero(terminated | truncated))
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    envs.close()
    done = steps * num_envs
    return {
        "kind": "batched" if mode == "vector_entry_point" else "SyncVectorEnv",
        "level": level,
        "num_envs": num_envs,
        "steps": steps,
        "vehicle_steps": done,
        "episodes": episodes,
        "build_s": build,
        "wall_s": wall,
        "per_s": done / wall,
        "per_cpu_s": done / cpu if cpu > 0 else float("inf"),
    }


def main_vector(args, levels, vehicle_steps: int) -> int:
    """The --vector table."""
    print(f"{args.env}, vector environments, seed {args.seed}")
    print(
        "| vector env | action level | num_envs | steps | vehicle-steps | episodes "
        "| build + reset [s] | wall [s] | vehicle-steps/s | vehicle-steps/CPU s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    runs = [("vector_entry_point", n) for n in args.vector]
    if args.sync:
        runs.append(("sync", args.sync))
    for level in levels:
        for mode, n in runs:
            r = run_vector(
                args.env,
                mode,
                level,
                n,
                vehicle_steps,
                args.seed,
                0 if args.quick else MIN_VECTOR_STEPS,
            )
            print(
                f"| {r['kind']} | {r['level']} | {r['num_envs']} | {r['steps']} "
                f"| {r['vehicle_steps']} | {r['episodes']} | {r['build_s']:.2f} "
                f"| {r['wall_s']:.2f} | {r['per_s']:.0f} | {r['per_cpu_s']:.0f} |",
                flush=True,
            )
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="quad_drake/Waypoint-v0", choices=list(ENV_IDS))
    parser.add_argument("--steps", type=int, default=10_000, help="random actions per level")
    parser.add_argument("--level", default="both", choices=[*ACTION_LEVELS, "both"])
    parser.add_argument("--backend", default="fused", choices=["fused", "modular"])
    parser.add_argument("--seed", type=int, default=0, help="the first reset's and the sampler's")
    parser.add_argument(
        "--vector",
        type=int,
        nargs="+",
        metavar="N",
        help="batched vector environments of N vehicles each (and a SyncVectorEnv, --sync)",
    )
    parser.add_argument(
        "--sync",
        type=int,
        default=16,
        metavar="N",
        help="with --vector: the SyncVectorEnv's number of environments (0: none)",
    )
    parser.add_argument(
        "--quick", action="store_true", help=f"{QUICK_STEPS} steps per level (a smoke test)"
    )
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps {args.steps}: must be >= 1")
    for n in args.vector or ():
        if n < 1:
            parser.error(f"--vector {n}: must be >= 1")
    if args.sync < 0:
        parser.error(f"--sync {args.sync}: must be >= 0")
    steps = min(args.steps, QUICK_STEPS) if args.quick else args.steps
    if args.quick:
        print(
            f"quick smoke test: {steps} random actions per level (and vector environment) "
            f"instead of {args.steps}; "
            f"a short run's steps/s are not the measured figures"
        )
    levels = ACTION_LEVELS if args.level == "both" else (args.level,)
    if args.vector:
        return main_vector(args, levels, steps)
    print(f"{args.env}, backend {args.backend}, seed {args.seed}")
    print(
        "| action level | steps | episodes | mean episode length | build + reset [s] "
        "| wall [s] | steps/s | steps/CPU s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for level in levels:
        r = run(args.env, level, args.backend, steps, args.seed)
        print(
            f"| {r['level']} | {r['steps']} | {r['episodes']} | {r['mean_length']:.1f} "
            f"| {r['build_s']:.2f} | {r['wall_s']:.2f} | {r['steps_per_s']:.0f} "
            f"| {r['steps_per_cpu_s']:.0f} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
