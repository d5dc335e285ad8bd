"""Work-precision benchmark of the paper mission: Drake diagrams against scipy, in one run.

    python benchmarks/bench_simulation.py [--quick] [--repeats 3] [--output-dir benchmarks]

On the bundled paper forest (37.5 s simulated; --quick: the first 5 s, one
accuracy each, one repeat) it measures, per configuration, the wall time
(median of --repeats; runs slower than --slow seconds are run once), the
steps or right-hand-side evaluations, and the position error against a
reference solution:

- the mission diagram of quad_drake.mission.build_mission_diagram, run by
  quad_drake.simulation.simulate with Drake's RK3 and error control, for
  backend "modular" (the systems of Fig. 1) and "fused" (one LeafSystem
  with a numba derivative), at accuracies 1e-3 .. 1e-6 (max step 50 ms, the
  scenario default; recorded at the integrator's steps, sampled every 10 ms);
- scipy.integrate.solve_ivp (RK23, RK45, DOP853, LSODA; atol = 1e-3 rtol)
  on the same closed loop, with two right-hand sides: "Python", the
  modular diagram's own EvalTimeDerivatives at (t, x) (its Python
  LeafSystems, evaluated through Drake's ports, no Simulator), and
  "compiled", the fused loop's numba function
  quad_drake.laws.closed_loop.closed_loop called directly with the reference
  read from the same PiecewisePolynomials;
- Drake's C++ pydrake.examples.QuadrotorPlant under a
  pydrake.systems.controllers.LinearQuadraticRegulator, recovering hover from
  a 1 m offset for the same simulated time with the same integrator: the
  speed a compiled Drake diagram reaches (a different vehicle and task, so
  its error is not comparable and not reported).

- the default mission run of the code before the fused backend (git
  revision --baseline, cae55ee: the modular diagram with 10 ms loggers),
  extracted with git archive and run in a subprocess with this Python: the
  baseline the speed-ups are ratios of (targets: 3x modular, 20x fused).

Reference: solve_ivp DOP853 at rtol 1e-11, atol 1e-12 on the compiled
right-hand side (checked against the fused diagram at RK5 accuracy 1e-10).
Error: max over the 10 ms grid of |p - p_ref| [m]. Ratios at equal error
interpolate each method's work-precision curve (log wall vs log error) at
the whole decades of error the modular diagram's curve spans (up to three,
the coarsest); no extrapolation. Writes the table into README.md between
the markers (text outside them is kept) and work_precision.png into
--output-dir.
"""

import argparse
import copy
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from pydrake.examples import QuadrotorPlant as DrakeQuadrotorPlant
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.controllers import LinearQuadraticRegulator
from pydrake.systems.framework import DiagramBuilder
from scipy.integrate import solve_ivp

from quad_drake.atomic import atomic_path, write_text_atomic
from quad_drake.laws.closed_loop import N_OUTPUTS
from quad_drake.mission import build_mission_diagram, plan_mission
from quad_drake.recording import state_indices
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import _jerk_and_snap, simulate

HERE = Path(__file__).resolve().parent
BEGIN, END = "<!-- bench_simulation: begin -->", "<!-- bench_simulation: end -->"
GRID = 0.01  # s, the common time grid of the error metric
ACCURACIES = (1e-3, 1e-4, 1e-5, 1e-6)
DEFAULT_ACCURACY = 1e-4  # the scenario's simulator.accuracy
# Ranges chosen so that every curve spans the modular diagram's errors (1e-9 .. 1e-6 m).
RTOLS = {
    "RK23": (1e-3, 1e-4, 1e-5, 1e-6, 1e-7),
    "RK45": (1e-3, 1e-4, 1e-5, 1e-6, 1e-7),
    "DOP853": (1e-3, 1e-4, 1e-5, 1e-6, 1e-7),
    "LSODA": (1e-4, 1e-5, 1e-6, 1e-7, 1e-8),
}


def timed(run, repeats, slow):
    """(median wall [s], walls, the last result); one run only when the first is slow."""
    walls, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = run()
        walls.append(time.perf_counter() - start)
        if walls[0] > slow:
            break
    return statistics.median(walls), walls, result


