"""The ``quad-drake`` command line: a thin layer over the library functions."""

import argparse
import contextlib
import logging
import math
import os
import sys
from pathlib import Path

from quad_drake.config import ConfigError
from quad_drake.progress import enable_cli_progress

__all__ = ["main"]


def _load_params(path, vehicle=None):
    from quad_drake.params import QuadrotorParams

    if path and vehicle:
        raise ConfigError(
            f"--params {path} and --vehicle {vehicle} both give the vehicle: "
            f"give one (a file may start from an airframe with 'airframe: "
            f"{vehicle}')"
        )
    if vehicle:
        return QuadrotorParams.airframe(vehicle)
    return _option_file("--params", QuadrotorParams.from_yaml, path) if path else QuadrotorParams()


def _cmd_linearize(args) -> int:
    import json

    from quad_drake import analysis

    params = _load_params(args.params, args.vehicle)
    if args.closed_loop:
        from quad_drake.controller.select import ControllerChoice

        if args.gains and args.controller not in (None, "backstepping"):
            raise ConfigError(
                f"--gains sets the backstepping controller, but --controller "
                f"{args.controller} closes the loop"
            )
        tau = args.motor_time_constant if args.motor_time_constant is not None else 0.0
        if not (math.isfinite(tau) and tau >= 0):
            raise ConfigError(f"--motor-time-constant {tau!r}: must be a finite lag >= 0 s")
        from quad_drake.controller.gains import BacksteppingGains

        gains = (
            _option_file("--gains", BacksteppingGains.from_yaml, args.gains) if args.gains else None
        )
        data = analysis.closed_loop_data(
            params=params,
            gains=gains,
            model=args.model,
            motor_time_constant=tau,
            controller=ControllerChoice(kind=args.controller or "backstepping"),
        )
        print(
            json.dumps(data["json"], indent=2)
            if args.json
            else analysis.closed_loop_report(data=data)
        )
        if not data["json"]["stable"]:
            print(
                f"quad-drake linearize: error: {analysis.unstable_message(data)}", file=sys.stderr
            )
            return 3
        return 0
    lin = analysis.linearize_plant_at_hover(params, model=args.model)
    B_U = analysis.thrust_torque_input_matrix(lin, params)
    if args.json:
        print(
            json.dumps(
                {
                    "loop": "open",
                    "model": args.model,
                    "hover_rotor_speed_rad_s": float(lin.u0[0]),
                    "states": list(lin.state_names),
                    "inputs": list(lin.input_names),
                    "A": lin.A.tolist(),
                    "B": lin.B.tolist(),
                    "B_thrust_torques": B_U.tolist(),
                    "controllability_rank": int(lin.controllability_rank()),
                    "eigenvalues": [[float(e.real), float(e.imag)] for e in lin.eigenvalues],
                    "jordan_blocks_at_zero": analysis.jordan_blocks_at_zero(lin.A),
                    "integrator_chains": analysis.integrator_chains(lin.A, lin.state_names),
                },
                indent=2,
            )
        )
        return 0
    print(
        f"QuadrotorPlant(model={args.model!r}) linearized at hover "
        f"(rotor speeds {lin.u0[0]:.3f} rad/s) with Drake's Linearize (AutoDiffXd)\n"
    )
    print("A (xdot = A dx + B domega):")
    print(analysis.format_matrix(lin.A, lin.state_names, lin.state_names))
    print("\nB [per rad/s]:")
    print(analysis.format_matrix(lin.B, lin.state_names, lin.input_names))
    print("\nB for inputs U1 [N], U2 [N], U3 [N], U4 [N m]:")
    print(analysis.format_matrix(B_U, lin.state_names, ("U1", "U2", "U3", "U4")))
    print(f"\ncontrollability rank: {lin.controllability_rank()} of {lin.A.shape[0]}")
    print("\nopen-loop eigenvalues:")
    print(analysis.format_open_loop_spectrum(lin))
    return 0


def _scenario_source(name):
    """A scenario file's path: ``name`` itself, or the bundled scenario of that name."""
    from quad_drake.scenario import bundled_scenario_names, bundled_scenario_path

    if name is None:
        return bundled_scenario_path("paper_forest")
    if not os.path.exists(name) and name in bundled_scenario_names():
        return bundled_scenario_path(name)
    return Path(name)


