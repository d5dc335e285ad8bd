"""Every figure of one flight (Figs. 3-6, tracking error, rotor speeds), by output name.

Built from a ``quad_drake.mission.FlightResult``; ``FILES`` names the PNG
each is saved as. A GCS plan has no grid path: its sampled trajectory stands
for it in Fig. 3, whose top view also shows the plan's convex regions.
"""

import numpy as np
from matplotlib.figure import Figure

from quad_drake.visualization import figures
from quad_drake.visualization.path_figures import path_figures

__all__ = ["FILES", "flight_phases", "flight_figures"]

#: Figure name -> file name in the output folder.
FILES = {
    "fig3_top": "fig3_paths_top.png",
    "fig3_3d": "fig3_paths_3d.png",
    "fig4_top": "fig4_flight_top.png",
    "fig4_3d": "fig4_flight_3d.png",
    "fig5": "fig5_position.png",
    "fig6": "fig6_attitude.png",
    "tracking_error": "tracking_error.png",
    "rotor_speeds": "rotor_speeds.png",
}


def flight_phases(result) -> figures.Phases:
    """The waypoint times (the trajectory's inner breaks) and the arrival (its end) [s]."""
    breaks = result.trajectory.breaks
    return figures.Phases(
        waypoint_times=tuple(float(t) for t in breaks[1:-1]), arrival=float(breaks[-1])
    )


def flight_figures(result) -> dict[str, Figure]:
    """The figures of ``result`` (a FlightResult), keyed as ``FILES``."""
    logs, scenario, plan = result.logs, result.scenario, result.plan
    inflation = scenario.vehicle.vehicle_radius + scenario.planner.safety_margin
    ends = dict(start=scenario.start, goal=scenario.goal, inflation=inflation)
    if scenario.planner.kind == "online":
        # The map built in flight and every trajectory handed over, on the true forest.
        samples = plan.trajectory_samples()
        fig3 = path_figures(
            scenario.world,
            raw_path=plan.position.vector_values(np.linspace(0.0, plan.total_duration, 400)).T,
            raw_label="flown reference",
            title="Fig. 3 online plans on the map built in flight",
            **ends,
        )
        ax = fig3[0].axes[0]
        points = plan.occupied_points
        if points is not None and len(points):
            ax.scatter(
                points[:, 0],
                points[:, 1],
                s=1,
                color="tab:orange",
                alpha=0.5,
                label="occupied map cells",
            )
        for k, s in enumerate(samples):
            ax.plot(
                s[:, 0],
                s[:, 1],
                color="tab:blue",
                lw=0.5,
                alpha=0.4,
                label="handed-over trajectories" if k == 0 else None,
            )
        fig3[0].legends.clear()
        fig3[0].legend(
            *ax.get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=8
        )
        planned = None
    elif scenario.planner.kind == "gcs":
        fig3 = path_figures(
            scenario.world,
            raw_path=plan.sampled_path(),
            raw_label="GCS trajectory",
            regions=plan.regions,
            title="Fig. 3 GCS trajectory and regions",
            **ends,
        )
        planned = None
    else:
        fig3 = path_figures(
            scenario.world,
            raw_path=plan.raw_path,
            waypoints=plan.waypoints,
            inflation=inflation,
            title="Fig. 3 Dijkstra and condensed paths",
        )
        planned = plan.waypoints
    fig4 = path_figures(
        scenario.world,
        waypoints=planned,
        flown_path=logs.state[:3].T,
        title="Fig. 4 flight among the trees",
        **ends,
    )
    phases = flight_phases(result)
    flown = scenario.simulated_vehicle
    return {
        "fig3_top": fig3[0],
        "fig3_3d": fig3[1],
        "fig4_top": fig4[0],
        "fig4_3d": fig4[1],
        "fig5": figures.position_figure(logs.time, logs.state, logs.reference, phases),
        "fig6": figures.attitude_figure(logs.time, logs.state, logs.attitude_reference, phases),
        "tracking_error": figures.tracking_error_figure(
            logs.time, logs.state, logs.reference, phases
        ),
        "rotor_speeds": figures.rotor_speed_figure(
            logs.time,
            logs.rotor_speeds,
            (flown.min_rotor_speed, flown.max_rotor_speed),
            flown.hover_rotor_speed(),
            phases,
        ),
    }
