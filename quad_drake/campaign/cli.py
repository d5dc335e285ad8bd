"""``quad-drake campaign``: a Monte Carlo campaign of missions drawn from a campaign file.

    quad-drake campaign [CAMPAIGN.yaml] [--runs N] [--seed S] [--batch-size B] [--workers K]
                        [--out DIR]
                        [--resume] [--scheduler ADDRESS] [--no-progress]
                        [--write-scenario RUN]

Writes DIR/runs.csv (one row per run, appended as runs finish),
DIR/campaign.json (the campaign's fingerprint), DIR/summary.json and
DIR/histograms.png, and prints the summary. Ctrl-C keeps the finished rows
and exits with status 130; ``--resume`` finishes the campaign and gives the
same runs.csv as an uninterrupted run, except the wall_time_s column.
"""

import argparse
import os
import shlex
import sys
from pathlib import Path

__all__ = ["configure_parser", "run", "main", "DEFAULT_CAMPAIGN"]

#: The bundled campaign flown when no file is given.
DEFAULT_CAMPAIGN = "campaign_random_forests"


def configure_parser(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Adds the ``campaign`` arguments to ``parser`` and returns it."""
    parser.add_argument(
        "campaign",
        nargs="?",
        default=DEFAULT_CAMPAIGN,
        metavar="CAMPAIGN.yaml",
        help=f"campaign file, or the name of a bundled one (default: {DEFAULT_CAMPAIGN})",
    )
    parser.add_argument(
        "--runs", type=int, metavar="N", help="number of runs (default: the file's runs)"
    )
    parser.add_argument(
        "--seed",
        type=int,
        metavar="S",
        help="campaign seed; it fixes every run (default: the file's seed)",
    )
    parser.add_argument(
        "--batch-size",
        type=int,
        metavar="B",
        help="runs flown together in one batched simulation (default: the "
        "file's batch_size, 32; 1 flies each run alone)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        metavar="K",
        help="local worker processes (default: the number of CPUs; 1 runs "
        "in this process; not with --scheduler, whose cluster has its own)",
    )
    parser.add_argument(
        "--out",
        default="out/campaign",
        metavar="DIR",
        help="output directory (default: out/campaign)",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="finish the interrupted campaign in DIR (same file, runs and "
        "seed); the CSV then equals an uninterrupted run's except for "
        "wall_time_s",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask cluster at ADDRESS (e.g. tcp://host:8786); "
        "needs pip install 'quad-drake[dask]'",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.add_argument(
        "--write-scenario",
        type=int,
        metavar="RUN",
        help="write run RUN's drawn scenario to DIR/run_RUN.yaml (to fly it "
        "with quad-drake fly) and exit",
    )
    return parser


def campaign_file(name: str) -> Path:
    """A campaign file path, or the bundled campaign of that name."""
    from quad_drake.scenario import bundled_scenario_path

    path = Path(name)
    if path.is_file() or path.suffix in (".yaml", ".yml") or len(path.parts) > 1:
        return path
    return bundled_scenario_path(name)


def _resume_command(args, campaign) -> str:
    words = [
        "quad-drake",
        "campaign",
        str(campaign.path),
        "--runs",
        str(campaign.config.runs),
        "--seed",
        str(campaign.config.seed),
        "--out",
        str(args.out),
        "--resume",
    ]
    if args.batch_size is not None:
        words += ["--batch-size", str(args.batch_size)]
    if args.scheduler:
        words += ["--scheduler", args.scheduler]
    elif args.workers:
        words += ["--workers", str(args.workers)]
    return shlex.join(words)


def _write_scenario(campaign, run: int, out) -> Path:
    from pydrake.common.yaml import yaml_dump_typed

    from quad_drake.atomic import write_text_atomic
    from quad_drake.campaign.draw import draw_scenario, run_seed
    from quad_drake.config import ConfigError

    if not 0 <= run < campaign.config.runs:
        raise ConfigError(f"--write-scenario {run}: runs are 0..{campaign.config.runs - 1}")
    seed = run_seed(campaign.config.seed, run)
    path = Path(out) / f"run_{run}.yaml"
    write_text_atomic(
        path,
        f"# run {run} (seed {seed}) of {campaign.path}, campaign seed "
        f"{campaign.config.seed}\n"
        + yaml_dump_typed(draw_scenario(campaign.config, campaign.scenario, seed)),
    )
    return path


def run(args) -> int:
    """Runs ``campaign`` with parsed ``args``; returns the exit code (130 when interrupted)."""
    from quad_drake import signals
    from quad_drake.atomic import check_writable_folder
    from quad_drake.campaign.config import load_campaign
    from quad_drake.campaign.runner import CampaignInterrupted, run_campaign
    from quad_drake.campaign.summary import format_summary
    from quad_drake.config import ConfigError

    campaign = None
    try:
        check_writable_folder(args.out)
        campaign = load_campaign(campaign_file(args.campaign)).with_overrides(
            runs=args.runs, seed=args.seed, batch_size=args.batch_size
        )
        if args.write_scenario is not None:
            print(_write_scenario(campaign, args.write_scenario, args.out))
            return 0
        workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
        print(
            f"campaign {campaign.path}: {campaign.config.runs} runs, seed "
            f"{campaign.config.seed}, "
            + (f"Dask scheduler {args.scheduler}" if args.scheduler else f"{workers} worker(s)")
            + f", into {args.out}",
            file=sys.stderr,
        )
        result = run_campaign(
            campaign,
            args.out,
            workers=workers,
            resume=args.resume,
            scheduler=args.scheduler,
            progress=not args.no_progress,
        )
    except CampaignInterrupted as e:  # the signal: its cause, or the error it interrupted
        why = signals.interruption_in(e.__cause__ or e.__context__)
        print(
            f"quad-drake campaign: {signals.describe(why)}: {e.finished} of "
            f"{e.runs} runs are in {e.csv_path}; finish with: "
            f"{_resume_command(args, campaign)}",
            file=sys.stderr,
        )
        return signals.exit_code(why)
    except KeyboardInterrupt as e:
        print(f"quad-drake campaign: {signals.describe(e)}", file=sys.stderr)
        return signals.exit_code(e)
    except (ConfigError, ValueError, FileNotFoundError) as e:
        print(f"quad-drake campaign: error: {e}", file=sys.stderr)
        return 2
    print(format_summary(result.summary))
    print(f"outputs in {args.out}: " + ", ".join(sorted(p.name for p in result.files.values())))
    return 0


def main(argv=None) -> int:
    """Entry point for ``python -m quad_drake.campaign.cli``."""
    parser = configure_parser(
        argparse.ArgumentParser(prog="quad-drake campaign", description=__doc__.splitlines()[0])
    )
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
