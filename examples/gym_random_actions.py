"""Random actions through a quad_drake.gym environment: how many steps per second.

Makes the environment with gymnasium.make, steps uniformly random actions (the action
space's own sampler, seeded), resetting on termination or truncation, and prints per
action level: the steps, the episodes that ended, their mean length, the wall time and
the steps per second of wall time and of CPU time (this process). The time of the
stepping loop includes the resets it does; building the environment and its first reset
are timed apart.

    python examples/gym_random_actions.py [--env quad_drake/Forest-v0] [--steps 10000]
        [--level thrust_rates|rotor_speeds|both] [--backend fused|modular] [--seed 0]
        [--quick]

--quick steps a few hundred actions per level (a smoke test, not the measured figures).
"""

import argparse
import sys
import time

import gymnasium

import quad_drake.gym  # noqa: F401 (registers the ids)
from quad_drake.gym import ACTION_LEVELS, ENV_IDS

QUICK_STEPS = 300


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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="quad_drake/Waypoint-v0", choices=list(ENV_IDS))
    parser.add_argument("--steps", type=int, default=10_000, help="random actions per level")
    parser.add_argument("--level", default="both", choices=[*ACTION_LEVELS, "both"])
    parser.add_argument("--backend", default="fused", choices=["fused", "modular"])
    parser.add_argument("--seed", type=int, default=0, help="the first reset's and the sampler's")
    parser.add_argument(
        "--quick", action="store_true", help=f"{QUICK_STEPS} steps per level (a smoke test)"
    )
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps {args.steps}: must be >= 1")
    steps = min(args.steps, QUICK_STEPS) if args.quick else args.steps
    if args.quick:
        print(
            f"quick smoke test: {steps} random actions per level instead of {args.steps}; "
            f"a short run's steps/s are not the measured figures"
        )
    levels = ACTION_LEVELS if args.level == "both" else (args.level,)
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
