"""Cost of simulating the closed loop, against Drake's C++ quadrotor loop in the same run.

    python benchmarks/bench_simulation.py [--seconds 10]

Each loop starts 1 m from its hover target and is simulated for --seconds of
simulated time with the same integrator (RK3, error control, accuracy 1e-4,
max step 50 ms, the scenario default). Printed per loop: wall time,
integrator steps, microseconds per step, simulated/wall ratio and the cost
per step relative to the baseline, Drake's C++ pydrake.examples.QuadrotorPlant
under its C++ StabilizingLQRController (a lower bound for any Python loop).
"""

import argparse
import time

import numpy as np
from pydrake.examples import QuadrotorPlant as DrakeQuadrotorPlant
from pydrake.examples import StabilizingLQRController
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder

from quad_drake import BacksteppingGains
from quad_drake.scenario import default_simulator_config
from quad_drake.simulation import add_tracking_loop, constant_reference


def run(diagram, set_initial, seconds):
    sim = Simulator(diagram)
    ApplySimulatorConfig(default_simulator_config(), sim)
    set_initial(sim.get_mutable_context())
    sim.Initialize()
    start = time.perf_counter()
    sim.AdvanceTo(seconds)
    wall = time.perf_counter() - start
    return wall, sim.get_integrator().get_num_steps_taken()


def drake_baseline(seconds):
    b = DiagramBuilder()
    plant = b.AddSystem(DrakeQuadrotorPlant())
    ctrl = b.AddSystem(StabilizingLQRController(plant, [0.0, 0.0, 1.0]))
    b.Connect(plant.get_output_port(0), ctrl.get_input_port())
    b.Connect(ctrl.get_output_port(), plant.get_input_port(0))
    diagram = b.Build()

    def init(ctx):
        x0 = np.zeros(12)
        x0[0] = 1.0
        x0[2] = 1.0
        plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(x0)
    return run(diagram, init, seconds)


def quad_drake_loop(seconds, gains):
    b = DiagramBuilder()
    loop = add_tracking_loop(b, trajectory=constant_reference([0, 0, 1.0], seconds), gains=gains)
    diagram = b.Build()

    def init(ctx):
        x0 = np.zeros(12)
        x0[0] = 1.0
        x0[2] = 1.0
        loop.plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(x0)
    return run(diagram, init, seconds)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated time [s]")
    args = parser.parse_args(argv)
    rows = [("Drake C++ plant + C++ LQR (baseline)", drake_baseline(args.seconds))]
    for mode in ("flatness", "filter", "zero"):
        rows.append((f"quad-drake loop, attitude derivatives {mode!r}",
                     quad_drake_loop(args.seconds, BacksteppingGains(attitude_derivatives=mode))))
    base = rows[0][1][0] / rows[0][1][1]
    print(f"{'loop':<48} {'wall [s]':>9} {'steps':>7} {'us/step':>9} {'sim/wall':>9} "
          f"{'x baseline/step':>16}")
    for name, (wall, steps) in rows:
        print(f"{name:<48} {wall:>9.3f} {steps:>7d} {1e6 * wall / steps:>9.1f} "
              f"{args.seconds / wall:>9.2f} {wall / steps / base:>16.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