class Mission:
    """The paper mission, planned once; diagrams, reference and right-hand sides from it."""

    def __init__(self, duration=None):
        self.scenario = load_scenario(bundled_scenario_path("paper_forest"))
        self.plan, self.trajectory = plan_mission(self.scenario)
        full = self.build("modular")
        self.duration = duration or full.duration
        self.grid = np.arange(0.0, self.duration + 0.5 * GRID, GRID)
        self.x0_plant = np.zeros(12)
        self.x0_plant[:3] = self.scenario.start
        self.x0_plant[5] = self.scenario.yaw

    def build(self, backend):
        scenario = copy.deepcopy(self.scenario)
        scenario.backend = backend
        return build_mission_diagram(scenario, plan=self.plan, trajectory=self.trajectory)

    def config(self, accuracy, scheme="runge_kutta3"):
        base = self.scenario.simulator
        return SimulatorConfig(
            integration_scheme=scheme,
            accuracy=accuracy,
            max_step_size=base.max_step_size,
            use_error_control=True,
        )

    def drake(self, backend, accuracy, repeats, slow, scheme="runge_kutta3"):
        """The mission diagram under simulate(): (wall, walls, steps, positions on the grid)."""
        # Building is not part of the simulation's cost.
        mission = self.build(backend)
        config = self.config(accuracy, scheme)

        def simulate_only():
            return simulate(
                mission.diagram,
                mission.loop,
                duration=self.duration,
                config=config,
                initial_state=self.x0_plant,
            )

        wall, walls, (logs, stats) = timed(simulate_only, repeats, slow)
        p = np.vstack([np.interp(self.grid, logs.time, logs.state[i]) for i in range(3)])
        return wall, walls, stats["steps"], p

    def python_rhs(self):
        """f(t, x) of the modular diagram (EvalTimeDerivatives), x0, and the plant's slice."""
        mission = self.build("modular")
        diagram, plant = mission.diagram, mission.loop.plant
        context = diagram.CreateDefaultContext()
        at = state_indices(diagram, plant, 12).start
        x0 = np.zeros(context.num_continuous_states())
        x0[at : at + 12] = self.x0_plant

        def f(t, x):
            context.SetTime(t)
            # Not through a held mutable reference: that would not invalidate Drake's caches.
            context.SetContinuousState(x)
            return diagram.EvalTimeDerivatives(context).CopyToVector()

        return f, x0, slice(at, at + 3)

    def compiled_rhs(self):
        """f(t, x) calling quad_drake.laws.closed_loop.closed_loop as FusedQuadrotorLoop does."""
        mission = self.build("fused")
        loop = mission.loop.plant
        reference = mission.reference
        d1, d2 = reference.derivative(1), reference.derivative(2)
        jerk = _jerk_and_snap(reference)
        snap = jerk.derivative(1)
        ref, js, zeros6, still_air = np.empty(9), np.zeros(6), np.zeros(6), np.zeros(3)
        true_state = np.zeros(0)  # no sensor: the loop reads the plant's own state
        out = np.empty(N_OUTPUTS)
        yaw = float(self.scenario.yaw)
        if (
            np.any(self.scenario.disturbance.as_vector())
            or self.scenario.wind.is_active
            or self.scenario.push.is_active
        ):
            raise SystemExit(
                "bench_simulation: the compiled right-hand side carries no "
                "disturbance; the paper scenario has none"
            )
        x0 = mission.diagram.CreateDefaultContext().get_continuous_state_vector().CopyToVector()
        x0[:12] = self.x0_plant
        needs_js = loop.needs_jerk_snap

        def f(t, x):
            ref[0:3] = reference.value(t)[:, 0]
            ref[3:6] = d1.value(t)[:, 0]
            ref[6:9] = d2.value(t)[:, 0]
            if needs_js:
                js[0:3] = jerk.value(t)[:, 0]
                js[3:6] = snap.value(t)[:, 0]
            xdot = np.empty(x.size)
            loop._law(x, true_state, ref, js, yaw, zeros6, still_air, loop._parameters, xdot, out)
            return xdot

        return f, x0, slice(0, 3)

    def ivp(self, rhs, method, rtol, repeats, slow, atol=None):
        f, x0, pos = rhs
        counter = [0]

        def counted(t, x):
            counter[0] += 1
            return f(t, x)

        def run():
            counter[0] = 0
            sol = solve_ivp(
                counted,
                (0.0, self.duration),
                x0,
                method=method,
                rtol=rtol,
                atol=atol if atol is not None else 1e-3 * rtol,
                t_eval=self.grid,
            )
            if sol.status != 0:
                raise RuntimeError(f"solve_ivp {method} rtol {rtol:g}: {sol.message}")
            return sol

        wall, walls, sol = timed(run, repeats, slow)
        return wall, walls, counter[0], sol.y[pos]


