"""Campaign throughput of quad-drake's backends, a reference revision and two peers, in one run.

    python benchmarks/bench_campaign.py [--missions 40] [--workers 1 2] [--baseline REV]
                                        [--no-peers] [--peer-flights N] [--rotorpy-budget S]
                                        [--paper-duration S] [--quick] [--json PATH]

Three measurements on this machine, each a ratio against a baseline measured
in the same run:

1. Campaign: N missions (--missions) of the bundled campaign
   campaign_lag_limited (gusts, sensor noise, motor lag, mass error),
   flown by quad_drake.campaign.run_campaign on each worker count of
   --workers, for every backend of quad_drake.kinds.BACKENDS (a backend
   added there is measured without editing this file). A backend that
   cannot fly the campaign (its one-run probe comes back invalid_config) is
   listed with the reason. The same measurement runs on the git revision
   --baseline (extracted with git archive and run in a subprocess with this
   Python), the reference the throughput ratios are taken against. Figures:
   missions per minute (all N runs, wall time of run_campaign: drawing,
   planning, flying, writing) and vehicle-seconds per wall second (the
   simulated seconds of every flight summed, over the same wall time).
2. Peers, each in a fresh subprocess, when importable (pip install
   'quad-drake[bench]'): the campaign's vehicle-seconds split into one
   flight per flown mission (or --peer-flights). Crazyflow (JAX, fixed-step
   Euler at its default 500 Hz, its state controller at 100 Hz) flies them
   all at once in one batched simulation; RotorPy (its simulate loop, SE3
   controller, 100 Hz) flies them one after another until all are flown or
   --rotorpy-budget wall seconds have passed. Both track the same reference:
   a rest-to-rest quintic from hover to a waypoint 2 m away in half the
   flight, then hover there.
3. Paper mission: the bundled paper_forest flown (simulation only, the
   scenario's own integrator settings) by each backend that can fly it,
   against Drake's C++ QuadrotorPlant under LQR recovering hover for the
   same simulated time in the same process (benchmarks/bench_simulation.py).

--quick (a smoke test): 2 missions, one worker, a 5 s slice of the paper
mission, one repeat, no baseline revision; the peers' work in 8 flights and at most
5 s of RotorPy.
"""

import argparse
import copy
import dataclasses
import json
import math
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
# By path: a baseline revision older than this file's name runs it too (its scenarios,
# random_forest and paper_forest_motor_lag, are bundled there).
CAMPAIGN = str(HERE.parent / "quad_drake" / "scenarios" / "campaign_lag_limited.yaml")
PAPER = "paper_forest"
#: The code the throughput ratios are taken against: the revision whose campaign flew only
#: the modular diagram (and the fused one without sensor noise).
BASELINE_REVISION = "35a4497"
INSTALL_HINT = "pip install 'quad-drake[bench]' (or: pip install crazyflow rotorpy)"
WAYPOINT = np.array([2.0, 0.0, 0.0])  # m, the peers' waypoint relative to their start
START = np.array([0.0, 0.0, 1.0])  # m, where the peers hover at t = 0
#: Outcomes of a flown mission (quad_drake.campaign.results.OUTCOMES).
FLOWN = ("ok", "failed")


# --- quad-drake: the campaign and the paper mission (also run at the baseline revision) ---


def flight_seconds(row: dict, planned: float) -> float:
    """Simulated seconds of one campaign row: ``planned`` (trajectory + hold) for a finished
    flight, the time it stopped at for an aborted one, 0 for a run that did not fly."""
    if row.get("simulated_time_s") not in (None, ""):
        return float(row["simulated_time_s"])
    if row["outcome"] not in FLOWN:
        return 0.0
    if row.get("final_error_m") is not None:
        return planned
    stopped = re.search(r"\bt = ([0-9.eE+-]+) s", row.get("failure_reason") or "")
    return float(stopped.group(1)) if stopped else 0.0


def planned_seconds(campaign, seeds) -> dict[int, float]:
    """{run seed: trajectory duration + hold time [s]} of each drawn mission that has a path."""
    from quad_drake.campaign.draw import draw_scenario
    from quad_drake.mission import plan_mission

    durations = {}
    for seed in seeds:
        scenario = draw_scenario(campaign.config, campaign.scenario, seed)
        try:
            _, trajectory = plan_mission(scenario)
        except ValueError:  # no path, or a drawn scenario the planner refuses: not flown
            continue
        durations[seed] = mission_duration(scenario, trajectory)
    return durations


