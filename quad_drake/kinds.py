"""The names each selectable block accepts: one definition for the scenario and the CLI.

Pure constants with no imports, so that building the command line (``--help``,
``--version``) does not load Drake or NumPy.
"""

#: Scenario.planner.kind: grid Dijkstra with condensing, Drake's graph of convex sets, or
#: the receding-horizon planner on the map a range sensor builds in flight.
PLANNER_KINDS = ("grid", "gcs", "online")
#: Scenario.trajectory.kind: rest-to-rest quintics, or minimum snap through the waypoints.
TRAJECTORY_KINDS = ("quintic", "min_snap")
#: Scenario.forest.kind: the scenario's own obstacles, or a seeded random forest in its map.
FOREST_KINDS = ("scenario", "random")
#: Scenario.controller_kind: the paper's integral backstepping, or a peer.
CONTROLLER_KINDS = ("backstepping", "lqr", "geometric")
#: Scenario.plant_model: full Newton-Euler equations in Euler angles, the paper's
#: small-angle model, or the Newton-Euler body in quaternion coordinates (no singularity).
PLANT_MODELS = ("newton_euler", "paper", "quaternion")
#: Scenario.backend: the modular systems of Fig. 1, plant and controller fused in one
#: compiled system, or batched (many missions integrated together; one mission alone
#: flies the fused system).
BACKENDS = ("modular", "fused", "batched")
#: Scenario.output.recording: every integrator step, or Drake's periodic loggers.
RECORDINGS = ("steps", "periodic")