def _load_scenario(name):
    from quad_drake.scenario import load_scenario

    return load_scenario(_scenario_source(name))


def _meshcat():
    """A Meshcat server, without Drake's "listening at" line (the caller says what it is for)."""
    from pydrake.geometry import Meshcat

    log = logging.getLogger("drake")
    level = log.level
    log.setLevel(logging.WARNING)
    try:
        return Meshcat()
    finally:
        log.setLevel(level)


class _ProgressBar:
    """A one-line progress bar over simulated time, on stderr."""

    def __init__(self, width: int = 40):
        self.width = width
        self.interactive = sys.stderr.isatty()
        self._last = -1

    def __call__(self, t: float, duration: float) -> None:
        frac = min(1.0, t / duration)
        if self.interactive:
            filled = int(round(frac * self.width))
            sys.stderr.write(
                f"\r  [{'#' * filled}{'.' * (self.width - filled)}] "
                f"{t:6.2f} / {duration:.2f} s simulated"
            )
            if frac >= 1.0:
                sys.stderr.write("\n")
            sys.stderr.flush()
        else:
            tenth = int(frac * 10)
            if tenth != self._last:
                self._last = tenth
                print(
                    f"  {100 * tenth // 10:3d} % ({t:.1f} / {duration:.1f} s simulated)",
                    file=sys.stderr,
                    flush=True,
                )


#: fly's options and the scenario fields they set (quad_drake.options.apply_options).
_FLY_OPTIONS = {
    "integrator": "simulator.integration_scheme",
    "accuracy": "simulator.accuracy",
    "forest": "forest.kind",
    "seed": "forest.seed",
    "backend": "backend",
    "planner": "planner.kind",
    "trajectory": "trajectory.kind",
    "controller": "controller_kind",
    "paper_faithful": "controller.paper_faithful",
}


def _option_file(option: str, load, path):
    """``load(path)`` for a file named by ``option``; errors name the option too."""
    try:
        return load(path)
    except FileNotFoundError as e:
        raise ConfigError(f"{option} {path}: {e}") from None
    except ConfigError as e:
        raise ConfigError(f"{option} {e}") from None


def _cmd_fly(args) -> int:
    from quad_drake import mission
    from quad_drake.atomic import check_output_folder
    from quad_drake.simulation import SimulationError

    check_output_folder(args.out)
    source = args.scenario or "paper_forest"
    scenario = _load_scenario(args.scenario)
    if (args.gains or args.paper_faithful) and (
        args.controller or scenario.controller_kind
    ) != "backstepping":
        option = "--gains" if args.gains else "--paper-faithful"
        raise ConfigError(
            f"{option} sets the backstepping controller, but controller_kind = "
            f"{args.controller or scenario.controller_kind!r} flies"
        )
    if args.vehicle:
        from quad_drake.params import QuadrotorParams

        scenario.vehicle = QuadrotorParams.airframe(args.vehicle)
        try:  # the airframe with the scenario's world, trajectory and controller
            scenario.validate()
        except ConfigError as e:
            raise ConfigError(f"--vehicle {args.vehicle} (with {source}): {e}") from None
    gains_source = None
    if args.gains:
        from quad_drake.controller.gains import (
            BacksteppingGains,
            bundled_gains_names,
            bundled_gains_path,
        )

        gains, gains_source = args.gains, f"file {args.gains}"
        if not os.path.exists(gains) and gains in bundled_gains_names():
            gains, gains_source = bundled_gains_path(gains), f"bundled {args.gains}"
        scenario.controller = _option_file("--gains", BacksteppingGains.from_yaml, gains)
        try:  # the gains with the scenario's vehicle and trajectory
            scenario.validate()
        except ConfigError as e:
            raise ConfigError(f"--gains {args.gains} (with {source}): {e}") from None
    from quad_drake.options import apply_options
    from quad_drake.planning.cli import check_seed_applies

    # --paper-faithful after --gains, which replaces the whole controller block
    apply_options(scenario, args, _FLY_OPTIONS, source=source)
    check_seed_applies(args, scenario, source)
    if args.accuracy is not None and not scenario.error_controlled:
        why = (
            "is fixed-step"
            if scenario.simulator.use_error_control
            else "runs with simulator.use_error_control: false"
        )
        raise ConfigError(
            f"--accuracy {args.accuracy:g} applies only to an error-controlled "
            f"integration, but {scenario.simulator.integration_scheme} {why}"
        )
    meshcat = None
    if args.meshcat or not args.no_replay:
        meshcat = _meshcat()
    live = meshcat if args.meshcat else None  # the live view's, kept up at the end
    if live is not None:
        print(f"live view: open {live.web_url()} in a browser", file=sys.stderr)
    print(
        f"flying {args.scenario or 'the bundled paper forest'} "
        f"({scenario.simulator.integration_scheme}, accuracy {scenario.simulator.accuracy:g})",
        file=sys.stderr,
    )
    from quad_drake.provenance import Sources

    sources = Sources(
        scenario=source, scenario_file=str(_scenario_source(args.scenario)), gains=gains_source
    )
    try:
        result = mission.fly(
            scenario.resolved(), meshcat=meshcat, progress=_ProgressBar(), sources=sources
        )
    except ValueError as e:  # forest, planning or run-length errors: name the file
        raise ConfigError(f"{args.scenario or 'paper_forest.yaml'}: {e}") from None
    except SimulationError as e:
        print(
            f"quad-drake fly: error: {e} ({len(e.logs.time)} samples were logged)", file=sys.stderr
        )
        return 3
    written = mission.write_outputs(
        result, args.out, replay=meshcat is not None and not args.no_replay
    )
    print(mission.summary_table(result.metrics))
    print(f"outputs in {args.out}: " + ", ".join(sorted(p.name for p in written.values())))
    if live is not None:
        print(
            f"Meshcat stays up at {live.web_url()}: press Enter or Ctrl-C to exit",
            file=sys.stderr,
            flush=True,
        )
        try:
            input()
        except EOFError:
            pass
    return 0