def with_backend(campaign, backend: str, runs: int):
    """The campaign with ``runs`` runs, every mission flown by ``backend``."""
    scenario = copy.deepcopy(campaign.scenario)
    scenario.backend = backend
    campaign = dataclasses.replace(campaign.with_overrides(runs=runs), scenario=scenario)
    if hasattr(campaign.config, "backend"):  # a campaign's own backend replaces the scenario's
        campaign = dataclasses.replace(
            campaign, config=dataclasses.replace(campaign.config, backend=backend)
        )
    return campaign


def run_timed(campaign, workers: int) -> tuple[float, list[dict]]:
    """(wall [s], rows) of run_campaign into a fresh folder."""
    from quad_drake.campaign.runner import run_campaign

    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        result = run_campaign(campaign, Path(out) / "campaign", workers=workers)
        return time.perf_counter() - start, result.rows


def measure_campaign(missions: int, workers: list[int]) -> list[dict]:
    """One entry per backend and worker count: wall, missions, flown, vehicle-seconds."""
    from quad_drake.campaign.cli import campaign_file
    from quad_drake.campaign.config import load_campaign
    from quad_drake.kinds import BACKENDS

    base = load_campaign(campaign_file(CAMPAIGN))
    durations = None
    results = []
    for backend in BACKENDS:
        # One run first: it tells whether this backend flies the campaign, and warms up
        # what a first flight in this process compiles or loads.
        _, (probe,) = run_timed(with_backend(base, backend, 1), 1)
        if probe["outcome"] == "invalid_config":
            results.append(dict(backend=backend, skipped=probe["failure_reason"]))
            print(f"campaign {backend}: cannot fly it ({probe['failure_reason']})", flush=True)
            continue
        for k in workers:
            campaign = with_backend(base, backend, missions)
            wall, rows = run_timed(campaign, k)
            if durations is None:  # the same draws for every backend: planned once, untimed
                durations = planned_seconds(campaign, [r["seed"] for r in rows])
            seconds = [flight_seconds(r, durations.get(r["seed"], 0.0)) for r in rows]
            entry = dict(
                backend=backend,
                workers=k,
                wall=wall,
                missions=len(rows),
                flown=sum(r["outcome"] in FLOWN for r in rows),
                succeeded=sum(bool(r["success"]) for r in rows),
                vehicle_seconds=sum(seconds),
                flight_seconds=seconds,
            )
            results.append(entry)
            print(
                f"campaign {backend}, {k} worker(s): {len(rows)} missions in {wall:.1f} s, "
                f"{entry['flown']} flown ({entry['vehicle_seconds']:.0f} vehicle-s), "
                f"{entry['succeeded']} succeeded",
                flush=True,
            )
    return results


def timed(run, repeats: int) -> tuple[float, list[float]]:
    """(median, all) wall times [s] of ``repeats`` calls of ``run``."""
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        walls.append(time.perf_counter() - start)
    return statistics.median(walls), walls


def measure_paper(duration: float | None, repeats: int) -> dict:
    """{"duration": simulated s, "backends": [...]}: the paper mission's simulation wall time
    per backend (the diagram is built and the trajectory planned outside the timing)."""
    from quad_drake.kinds import BACKENDS
    from quad_drake.mission import _initial_state, build_mission_diagram, plan_mission
    from quad_drake.scenario import bundled_scenario_path, load_scenario
    from quad_drake.simulation import simulate

    scenario = load_scenario(bundled_scenario_path(PAPER))
    plan, trajectory = plan_mission(scenario)
    length = duration or mission_duration(scenario, trajectory)
    entries = []
    for backend in BACKENDS:
        flown = copy.deepcopy(scenario)
        flown.backend = backend
        try:
            flown.validate()
            mission = build_mission_diagram(flown, plan=plan, trajectory=trajectory)
        except ValueError as e:  # ConfigError included: this backend cannot fly it
            entries.append(dict(backend=backend, skipped=str(e)))
            continue

        def run(mission=mission, flown=flown):
            return simulate(
                mission.diagram,
                mission.loop,
                duration=length,
                config=flown.simulator,
                initial_state=_initial_state(flown),
            )

        _, stats = run()  # a first run compiles or loads what the backend needs
        wall, walls = timed(run, repeats)
        entries.append(dict(backend=backend, wall=wall, walls=walls, steps=stats["steps"]))
        print(
            f"paper mission {backend}: {wall:.3f} s for {length:.1f} s ({stats['steps']} steps)",
            flush=True,
        )
    return dict(
        duration=length,
        max_step=scenario.simulator.max_step_size,
        accuracy=scenario.simulator.accuracy,
        backends=entries,
    )