def drake_cpp_lqr(duration, accuracy, repeats, slow, max_step):
    """Drake's C++ quadrotor under LQR: (wall, walls, steps), hover recovery from 1 m."""
    plant = DrakeQuadrotorPlant()
    context = plant.CreateDefaultContext()
    context.SetContinuousState(np.zeros(12))
    plant.get_input_port(0).FixValue(context, np.full(4, plant.m() * plant.g() / 4))
    builder = DiagramBuilder()
    plant = builder.AddSystem(plant)
    lqr = builder.AddSystem(LinearQuadraticRegulator(plant, context, np.eye(12), np.eye(4)))
    builder.Connect(plant.get_output_port(0), lqr.get_input_port())
    builder.Connect(lqr.get_output_port(), plant.get_input_port(0))
    diagram = builder.Build()
    config = SimulatorConfig(
        integration_scheme="runge_kutta3",
        accuracy=accuracy,
        max_step_size=max_step,
        use_error_control=True,
    )
    x0 = np.zeros(12)
    x0[0] = 1.0

    def run():
        simulator = Simulator(diagram)
        ApplySimulatorConfig(config, simulator)
        plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()).SetContinuousState(x0)
        simulator.Initialize()
        simulator.AdvanceTo(duration)
        return simulator.get_integrator().get_num_steps_taken()

    wall, walls, steps = timed(run, repeats, slow)
    return wall, walls, steps


BASELINE_RUN = """
import json, sys, time
from quad_drake.mission import _initial_state, build_mission_diagram
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import simulate
scenario = load_scenario(bundled_scenario_path("paper_forest"))
mission = build_mission_diagram(scenario)
walls = []
for _ in range(int(sys.argv[1])):
    start = time.perf_counter()
    logs, stats = simulate(mission.diagram, mission.loop, duration=mission.duration,
                           config=scenario.simulator, initial_state=_initial_state(scenario))
    walls.append(time.perf_counter() - start)
print(json.dumps({"walls": walls, "steps": stats["steps"]}))
"""


def baseline(revision, repeats):
    """The default mission run at git ``revision``: (median wall [s], walls, steps), or None."""
    root = HERE.parent
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(
            ["git", "-C", str(root), "archive", revision, "quad_drake"], capture_output=True
        )
        if archive.returncode != 0:
            print(
                f"baseline {revision}: git archive failed: {archive.stderr.decode().strip()}",
                flush=True,
            )
            return None
        subprocess.run(["tar", "-x", "-C", tmp], input=archive.stdout, check=True)
        env = dict(os.environ, PYTHONPATH=tmp)
        run = subprocess.run(
            [sys.executable, "-c", BASELINE_RUN, str(repeats)],
            cwd=tmp,
            env=env,
            capture_output=True,
            text=True,
        )
        if run.returncode != 0:
            print(f"baseline {revision} failed:\n{run.stderr}", flush=True)
            return None
    result = json.loads(run.stdout.strip().splitlines()[-1])
    return statistics.median(result["walls"]), result["walls"], result["steps"]


def interpolate_wall(rows, error):
    """Wall time [s] at ``error`` on the curve through rows (log-log); None outside it."""
    points = sorted((r["error"], r["wall"]) for r in rows if r["error"] > 0)
    for (e0, w0), (e1, w1) in zip(points, points[1:]):
        if e0 <= error <= e1:
            if e1 == e0:
                return min(w0, w1)
            s = (math.log(error) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(w0) + s * (math.log(w1) - math.log(w0)))
    return None


def target_errors(errors):
    """Whole decades [m] within the range of ``errors`` (the coarsest three), else its middle."""
    lo, hi = min(errors), max(errors)
    decades = [10.0**k for k in range(math.ceil(math.log10(lo)), math.floor(math.log10(hi)) + 1)]
    return decades[-3:] if decades else [math.sqrt(lo * hi)]


def fmt(x, spec):
    return "—" if x is None else format(x, spec)


