"""python -m quad_drake.tuning [--seed N] [--out FILE] [--quick] [--max-evaluations N]

Tunes the backstepping gains with TuningConfig() (the shipped configuration)
and writes them as a BacksteppingGains YAML file; prints the start and tuned
cost with their terms. The shipped file is the default run's output:

    python -m quad_drake.tuning --out quad_drake/gains/tuned.yaml
"""

from __future__ import annotations

import argparse
import sys

from quad_drake.config import ConfigError

#: Evaluations of a --quick run (a smoke test of the whole chain, not a tuning).
QUICK_EVALUATIONS = 6
#: What a --quick run's output says of its gains.
SMOKE_TEST = "a smoke test of the tuning chain; these gains are not a tuning result"


def configure_parser(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Adds the tuning options to ``parser`` (``quad-drake tune`` and ``python -m``)."""
    parser.add_argument(
        "--seed",
        type=int,
        default=None,
        help="seed of the initial search directions (default: TuningConfig's, 0)",
    )
    parser.add_argument(
        "--out",
        default="tuned_gains.yaml",
        help="the gains YAML file to write (default: %(default)s)",
    )
    parser.add_argument(
        "--quick", action="store_true", help=f"a {QUICK_EVALUATIONS}-evaluation search (smoke test)"
    )
    parser.add_argument(
        "--max-evaluations",
        type=int,
        default=None,
        help="cost evaluations (default: TuningConfig's)",
    )
    from quad_drake.airframes import AIRFRAMES

    parser.add_argument(
        "--vehicle",
        choices=AIRFRAMES,
        metavar="NAME",
        default=None,
        help=f"the identified airframe the flights fly: {', '.join(AIRFRAMES)} "
        f"(default: the scenario's vehicle, OS4)",
    )
    return parser


def _check_out_file(path) -> None:
    """--out must be a file this process can create or replace: checked before tuning."""
    from pathlib import Path

    from quad_drake.atomic import check_writable_folder

    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"--out {path}: is a folder, not a file")
    check_writable_folder(path.absolute().parent, option=f"--out {path}:")


def main(argv=None) -> int:
    parser = configure_parser(
        argparse.ArgumentParser(
            prog="python -m quad_drake.tuning",
            description="Tune the integral backstepping gains (cost: see quad_drake.tuning).",
        )
    )
    return run(parser.parse_args(argv))


def run(args) -> int:
    """Tunes with the parsed ``args``; bad input is one line on stderr and exit 2."""
    from quad_drake.options import apply_options
    from quad_drake.tuning.config import TuningConfig
    from quad_drake.tuning.optimize import tune_gains
    from quad_drake.tuning.output import figures_summary, write_gains

    config = TuningConfig()
    if args.quick:
        config.max_evaluations = QUICK_EVALUATIONS
    try:
        if args.quick and args.max_evaluations is not None:
            raise ConfigError(
                f"--quick runs a {QUICK_EVALUATIONS}-evaluation smoke test: give "
                f"--max-evaluations {args.max_evaluations} without it"
            )
        apply_options(
            config,
            args,
            {"seed": "seed", "max_evaluations": "max_evaluations", "vehicle": "vehicle"},
            source="quad-drake tune",
        )
        _check_out_file(args.out)
    except ConfigError as e:
        print(f"quad-drake tune: error: {e}", file=sys.stderr)
        return 2

    def progress(count, cost, best):
        if count == 1 or count % 10 == 0 or count == config.max_evaluations:
            print(
                f"  evaluation {count:4d}/{config.max_evaluations}: cost {cost:10.4f}, "
                f"best {best:.4f}",
                flush=True,
            )

    smoke = SMOKE_TEST if args.quick else ""
    on = f" of {config.vehicle}" if config.vehicle else ""
    print(
        f"tuning {', '.join(config.tuned)}{on} ({config.method}, seed {config.seed}, "
        f"{config.max_evaluations} evaluations){': ' + smoke if smoke else ''}",
        flush=True,
    )
    result = tune_gains(config, progress=progress)
    path = write_gains(args.out, result, smoke_test=args.quick)
    print(f"{result.evaluations} evaluations in {result.wall_time:.1f} s ({result.message})")
    best = "smoke-test best" if smoke else "tuned"
    for label, evaluation in (("start", result.start), (best, result.best)):
        terms = ", ".join(f"{k} {v:.4f}" for k, v in evaluation.breakdown.items() if v)
        print(f"{label} cost {evaluation.cost:.4f}: {terms or 'all terms zero'}")
        print(f"  {figures_summary(evaluation)}")
    print(f"{best}: " + ", ".join(f"{k} = {v:g}" for k, v in result.parameters.items()))
    print(f"gains written to {path}" + (f" ({smoke})" if smoke else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