def mission_duration(scenario, trajectory) -> float:
    """Simulated seconds of a mission: its trajectory and the hover hold after it."""
    return trajectory.position.end_time() + scenario.hold_time


def measure_quad_drake(args) -> dict:
    """Every quad-drake measurement with the quad_drake this Python imports."""
    import quad_drake

    return dict(
        package=str(Path(quad_drake.__file__).resolve().parent),
        campaign=measure_campaign(args.missions, args.workers),
        paper=measure_paper(args.paper_duration, args.repeats),
    )


def in_subprocess(part: str, args, env=None, cwd=None) -> dict | str:
    """PARTS[part] run by this script in a fresh Python: its result, or why it failed."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "result.json"
        command = [
            sys.executable,
            str(Path(__file__).resolve()),
            "--part",
            part,
            str(out),
            "--missions",
            str(args.missions),
            "--repeats",
            str(args.repeats),
            "--workers",
            *map(str, args.workers),
            "--flights",
            str(args.flights),
            "--seconds",
            str(args.seconds),
            "--rotorpy-budget",
            str(args.rotorpy_budget),
        ]
        if args.paper_duration:
            command += ["--paper-duration", str(args.paper_duration)]
        # In a folder of its own: what a peer leaves behind (MuJoCo's log) goes with it.
        run = subprocess.run(command, cwd=cwd or tmp, env=env, stderr=subprocess.PIPE, text=True)
        if run.returncode != 0:
            last = (run.stderr.strip().splitlines() or ["no message"])[-1]
            return f"failed (exit {run.returncode}): {last}"
        return json.loads(out.read_text())


def baseline(revision: str, args) -> dict | str:
    """measure_quad_drake at git ``revision`` (in a subprocess), or why it could not run."""
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(
            ["git", "-C", str(HERE.parent), "archive", revision, "quad_drake"], capture_output=True
        )
        if archive.returncode != 0:
            return f"git archive {revision} failed: {archive.stderr.decode().strip()}"
        subprocess.run(["tar", "-x", "-C", tmp], input=archive.stdout, check=True)
        # PYTHONPATH comes before site-packages and an editable install's finder: the
        # extracted package is the one imported, by the subprocess and by its workers.
        result = in_subprocess("quad-drake", args, env=dict(os.environ, PYTHONPATH=tmp), cwd=tmp)
        if isinstance(result, str):
            return f"revision {revision} {result}"
        if not result["package"].startswith(str(Path(tmp).resolve())):
            return f"revision {revision}: the subprocess imported {result['package']}"
        return result


# --- the peers ---


def quintic_reference(t, duration: float):
    """Position, velocity, acceleration [m, m/s, m/s^2] at times ``t`` (any shape) of the
    peers' reference: rest to rest from START to START + WAYPOINT in ``duration`` / 2 s, then
    hover. Arrays of shape t.shape + (3,)."""
    rise = duration / 2.0
    tau = np.clip(np.asarray(t, float) / rise, 0.0, 1.0)[..., None]
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2 / rise
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau) / rise**2
    return START + s * WAYPOINT, ds * WAYPOINT, dds * WAYPOINT


def measure_crazyflow(vehicles: int, duration: float) -> dict | str:
    """``vehicles`` Crazyflies in one batched Crazyflow simulation for ``duration`` s each."""
    try:
        from crazyflow.control import Control
        from crazyflow.sim import Sim
    except ImportError as e:
        return f"not installed ({e.name}): {INSTALL_HINT}"
    sim = Sim(n_worlds=vehicles, n_drones=1, control=Control.state, device="cpu")
    steps_per_command = sim.freq // sim.control_freq
    commands = int(round(duration * sim.control_freq))
    command = np.zeros((vehicles, 1, 16))  # x, v, a, quaternion (x, y, z, w), body rates
    command[..., 12] = 1.0

    def start():
        sim.reset()
        data = sim.data
        sim.data = data.replace(states=data.states.replace(pos=data.states.pos.at[...].set(START)))

    def fly(n):
        for i in range(n):
            p, v, a = quintic_reference((i + 1) / sim.control_freq, duration)
            command[..., 0:3], command[..., 3:6], command[..., 6:9] = p, v, a
            sim.state_control(command)
            sim.step(steps_per_command)
        return np.asarray(sim.data.states.pos)[:, 0]

    start()
    fly(1)  # compiles the step
    start()
    t0 = time.perf_counter()
    final = fly(commands)
    wall = time.perf_counter() - t0
    error = float(np.max(np.linalg.norm(final - (START + WAYPOINT), axis=1)))
    return dict(
        name=f"Crazyflow {version('crazyflow')}",
        detail=f"{vehicles} vehicles batched, Euler {sim.freq} Hz, state control "
        f"{sim.control_freq} Hz",
        vehicles=vehicles,
        duration=duration,
        wall=wall,
        vehicle_seconds=vehicles * duration,
        final_error_m=error,
    )


class _RotorPyReference:
    """quintic_reference as a RotorPy trajectory (flat outputs)."""

    def __init__(self, duration: float):
        self.duration = duration

    def update(self, t):
        p, v, a = quintic_reference(t, self.duration)
        zero = np.zeros(3)
        return {
            "x": p,
            "x_dot": v,
            "x_ddot": a,
            "x_dddot": zero,
            "x_ddddot": zero,
            "yaw": 0.0,
            "yaw_dot": 0.0,
            "yaw_ddot": 0.0,
        }


def measure_rotorpy(flights: int, duration: float, budget: float) -> dict | str:
    """RotorPy's simulate loop: up to ``flights`` flights of ``duration`` s, one after
    another, stopping once ``budget`` wall seconds have passed."""
    try:
        from rotorpy.controllers.quadrotor_control import SE3Control
        from rotorpy.environments import Environment
        from rotorpy.vehicles.crazyflie_params import quad_params
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError as e:
        return f"not installed ({e.name}): {INSTALL_HINT}"
    walls, errors, simulated = [], [], 0.0
    while len(walls) < flights and sum(walls) < budget:
        state = {
            "x": START.copy(),
            "v": np.zeros(3),
            "q": np.array([0.0, 0.0, 0.0, 1.0]),
            "w": np.zeros(3),
            "wind": np.zeros(3),
            "rotor_speeds": np.full(4, 1788.53),
        }  # RotorPy's Crazyflie hover speed
        env = Environment(
            vehicle=Multirotor(quad_params, initial_state=state),
            controller=SE3Control(quad_params),
            trajectory=_RotorPyReference(duration),
            sim_rate=100,
        )
        t0 = time.perf_counter()
        result = env.run(t_final=duration, terminate=False)
        walls.append(time.perf_counter() - t0)
        simulated += float(result["time"][-1])
        errors.append(float(np.linalg.norm(result["state"]["x"][-1] - (START + WAYPOINT))))
    return dict(
        name=f"RotorPy {version('rotorpy')}",
        detail=f"{len(walls)} flights one after another, SE3 control, 100 Hz",
        vehicles=len(walls),
        duration=duration,
        wall=sum(walls),
        vehicle_seconds=simulated,
        final_error_m=max(errors),
    )


def peer_work(campaign: list[dict], flights: int | None) -> tuple[int, float]:
    """(flights, seconds each) of the peers: the vehicle-seconds of the first measured
    campaign in ``flights`` flights (None: one per flown mission)."""
    flown = next((e for e in campaign if "skipped" not in e and e["vehicle_seconds"] > 0), None)
    if flown is None:
        return flights or 8, 20.0
    flights = flights or flown["flown"]
    return flights, flown["vehicle_seconds"] / flights


def cpp_reference(duration: float, accuracy: float, max_step: float, repeats: int) -> dict:
    """Drake's C++ QuadrotorPlant + LQR for ``duration`` s (bench_simulation.drake_cpp_lqr)."""
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    from bench_simulation import drake_cpp_lqr

    wall, walls, steps = drake_cpp_lqr(duration, accuracy, repeats, math.inf, max_step)
    return dict(wall=wall, walls=walls, steps=steps)