def _cmd_diagram(args) -> int:
    from quad_drake import mission
    from quad_drake.atomic import check_output_folder

    check_output_folder(args.out)
    written = mission.write_mission_graphs(_load_scenario(args.scenario), args.out)
    for path in written.values():
        print(path)
    return 0


def _build_parser() -> argparse.ArgumentParser:
    from quad_drake.kinds import CONTROLLER_KINDS, PLANT_MODELS

    parser = _Parser(
        prog="quad-drake",
        description="Quadrotor obstacle avoidance with integral backstepping, "
        "as a Drake systems diagram.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)

    lin = sub.add_parser(
        "linearize", help="linearize at hover and print A, B, controllability and eigenvalues"
    )
    lin.add_argument(
        "--params",
        metavar="FILE",
        help="vehicle parameters YAML (QuadrotorParams fields); default: OS4",
    )
    from quad_drake.airframes import AIRFRAMES

    lin.add_argument(
        "--vehicle",
        choices=AIRFRAMES,
        metavar="NAME",
        help=f"an identified airframe instead of --params: "
        f"{', '.join(AIRFRAMES)} (quad_drake/airframes)",
    )
    lin.add_argument(
        "--model",
        choices=PLANT_MODELS,
        default="newton_euler",
        help="plant model (default: newton_euler)",
    )
    lin.add_argument(
        "--closed-loop",
        action="store_true",
        help="linearize plant + integral backstepping controller",
    )
    lin.add_argument(
        "--gains",
        metavar="FILE",
        help="controller gains YAML (BacksteppingGains fields), with --closed-loop",
    )
    lin.add_argument(
        "--controller",
        choices=CONTROLLER_KINDS,
        help="the controller closing the loop, with --closed-loop (default: "
        "backstepping; lqr and geometric use their default settings)",
    )
    lin.add_argument(
        "--json", action="store_true", help="print the matrices and the spectrum as JSON"
    )
    lin.add_argument(
        "--motor-time-constant",
        type=float,
        metavar="TAU",
        help="first-order rotor lag [s] between controller and plant, with "
        "--closed-loop (default 0: ideal rotors; OS4: 0.1196)",
    )
    lin.set_defaults(func=_cmd_linearize)

    fly = sub.add_parser("fly", help="plan and fly a scenario (default: the paper forest)")
    fly.add_argument(
        "scenario",
        nargs="?",
        metavar="SCENARIO",
        help="scenario file, or the name of a bundled scenario such as "
        "paper_forest_motor_lag (default: paper_forest)",
    )
    fly.add_argument(
        "--out",
        default="out/fly",
        metavar="DIR",
        help="output folder, replaced as a whole by this run's files (default: out/fly)",
    )
    fly.add_argument(
        "--no-replay", action="store_true", help="do not record the Meshcat replay.html"
    )
    fly.add_argument(
        "--meshcat",
        action="store_true",
        help="live view: print the Meshcat URL, and keep the server up after "
        "the flight until Enter or Ctrl-C",
    )
    fly.add_argument(
        "--vehicle",
        choices=AIRFRAMES,
        metavar="NAME",
        help=f"fly an identified airframe instead of the scenario's vehicle: "
        f"{', '.join(AIRFRAMES)} (quad_drake/airframes)",
    )
    fly.add_argument(
        "--integrator",
        metavar="SCHEME",
        help="Drake integration scheme, e.g. runge_kutta3, runge_kutta5, "
        "radau3 (default: the scenario's)",
    )
    fly.add_argument(
        "--accuracy", type=float, metavar="A", help="integrator accuracy (default: the scenario's)"
    )
    fly.add_argument(
        "--paper-faithful",
        action="store_true",
        help="use the paper's control law (controller.paper_faithful)",
    )
    fly.add_argument(
        "--forest",
        choices=("scenario", "random"),
        help="the scenario's trees and boxes, or a seeded random forest in its "
        "map (forest.kind; default: the scenario's)",
    )
    fly.add_argument(
        "--seed",
        type=int,
        metavar="N",
        help="random forest seed (forest.seed; default: the scenario's)",
    )
    fly.add_argument(
        "--backend",
        choices=("modular", "fused"),
        help="modular systems of Fig. 1, or plant and controller fused into one "
        "compiled system (backend; default: the scenario's)",
    )
    from quad_drake.planning.cli import add_planner_arguments

    add_planner_arguments(fly)
    fly.add_argument(
        "--controller",
        choices=CONTROLLER_KINDS,
        help="integral backstepping, or a peer: LQR about hover, geometric "
        "on SO(3) (controller_kind; default: the scenario's)",
    )
    fly.add_argument(
        "--gains",
        metavar="FILE",
        help="backstepping gains YAML (BacksteppingGains fields) replacing the "
        "scenario's controller block, or the name of a bundled set: "
        "tuned (the automatically tuned gains)",
    )
    fly.set_defaults(func=_cmd_fly)

    diagram = sub.add_parser("diagram", help="render the mission and controller diagrams")
    diagram.add_argument(
        "scenario",
        nargs="?",
        metavar="SCENARIO",
        help="scenario file or bundled scenario name (default: paper_forest)",
    )
    diagram.add_argument(
        "--out", default="out/diagrams", metavar="DIR", help="output folder (default: out/diagrams)"
    )
    diagram.set_defaults(func=_cmd_diagram)

    from quad_drake.planning import cli as plan_cli

    plan = sub.add_parser("plan", help="plan the path and trajectory of a scenario")
    plan_cli.configure_parser(plan)
    plan.set_defaults(func=plan_cli.run)

    from quad_drake.tuning import __main__ as tune_cli

    tune = sub.add_parser(
        "tune",
        help="tune the backstepping gains automatically (cost and search: quad_drake.tuning)",
    )
    tune_cli.configure_parser(tune)
    tune.set_defaults(func=tune_cli.run)

    from quad_drake.campaign import cli as campaign_cli

    campaign = sub.add_parser(
        "campaign",
        help="a Monte Carlo campaign of missions drawn from a campaign file, in parallel",
    )
    campaign_cli.configure_parser(campaign)
    campaign.set_defaults(func=campaign_cli.run)
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("quad-drake")
    except PackageNotFoundError:
        return "unknown (not installed)"


#: Options that only apply together with another: (command, option's dest, does it
#: apply to these args?, what it needs). Given where it does not apply, an option is
#: refused, never ignored (_check_option_dependencies).
_APPLIES_ONLY = (
    tuple(
        ("linearize", dest, lambda a: a.closed_loop, "--closed-loop")
        for dest in ("gains", "controller", "motor_time_constant")
    )
    + (
        (
            "campaign",
            "workers",
            lambda a: a.scheduler is None,
            "local workers: the Dask scheduler of --scheduler has its own",
        ),
    )
    + tuple(
        (
            "campaign",
            dest,
            lambda a: a.write_scenario is None,
            "a campaign run: --write-scenario only writes one run's scenario",
        )
        for dest in ("resume", "workers", "scheduler", "no_progress")
    )
)


@contextlib.contextmanager
def _out_held(args):
    """Checks --out and holds it for the whole command (a second run into it is refused)."""
    out = getattr(args, "out", None)
    if out is None:
        yield
        return
    from quad_drake.atomic import check_writable_folder, output_lock

    # tune writes one file; the others a folder
    check_writable_folder(Path(out).absolute().parent if args.command == "tune" else out)
    with output_lock(out):
        yield


def _check_option_dependencies(args) -> None:
    """Refuses an option given where it does not apply (ConfigError naming both).

    An empty value (``--gains ''``) is refused too: read as "not given", it would
    quietly fall back to the default.
    """
    from quad_drake.options import as_typed, is_given

    for dest, value in vars(args).items():
        if value == "" and isinstance(value, str):
            name = dest.upper() if dest in ("scenario", "campaign") else as_typed(dest, True)
            raise ConfigError(f"{name} '': an empty value (leave the option out for the default)")
    for command, dest, applies, needs in _APPLIES_ONLY:
        value = getattr(args, dest, None)
        if args.command == command and is_given(value) and not applies(args):
            raise ConfigError(f"{as_typed(dest, value)} applies only with {needs}")


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line naming the command (exit 2)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def main(argv=None) -> int:
    """Runs the command line; returns the exit code.

    0: done; 2: bad input (one line naming the file or option, the field and
    the value); 3: the flight or the closed loop failed (diverged, stalled,
    unstable); 70: an internal error (one line; QUAD_DRAKE_TRACEBACK=1 shows
    the traceback); 130 / 143: stopped by Ctrl-C / SIGTERM.
    """
    from quad_drake import signals

    previous_handlers = signals.install()
    try:
        return _main(argv, signals)
    finally:
        signals.restore(previous_handlers)


def _main(argv, signals) -> int:
    words = sys.argv[1:] if argv is None else list(argv)
    # Named before parsing: a signal can arrive while the parser is being built.
    command = " ".join(["quad-drake", *[w for w in words if not w.startswith("-")][:1]])
    try:
        # Inside the try: a signal can arrive while the progress handler is set up too.
        enable_cli_progress()
        parser = _build_parser()
        args = parser.parse_args(argv)
        command = f"quad-drake {args.command}"
        _check_option_dependencies(args)
        with signals.deferred():  # every command needs Drake; its import is not interruptible
            import pydrake.all  # noqa: F401

            signals.defer_during_compiles()
        with _out_held(args):
            return args.func(args)
    except KeyboardInterrupt as e:
        print(f"{command}: {signals.describe(e)}", file=sys.stderr)
        return signals.exit_code(e)
    except Exception as e:
        interruption = signals.interruption_in(e)
        if interruption is None:
            return _failed(command, e)
        print(f"{command}: {signals.describe(interruption)}", file=sys.stderr)
        return signals.exit_code(interruption)


def _failed(command: str, error: Exception) -> int:
    """One line and the exit code for ``error``, raised by ``command``."""
    try:
        raise error
    except (ConfigError, ValueError, FileNotFoundError) as e:
        print(f"{command}: error: {_one_line(e)}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `quad-drake plan --json | head`: the reader has gone
        # Python would report the failed flush of stdout at exit: point it at /dev/null.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as e:  # an output that cannot be written, found late
        print(f"{command}: error: {e.filename or ''}: {e.strerror or e}", file=sys.stderr)
        return 2
    except Exception as e:  # a bug: one line, never a traceback (unless asked for)
        if os.environ.get("QUAD_DRAKE_TRACEBACK"):
            raise
        print(
            f"{command}: internal error: {type(e).__name__}: {_one_line(e)} (a bug: "
            f"QUAD_DRAKE_TRACEBACK=1 shows where)",
            file=sys.stderr,
        )
        return 70


def _one_line(error: BaseException) -> str:
    """``error``'s message on one line (Drake's and NumPy's messages may span several)."""
    return " ".join(str(error).split()) or type(error).__name__


if __name__ == "__main__":
    sys.exit(main())