def tables(
    rows, cpp, duration, reference_check, loads, total_wall, repeats, old=None, revision=None
):
    curves = {}
    for r in rows:
        curves.setdefault(r["method"], []).append(r)
    out = [
        f"Paper mission, {duration:.1f} s simulated; machine load (1, 5, 15 min) "
        f"{loads[0][0]:.2f}, {loads[0][1]:.2f}, {loads[0][2]:.2f} at start, "
        f"{loads[1][0]:.2f}, {loads[1][1]:.2f}, {loads[1][2]:.2f} at end; "
        f"{os.cpu_count()} cores; whole run {total_wall:.0f} s. Wall: median of "
        f"{repeats} runs (one when a run is slow). Reference: solve_ivp DOP853 rtol 1e-11 on "
        f"the compiled right-hand side; it differs from the fused diagram at RK5 accuracy "
        f"1e-10 by {reference_check:.2g} m.",
        "",
        "| method | tolerance | max \\|p - p_ref\\| [m] | wall [s] | sim / wall "
        "| steps (Drake) or RHS evaluations (scipy) | µs per step or evaluation |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['method']} | {r['tol']:g} | {r['error']:.3g} | {r['wall']:.3g} "
            f"| {duration / r['wall']:.1f} | {r['work']} {r['unit']} "
            f"| {1e6 * r['wall'] / r['work']:.1f} |"
        )
    for r in cpp:
        out.append(
            f"| Drake C++ QuadrotorPlant + LQR (hover recovery; error not comparable) "
            f"| {r['tol']:g} | — | {r['wall']:.3g} | {duration / r['wall']:.0f} "
            f"| {r['work']} steps | {1e6 * r['wall'] / r['work']:.1f} |"
        )
    base, rk23 = "Drake modular, RK3", "solve_ivp RK23, compiled"
    targets = target_errors([r["error"] for r in curves[base]])
    out += [
        "",
        "Wall time at equal error (interpolated on each curve, log-log): "
        "seconds, and the speed-up over the default modular diagram and over "
        "solve_ivp RK23 on the compiled right-hand side (> 1: faster).",
        "",
        "| method | "
        + " | ".join(f"wall @ {e:g} m | × modular | × RK23 compiled" for e in targets)
        + " |",
        "|---|" + "---|---|---|" * len(targets),
    ]
    for name, curve in curves.items():
        cells = []
        for e in targets:
            w, wb, wr = (interpolate_wall(c, e) for c in (curve, curves[base], curves[rk23]))
            cells += [
                fmt(w, ".3g"),
                fmt(wb / w if w and wb else None, ".2f"),
                fmt(wr / w if w and wr else None, ".2f"),
            ]
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    cpp_us = statistics.median(1e6 * r["wall"] / r["work"] for r in cpp)
    mod_us = {r["tol"]: 1e6 * r["wall"] / r["work"] for r in curves[base]}
    fus_us = {r["tol"]: 1e6 * r["wall"] / r["work"] for r in curves["Drake fused, RK3"]}
    out += [
        "",
        f"Cost per step: Drake C++ quadrotor + LQR {cpp_us:.1f} µs; modular diagram "
        + ", ".join(f"{v:.0f} µs ({v / cpp_us:.0f}×) at {k:g}" for k, v in mod_us.items())
        + "; fused diagram "
        + ", ".join(f"{v:.1f} µs ({v / cpp_us:.1f}×) at {k:g}" for k, v in fus_us.items())
        + ".",
    ]
    if old is not None:
        default = {r["method"]: r for r in rows if r["tol"] == DEFAULT_ACCURACY}
        modular, fused = default[base], default["Drake fused, RK3"]
        out += [
            "",
            f"Against the default run before the fused backend (revision {revision}, the modular "
            f"diagram with 10 ms loggers, accuracy {DEFAULT_ACCURACY:g}; {old[2]} steps, "
            f"{old[0]:.3g} s, runs {', '.join(f'{w:.3g}' for w in old[1])}): the default "
            f"modular diagram now {modular['wall']:.3g} s ({old[0] / modular['wall']:.2f}×, "
            f"{modular['work']} steps), the fused one {fused['wall']:.3g} s "
            f"({old[0] / fused['wall']:.1f}×). Targets: 3× and 20×.",
        ]
    return "\n".join(out)


def write_readme(path, table):
    path = Path(path)
    text = (
        path.read_text()
        if path.exists()
        else (
            "# Benchmarks\n\n`python benchmarks/bench_simulation.py` regenerates the section "
            "between the markers below and `work_precision.png`.\n\n"
        )
    )
    block = f"{BEGIN}\n{table}\n{END}"
    if BEGIN in text and END in text:
        text = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: block, text, flags=re.S)
    else:
        text = text.rstrip("\n") + "\n\n" + block + "\n"
    write_text_atomic(path, text)