# --- the report ---


def throughput(entry: dict) -> float:
    """Vehicle-seconds per wall second of a measured campaign or peer."""
    return entry["vehicle_seconds"] / entry["wall"]


def fmt(x, spec=".3g") -> str:
    return "—" if x is None else format(x, spec)


def campaign_table(current: list[dict], old, revision: str) -> list[str]:
    """Markdown rows: each measured campaign, with its ratio to the baseline's modular
    diagram on the same number of workers (this revision's when no baseline ran)."""
    reference_code = revision if isinstance(old, dict) else "this revision"
    reference = {
        e["workers"]: e
        for e in (old["campaign"] if isinstance(old, dict) else current)
        if e["backend"] == "modular" and "skipped" not in e
    }
    rows = [
        "| code | backend | workers | missions (flown) | wall [s] | missions / min "
        "| vehicle-s | vehicle-s / wall s | × modular of " + reference_code + " |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    runs = [(revision, old["campaign"])] if isinstance(old, dict) else []
    runs.append(("this revision", current))
    for code, entries in runs:
        for e in entries:
            if "skipped" in e:
                rows.append(
                    f"| {code} | {e['backend']} | — | — | — | — | — | — | cannot fly it: "
                    f"{e['skipped']} |"
                )
                continue
            rate = throughput(e)
            ref = reference.get(e["workers"])
            ratio = rate / throughput(ref) if ref else None
            rows.append(
                f"| {code} | {e['backend']} | {e['workers']} | {e['missions']} "
                f"({e['flown']}) | {e['wall']:.1f} | {60 * e['missions'] / e['wall']:.1f} "
                f"| {e['vehicle_seconds']:.0f} | {rate:.1f} | {fmt(ratio, '.2f')} |"
            )
    return rows


def peer_table(peers: list, current: list[dict]) -> list[str]:
    """Markdown rows: each peer's throughput against this revision's best campaign."""
    best = max((e for e in current if "skipped" not in e), key=throughput, default=None)
    rate = throughput(best) if best else None
    label = f"{best['backend']}, {best['workers']} worker(s)" if best else "none"
    rows = [
        f"| peer | what | vehicle-s | wall [s] | vehicle-s / wall s | final error [m] "
        f"| quad-drake's best ({label}) ÷ peer |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, peer in peers:
        if isinstance(peer, str):
            rows.append(f"| {name} | {peer} | — | — | — | — | — |")
            continue
        peer_rate = throughput(peer)
        rows.append(
            f"| {peer['name']} | {peer['detail']} | {peer['vehicle_seconds']:.0f} "
            f"| {peer['wall']:.2f} | {peer_rate:.1f} | {peer['final_error_m']:.2g} "
            f"| {fmt(rate / peer_rate if rate else None, '.3g')} |"
        )
    return rows


def paper_table(current: dict, old, revision: str, cpp: dict) -> list[str]:
    """Markdown rows: the paper mission's wall time per backend, over Drake's C++ + LQR."""
    rows = [
        f"| code | backend | wall [s] | steps | × Drake C++ + LQR ({cpp['wall'] * 1e3:.1f} ms, "
        f"{cpp['steps']} steps) |",
        "|---|---|---|---|---|",
    ]
    runs = [(revision, old["paper"])] if isinstance(old, dict) else []
    runs.append(("this revision", current))
    for code, paper in runs:
        for e in paper["backends"]:
            if "skipped" in e:
                rows.append(f"| {code} | {e['backend']} | — | — | cannot fly it: {e['skipped']} |")
            else:
                rows.append(
                    f"| {code} | {e['backend']} | {e['wall']:.3f} | {e['steps']} "
                    f"| {e['wall'] / cpp['wall']:.1f} |"
                )
    return rows


def report(args, current, old, peers, cpp, loads, total) -> str:
    """The three tables and the machine they were measured on, as Markdown."""
    out = [
        f"Machine: {os.cpu_count()} cores, {platform.processor() or platform.machine()}; load "
        f"(1, 5, 15 min) {', '.join(f'{x:.2f}' for x in loads[0])} at start, "
        f"{', '.join(f'{x:.2f}' for x in loads[1])} at end; whole run {total:.0f} s.",
        "",
    ]
    if isinstance(old, str):
        out += [f"Baseline revision not measured: {old}", ""]
    out += [f"Campaign {Path(CAMPAIGN).stem}, {args.missions} missions:", ""]
    out += campaign_table(current["campaign"], old, args.baseline)
    if peers:
        vehicles, duration = peer_work(current["campaign"], args.peer_flights)
        out += [
            "",
            f"Peers: {vehicles} flights of {duration:.1f} s, hover to a waypoint "
            f"{np.linalg.norm(WAYPOINT):g} m away (the campaign's vehicle-seconds):",
            "",
        ]
        out += peer_table(peers, current["campaign"])
    paper = current["paper"]
    out += [
        "",
        f"Paper mission ({PAPER}, {paper['duration']:.1f} s simulated, accuracy "
        f"{paper['accuracy']:g}, max step {paper['max_step']:g} s; Drake C++ "
        f"QuadrotorPlant + LQR recovering hover for as long, RK3 at the same accuracy; "
        f"median of {args.repeats}):",
        "",
    ]
    out += paper_table(paper, old, args.baseline, cpp)
    return "\n".join(out)


#: What ``--part NAME PATH`` runs (and writes to PATH as JSON).
PARTS = {
    "quad-drake": measure_quad_drake,
    "Crazyflow": lambda args: measure_crazyflow(args.flights, args.seconds),
    "RotorPy": lambda args: measure_rotorpy(args.flights, args.seconds, args.rotorpy_budget),
}


def parse_args(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--missions", type=int, help="campaign missions per measurement (default 40; --quick: 2)"
    )
    parser.add_argument(
        "--workers", type=int, nargs="+", help="worker counts to measure (default 1 2; --quick: 1)"
    )
    parser.add_argument(
        "--repeats",
        type=int,
        help="paper-mission runs per backend, the median is reported (default 3; --quick: 1)",
    )
    parser.add_argument(
        "--baseline",
        default=None,
        metavar="REV",
        help=f"git revision the ratios are taken against (default "
        f"{BASELINE_REVISION}; --quick: none); '' to skip",
    )
    parser.add_argument("--no-peers", action="store_true", help="skip Crazyflow and RotorPy")
    parser.add_argument(
        "--peer-flights",
        type=int,
        metavar="N",
        help="the peers fly the campaign's vehicle-seconds in N flights, "
        "Crazyflow all at once (default: one per flown mission; "
        "--quick: 8)",
    )
    parser.add_argument(
        "--rotorpy-budget",
        type=float,
        metavar="S",
        help="wall seconds RotorPy may fly for (default 60; --quick: 5)",
    )
    parser.add_argument(
        "--paper-duration",
        type=float,
        help="simulate only the first S "
        "seconds of the paper mission (default: all of it; --quick: 5)",
    )
    parser.add_argument("--quick", action="store_true", help="smoke test: see the docstring")
    parser.add_argument("--json", metavar="PATH", help="also write every figure as JSON")
    # One part of the run in a subprocess (quad-drake at the baseline revision, each peer):
    parser.add_argument("--part", nargs=2, metavar=("NAME", "PATH"), help=argparse.SUPPRESS)
    parser.add_argument("--flights", type=int, default=8, help=argparse.SUPPRESS)
    parser.add_argument("--seconds", type=float, default=20.0, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    defaults = dict(
        missions=(2, 40),
        workers=([1], [1, 2]),
        repeats=(1, 3),
        baseline=("", BASELINE_REVISION),
        paper_duration=(5.0, None),
        rotorpy_budget=(5.0, 60.0),
        peer_flights=(8, None),
    )
    for key, (quick, full) in defaults.items():
        if getattr(args, key) is None:
            setattr(args, key, quick if args.quick else full)
    for key in ("missions", "repeats", "peer_flights"):
        if getattr(args, key) is not None and getattr(args, key) < 1:
            parser.error(f"--{key.replace('_', '-')} = {getattr(args, key)}: must be >= 1")
    if any(k < 1 for k in args.workers):
        parser.error(f"--workers = {args.workers}: each must be >= 1")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.part:
        name, path = args.part
        Path(path).write_text(json.dumps(PARTS[name](args)))
        return 0
    loads = [os.getloadavg()]
    started = time.perf_counter()
    current = measure_quad_drake(args)
    old = baseline(args.baseline, args) if args.baseline else None
    peers = []
    if not args.no_peers:
        args.flights, args.seconds = peer_work(current["campaign"], args.peer_flights)
        # Each in a fresh Python: Crazyflow must be imported before SciPy, and neither
        # peer's threads or caches should be left running beside the other.
        peers = [(name, in_subprocess(name, args)) for name in ("Crazyflow", "RotorPy")]
        for name, peer in peers:
            print(f"{name}: {peer if isinstance(peer, str) else peer['detail']}", flush=True)
    paper = current["paper"]
    cpp = cpp_reference(paper["duration"], paper["accuracy"], paper["max_step"], args.repeats)
    loads.append(os.getloadavg())
    text = report(args, current, old, peers, cpp, loads, time.perf_counter() - started)
    print()
    print(text)
    if args.json:
        from quad_drake.atomic import write_text_atomic

        write_text_atomic(
            Path(args.json),
            json.dumps(dict(current=current, baseline=old, peers=dict(peers), cpp=cpp), indent=1),
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