def plot(path, rows, duration):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = {}
    for r in rows:
        curves.setdefault(r["method"], []).append(r)
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for name, curve in curves.items():
        curve = sorted(curve, key=lambda r: r["tol"])
        style = "-" if name.startswith("Drake") else ("--" if "compiled" in name else ":")
        ax.loglog(
            [r["wall"] for r in curve],
            [max(r["error"], 1e-14) for r in curve],
            style,
            marker="o",
            label=name,
        )
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("max |p - p_ref| [m]")
    ax.set_title(f"Paper mission, {duration:.1f} s simulated: work-precision")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="smoke test: a 5 s slice, one accuracy each, one repeat",
    )
    parser.add_argument("--repeats", type=int, default=3, help="runs per configuration")
    parser.add_argument(
        "--slow", type=float, default=8.0, help="a first run longer than this [s] is not repeated"
    )
    parser.add_argument(
        "--baseline",
        default="cae55ee",
        help="git revision whose default run the speed-ups are ratios of ('' to skip)",
    )
    parser.add_argument(
        "--output-dir", default=str(HERE), help="where README.md and work_precision.png go"
    )
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats = {args.repeats}: must be >= 1")
    loads = [os.getloadavg()]
    print("load average at start: {:.2f} {:.2f} {:.2f}".format(*loads[0]), flush=True)
    started = time.perf_counter()
    repeats = 1 if args.quick else args.repeats
    mission = Mission(duration=5.0 if args.quick else None)
    pick = (lambda values: values[1:2]) if args.quick else (lambda values: values)
    compiled = mission.compiled_rhs()
    compiled[0](0.0, compiled[1])  # compile (or load numba's cache) outside the timings

    _, _, _, p_ref = mission.ivp(compiled, "DOP853", 1e-11, 1, math.inf, atol=1e-12)
    _, _, _, p_check = mission.drake("fused", 1e-10, 1, math.inf, scheme="runge_kutta5")
    reference_check = float(np.max(np.linalg.norm(p_check - p_ref, axis=0)))
    print(f"reference: DOP853 rtol 1e-11 vs fused RK5 1e-10: {reference_check:.2g} m", flush=True)

    rows = []

    def record(method, tol, wall, walls, work, unit, p):
        error = float(np.max(np.linalg.norm(p - p_ref, axis=0)))
        rows.append(dict(method=method, tol=tol, wall=wall, work=work, unit=unit, error=error))
        print(
            f"{method:<28} {tol:>8g}  error {error:9.3g} m  wall {wall:8.3f} s "
            f"(runs {', '.join(f'{w:.3f}' for w in walls)})  {work} {unit}",
            flush=True,
        )

    for backend in ("modular", "fused"):
        for accuracy in pick(ACCURACIES):
            wall, walls, steps, p = mission.drake(backend, accuracy, repeats, args.slow)
            record(f"Drake {backend}, RK3", accuracy, wall, walls, steps, "steps", p)
    python = mission.python_rhs()
    for kind, rhs in (("compiled", compiled), ("Python", python)):
        for method, rtols in RTOLS.items():
            for rtol in pick(rtols):
                wall, walls, nfev, p = mission.ivp(rhs, method, rtol, repeats, args.slow)
                record(f"solve_ivp {method}, {kind}", rtol, wall, walls, nfev, "evaluations", p)
    cpp = []
    for accuracy in pick(ACCURACIES):
        wall, walls, steps = drake_cpp_lqr(
            mission.duration, accuracy, repeats, args.slow, mission.scenario.simulator.max_step_size
        )
        cpp.append(dict(tol=accuracy, wall=wall, work=steps))
        print(
            f"{'Drake C++ quadrotor + LQR':<28} {accuracy:>8g}  wall {wall:8.4f} s  {steps} steps",
            flush=True,
        )

    old = None
    if args.baseline and not args.quick:
        old = baseline(args.baseline, repeats)
        if old is not None:
            print(
                f"{'baseline ' + args.baseline:<28} {DEFAULT_ACCURACY:>8g}  wall "
                f"{old[0]:8.3f} s (runs {', '.join(f'{w:.3f}' for w in old[1])})  "
                f"{old[2]} steps",
                flush=True,
            )
    loads.append(os.getloadavg())
    print("load average at end: {:.2f} {:.2f} {:.2f}".format(*loads[1]))
    table = tables(
        rows,
        cpp,
        mission.duration,
        reference_check,
        loads,
        time.perf_counter() - started,
        repeats,
        old,
        args.baseline,
    )
    print()
    print(table)
    out = Path(args.output_dir)
    write_readme(out / "README.md", table)
    plot(out / "work_precision.png", rows, mission.duration)
    print(f"\nwrote {out / 'README.md'} and {out / 'work_precision.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
