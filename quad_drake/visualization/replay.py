"""3-D scene of the forest and the quadrotor for Meshcat, and its HTML replay.

The forest (trunks, boxes, ground, start and goal markers) is anchored geometry on
a SceneGraph; the vehicle is one SceneGraph frame drawn from primitives (no
mesh files: Drake's own quadrotor geometry fetches its mesh from the
drake_models package over the internet and fails offline) and moved by
:class:`QuadrotorPoseSource` from the plant's 12-state.

Recording order for a replay file (see :func:`write_replay_html`)::

    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    add_forest_and_vehicle_geometry(builder, scene_graph, world=world,
                                    params=params, state_port=plant.state_output_port)
    meshcat = Meshcat()                   # local server on port 7000 or the next free
    visualizer = add_meshcat_visualizer(builder, scene_graph, meshcat)
    diagram = builder.Build()
    set_camera_to_bounds(meshcat, world)   # camera, grid, lights
    simulator = Simulator(diagram)
    visualizer.StartRecording()           # before the first publish
    simulator.AdvanceTo(t_final)
    write_replay_html(meshcat, visualizer, "replay.html")  # stops + publishes

World interface (duck-typed, from ``quad_drake.planning.world``): ``world.bounds``
with ``min``/``max`` [m, 3 each]; ``world.trees`` of ``(x, y, radius, height)``
[m], vertical trunks from z = 0 to ``height``; ``world.boxes`` of
``(center, size)`` [m], axis-aligned, ``size`` the full edge lengths.
"""

from __future__ import annotations

import base64
import math
import os
import re
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Box,
    Cylinder,
    FramePoseVector,
    GeometryFrame,
    GeometryInstance,
    IllustrationProperties,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder, LeafSystem, OutputPort

from quad_drake.atomic import write_text_atomic
from quad_drake.params import QuadrotorParams

__all__ = [
    "QuadrotorPoseSource",
    "vehicle_pose",
    "add_forest_and_vehicle_geometry",
    "add_meshcat_visualizer",
    "scene_extent",
    "camera_pose_for_bounds",
    "set_camera_to_bounds",
    "goal_marker",
    "write_replay_html",
    "replay_commands",
    "COLORS",
    "DEFAULT_PUBLISH_PERIOD",
]

#: Publish (and recording) period of the replay visualizer [s]: 30 frames/s.
DEFAULT_PUBLISH_PERIOD = 1.0 / 30.0

#: Illustration colours (r, g, b, a in [0, 1]). ``trunk`` is also what
#: ``browser.image_is_rendered`` looks for in a screenshot.
COLORS = {
    "trunk": (0.45, 0.28, 0.12, 1.0),  # brown
    "box": (0.55, 0.55, 0.58, 1.0),  # grey
    "ground": (0.45, 0.55, 0.38, 1.0),  # green-grey
    "start": (0.10, 0.75, 0.20, 1.0),  # green
    "goal": (0.85, 0.12, 0.10, 0.55),  # red, translucent: the vehicle hovers inside it
    "goal_pole": (0.85, 0.12, 0.10, 1.0),  # red
    "body": (0.15, 0.35, 0.80, 1.0),  # blue
    "arm": (0.20, 0.20, 0.22, 1.0),  # dark grey
    "rotor_front": (1.00, 0.45, 0.00, 0.9),  # orange: rotor 1 (OS4: the front one, +x_B)
    "rotor": (0.80, 0.82, 0.88, 0.9),  # light grey: rotors 2-4
}


def _illustration(color) -> IllustrationProperties:
    props = IllustrationProperties()
    props.AddProperty("phong", "diffuse", Rgba(*color))
    return props


def vehicle_pose(state) -> RigidTransform:
    """X_WB of the vehicle body from the 12-state (position [m], ZYX Euler [rad]).

    R_WB = Rz(yaw) Ry(pitch) Rx(roll) (equations.md §1.2), which is exactly
    ``RollPitchYaw(roll, pitch, yaw)``.
    """
    x, y, z, roll, pitch, yaw = (float(v) for v in np.asarray(state)[:6])
    return RigidTransform(RollPitchYaw(roll, pitch, yaw), [x, y, z])


class QuadrotorPoseSource(LeafSystem):
    """Turns the plant's 12-state into the vehicle frame's SceneGraph pose.

    .. pydrake_system::

        name: QuadrotorPoseSource
        input_ports:
        - state
        output_ports:
        - geometry_pose

    - state (12): [x, y, z, roll, pitch, yaw, xdot, ydot, zdot, rolldot,
      pitchdot, yawdot] (m, rad, ...; world frame z up, ZYX Euler angles).
      Only the first six entries are used.
    - geometry_pose: a FramePoseVector with X_WB (see :func:`vehicle_pose`)
      for ``frame_id``; connect it to ``scene_graph.get_source_pose_port(
      source_id)``. It depends on the ``state`` input only (direct
      feedthrough).

    A plain float LeafSystem: it is for visualization only and is not meant
    to sit inside a diagram that gets scalar-converted (``Linearize``).
    """

    def __init__(self, *, source_id, frame_id):
        """source_id, frame_id: the SceneGraph source and vehicle frame it poses."""
        LeafSystem.__init__(self)
        self.source_id = source_id
        self.frame_id = frame_id
        self.state_input_port = self.DeclareVectorInputPort("state", 12)
        self.geometry_pose_output_port = self.DeclareAbstractOutputPort(
            "geometry_pose",
            lambda: AbstractValue.Make(FramePoseVector()),
            self._calc_geometry_pose,
            prerequisites_of_calc={self.state_input_port.ticket()},
        )

    def _calc_geometry_pose(self, context, output):
        state = self.state_input_port.Eval(context)
        poses = output.get_mutable_value()
        poses.clear()
        poses.set_value(self.frame_id, vehicle_pose(state))


def _register_vehicle(
    scene_graph: SceneGraph, source_id, params: QuadrotorParams, frame_name: str, scale: float
):
    """The vehicle frame with a body box, four arms and four rotor discs."""
    frame_id = scene_graph.RegisterFrame(source_id, GeometryFrame(frame_name))
    l = scale * params.arm_length
    rp = scale * params.propeller_radius

    def add(name, shape, p_BG, color):
        instance = GeometryInstance(RigidTransform(p=p_BG), shape, name)
        instance.set_illustration_properties(_illustration(color))
        scene_graph.RegisterGeometry(source_id, frame_id, instance)

    add("body", Box(0.4 * l, 0.4 * l, 0.2 * l), [0.0, 0.0, 0.0], COLORS["body"])
    arm_width, arm_height = 0.08 * l, 0.06 * l
    disc_thickness = 0.04 * l  # m; thin, but thick enough to render edge-on
    # Each arm points from the centre to its rotor, at rotor_angles[i] from +x_B.
    for i, angle in enumerate(params.rotor_angles, start=1):
        dx, dy = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        instance = GeometryInstance(
            RigidTransform(
                RollPitchYaw(0.0, 0.0, math.radians(angle)), [0.5 * l * dx, 0.5 * l * dy, 0.0]
            ),
            Box(l, arm_width, arm_height),
            f"arm_{i}",
        )
        instance.set_illustration_properties(_illustration(COLORS["arm"]))
        scene_graph.RegisterGeometry(source_id, frame_id, instance)
        if rp > 0:
            color = COLORS["rotor_front"] if i == 1 else COLORS["rotor"]
            add(
                f"rotor_{i}",
                Cylinder(rp, disc_thickness),
                [l * dx, l * dy, 0.5 * arm_height + 0.5 * disc_thickness],
                color,
            )
    return frame_id


def _register_forest(
    scene_graph: SceneGraph,
    source_id,
    world,
    *,
    start,
    goal,
    marker_radius: float,
    ground_thickness: float,
):
    def add(name, shape, p_WG, color):
        instance = GeometryInstance(RigidTransform(p=p_WG), shape, name)
        instance.set_illustration_properties(_illustration(color))
        scene_graph.RegisterAnchoredGeometry(source_id, instance)

    lo = np.asarray(world.bounds.min, dtype=float)
    hi = np.asarray(world.bounds.max, dtype=float)
    if lo.shape != (3,) or hi.shape != (3,) or not np.all(hi > lo):
        raise ValueError(
            f"world.bounds min={lo.tolist()} max={hi.tolist()}: "
            "need three coordinates each with max > min [m]"
        )
    # Ground: a thin slab under the bounds' footprint, its top face at z = 0
    # where the trunks stand.
    add(
        "ground",
        Box(hi[0] - lo[0], hi[1] - lo[1], ground_thickness),
        [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), -0.5 * ground_thickness],
        COLORS["ground"],
    )
    for i, tree in enumerate(world.trees):
        add(
            f"tree_{i}",
            Cylinder(float(tree.radius), float(tree.height)),
            [float(tree.x), float(tree.y), 0.5 * float(tree.height)],
            COLORS["trunk"],
        )
    for i, box in enumerate(world.boxes):
        add(
            f"box_{i}",
            Box(*(float(s) for s in box.size)),
            [float(c) for c in box.center],
            COLORS["box"],
        )
    if start is not None:
        add("start", Sphere(marker_radius), [float(c) for c in start], COLORS["start"])
    if goal is not None:
        for name, shape, p_WG, color in goal_marker(
            goal, marker_radius, float(scene_extent(world)[1][2])
        ):
            add(name, shape, p_WG, color)


def goal_marker(goal, radius: float, top: float) -> list[tuple]:
    """The goal's marker: a sphere of ``radius`` [m] at ``goal`` and a thin pole through
    it, from the ground (z = 0) to ``top`` [m] (the tallest trunk or the map top), so
    that the goal's place shows above the trunks in front of it. The pole stops at the
    sphere, which the vehicle hovers in. Returns (name, shape, position, colour) each.
    """
    g = np.asarray(goal, dtype=float)
    pole = 0.15 * radius
    parts = [("goal", Sphere(radius), g.tolist(), COLORS["goal"])]
    for name, z0, z1 in (
        ("goal_pole_below", 0.0, g[2] - radius),
        ("goal_pole_above", g[2] + radius, max(top, g[2] + 4 * radius)),
    ):
        if z1 > z0:
            parts.append(
                (name, Cylinder(pole, z1 - z0), [g[0], g[1], 0.5 * (z0 + z1)], COLORS["goal_pole"])
            )
    return parts


def add_forest_and_vehicle_geometry(
    builder: DiagramBuilder,
    scene_graph: SceneGraph,
    *,
    world,
    params: QuadrotorParams,
    state_port: OutputPort,
    start=None,
    goal=None,
    marker_radius: float = 0.25,
    vehicle_scale: float = 1.0,
    source_name: str = "quad_drake",
) -> QuadrotorPoseSource:
    """Registers the forest and the vehicle on ``scene_graph`` and wires the pose.

    Args:
        builder: the DiagramBuilder that already holds ``scene_graph`` and the
            system owning ``state_port``.
        scene_graph: receives a new source named ``source_name`` (must be
            unique on this SceneGraph) with anchored geometry for the ground
            (a slab with its top at z = 0 over the x-y footprint of
            ``world.bounds``), tree trunks (brown cylinders) and boxes (grey),
            and a frame "quadrotor" with the vehicle drawn to ``params``
            (body box, four arms of ``arm_length``, four rotor discs of
            ``propeller_radius`` at ``rotor_angles``; rotor 1 is orange).
        world: the forest (see the module docstring for the fields used).
        params: vehicle dimensions [m].
        state_port: an output port carrying the 12-state (e.g.
            ``plant.state_output_port``).
        start, goal: optional 3-D points [m]: a green sphere at the start,
            the goal's marker (:func:`goal_marker`, red) at the goal.
        marker_radius: radius of the start and goal spheres [m].
        vehicle_scale: draws the vehicle this many times larger than
            ``params`` (illustration only; 1 is true size, about 0.76 m
            across, which is ~15 px in a whole-forest view of 1024 px).
        source_name: SceneGraph source name; the pose system is named
            ``f"{source_name}_pose"`` in the diagram.

    Returns:
        The QuadrotorPoseSource added to ``builder`` (its ``source_id`` and
        ``frame_id`` identify the vehicle in SceneGraph).
    """
    if not vehicle_scale > 0:
        raise ValueError(f"vehicle_scale = {vehicle_scale!r}: must be > 0")
    source_id = scene_graph.RegisterSource(source_name)
    _register_forest(
        scene_graph,
        source_id,
        world,
        start=start,
        goal=goal,
        marker_radius=marker_radius,
        ground_thickness=0.05,
    )
    frame_id = _register_vehicle(scene_graph, source_id, params, "quadrotor", vehicle_scale)
    pose_source = builder.AddNamedSystem(
        f"{source_name}_pose", QuadrotorPoseSource(source_id=source_id, frame_id=frame_id)
    )
    builder.Connect(state_port, pose_source.state_input_port)
    builder.Connect(
        pose_source.geometry_pose_output_port, scene_graph.get_source_pose_port(source_id)
    )
    return pose_source


def add_meshcat_visualizer(
    builder: DiagramBuilder,
    scene_graph: SceneGraph,
    meshcat: Meshcat,
    *,
    publish_period: float = DEFAULT_PUBLISH_PERIOD,
    prefix: str = "visualizer",
) -> MeshcatVisualizer:
    """``MeshcatVisualizer.AddToBuilder`` with a recording-friendly period.

    Args:
        publish_period: seconds between publishes; recordings started with
            ``visualizer.StartRecording()`` store one frame per publish
            (1/30 s by default: about 3.5 kB of HTML per recorded second
            for the one moving vehicle frame, on top of the ~2.3 MB page).
        prefix: Meshcat path prefix of the scene.
    Returns the visualizer (call StartRecording on it before simulating).
    """
    if not publish_period > 0:
        raise ValueError(f"publish_period = {publish_period!r} s: must be > 0")
    visualizer_params = MeshcatVisualizerParams(publish_period=publish_period, prefix=prefix)
    return MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, visualizer_params)


def scene_extent(bounds_or_world) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) [m] of the box to keep in view.

    A Bounds (``min``/``max``) is used as is; a World (has ``bounds``) gives
    its bounds grown to contain every trunk (radius, z from 0 to height) and
    box, since trunks may be taller than the map.
    """
    world = bounds_or_world if hasattr(bounds_or_world, "bounds") else None
    bounds = world.bounds if world is not None else bounds_or_world
    lo = np.asarray(bounds.min, dtype=float).copy()
    hi = np.asarray(bounds.max, dtype=float).copy()
    if world is not None:
        for tree in world.trees:
            r = float(tree.radius)
            lo = np.minimum(lo, [float(tree.x) - r, float(tree.y) - r, 0.0])
            hi = np.maximum(hi, [float(tree.x) + r, float(tree.y) + r, float(tree.height)])
        for box in world.boxes:
            c = np.asarray(box.center, dtype=float)
            half = 0.5 * np.asarray(box.size, dtype=float)
            lo, hi = np.minimum(lo, c - half), np.maximum(hi, c + half)
    return lo, hi


def camera_pose_for_bounds(
    bounds,
    *,
    azimuth_deg: float = -115.0,
    elevation_deg: float = 35.0,
    fov_deg: float = 60.0,
    aspect: float = 1024 / 768,
    margin: float = 1.05,
):
    """Camera position and target [m, world] that fit an axis-aligned box in view.

    ``bounds``: a Bounds or a World (see :func:`scene_extent`). The camera
    looks at the centre of the box from the direction (cos(el) cos(az),
    cos(el) sin(az), sin(el)) -- the default looks from the low-x, low-y
    side (mostly -y), behind a flight towards +x, +y -- and stands at the smallest distance at
    which all eight corners of the box are inside a perspective frustum of
    vertical field of view ``fov_deg`` and width/height ``aspect``, shrunk
    by ``margin`` (> 1 leaves a border).

    Returns (camera_in_world, target_in_world, distance) as (3,), (3,), float.
    """
    if not abs(elevation_deg) < 90.0:
        raise ValueError(f"elevation_deg = {elevation_deg!r}: must be in (-90, 90)")
    if not (0.0 < fov_deg < 180.0 and aspect > 0 and margin > 0):
        raise ValueError(
            f"fov_deg = {fov_deg!r}, aspect = {aspect!r}, margin = "
            f"{margin!r}: need 0 < fov_deg < 180, aspect > 0, margin > 0"
        )
    lo, hi = scene_extent(bounds)
    target = 0.5 * (lo + hi)
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    u = np.array(
        [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]
    )  # target -> camera
    forward = -u
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tan_v = math.tan(math.radians(fov_deg) / 2) / margin
    tan_h = tan_v * aspect
    distance = 0.0
    for corner in np.array(np.meshgrid(*zip(lo, hi))).reshape(3, -1).T:
        p = corner - target
        # A camera at distance d sees the corner at depth d + p.forward and
        # lateral offsets p.right, p.up (both independent of d).
        depth_offset = p @ forward
        distance = max(
            distance, abs(p @ right) / tan_h - depth_offset, abs(p @ up) / tan_v - depth_offset
        )
    return target + distance * u, target, float(distance)


def set_camera_to_bounds(
    meshcat: Meshcat,
    bounds,
    *,
    azimuth_deg: float = -115.0,
    elevation_deg: float = 35.0,
    fov_deg: float = 60.0,
    aspect: float = 1024 / 768,
    margin: float = 1.05,
    hide_grid: bool = True,
    even_lighting: bool = True,
):
    """Camera, grid and lights of the Meshcat scene for a whole-forest view.

    ``bounds``: a Bounds, or better the World, so that trunks taller than
    the map stay in view (see :func:`scene_extent`).

    Sets a perspective camera (``fov_deg`` vertical, near 0.05 m, far plane
    well beyond the scene) and ``Meshcat.SetCameraPose`` from
    :func:`camera_pose_for_bounds` (same arguments). These settings are part
    of the scene that ``Meshcat.StaticHtml()`` saves, so a replay file opens
    on this view (a browser window of another shape than ``aspect`` may crop
    the sides). Call it after ``builder.Build()`` or before: the
    MeshcatVisualizer deletes only its own prefix on initialization.

    ``hide_grid`` hides Meshcat's 20 m grid (it z-fights with the ground slab
    at z = 0). ``even_lighting`` replaces Meshcat's point and spot lights,
    which are tuned for a 1 m scene and leave a 30 m forest dark with one
    hot spot, by a brighter ambient and directional light.
    Returns (camera_in_world, target_in_world) [m].
    """
    camera, target, distance = camera_pose_for_bounds(
        bounds,
        azimuth_deg=azimuth_deg,
        elevation_deg=elevation_deg,
        fov_deg=fov_deg,
        aspect=aspect,
        margin=margin,
    )
    lo, hi = scene_extent(bounds)
    diagonal = float(np.linalg.norm(hi - lo))
    meshcat.SetCamera(
        Meshcat.PerspectiveCamera(
            fov=fov_deg, aspect=aspect, near=0.05, far=2.0 * (distance + diagonal)
        )
    )
    meshcat.SetCameraPose(camera, target)
    if hide_grid:
        meshcat.SetProperty("/Grid", "visible", False)
    if even_lighting:
        for light in ("SpotLight", "PointLightNegativeX", "PointLightPositiveX"):
            meshcat.SetProperty(f"/Lights/{light}", "visible", False)
        meshcat.SetProperty("/Lights/AmbientLight/<object>", "intensity", 1.0)
        meshcat.SetProperty("/Lights/FillLight/<object>", "intensity", 2.5)
    return camera, target


def replay_commands(html: str) -> list[bytes]:
    """The Meshcat commands (msgpack bytes) embedded in a StaticHtml() page.

    StaticHtml() replays the scene by ``fetch("data:...;base64,...")`` calls,
    one per command (set_object, set_transform, set_property, set_animation).
    """
    return [
        base64.b64decode(url.split(",", 1)[1])
        for url in re.findall(r'fetch\("(data:[^"]*)"\)', html)
    ]


def _has_recorded_animation(html: str) -> bool:
    # An empty recording still publishes set_animation, with an empty
    # "animations" array: msgpack fixarray of length 0 is the byte 0x90.
    return any(b"set_animation" in c and b"animations\x90" not in c for c in replay_commands(html))


#: Colour of the flown-path trail in the replay (magenta: unlike anything in the forest).
TRAIL_RGBA = (0.85, 0.10, 0.65, 1.0)


#: Colours of the online planner's map cells and trajectories in the replay.
MAP_RGBA, PLAN_RGBA = (0.85, 0.35, 0.1, 1.0), (0.2, 0.4, 0.9, 0.6)


def draw_online_plan(meshcat: Meshcat, flight) -> None:
    """Adds an online flight's map and plans to the scene: the occupied cells of the map it
    built (what the lidar hit) as points at "/online/map", and every trajectory the planner
    handed over as a line under "/online/trajectories"."""
    from pydrake.perception import BaseField, Fields, PointCloud

    points = np.asarray(flight.occupied_points, float).reshape(-1, 3)
    if len(points):
        cloud = PointCloud(len(points), Fields(BaseField.kXYZs))
        cloud.mutable_xyzs()[:] = points.T
        meshcat.SetObject("/online/map", cloud, point_size=0.05, rgba=Rgba(*MAP_RGBA))
    for k, samples in enumerate(flight.trajectory_samples()):
        meshcat.SetLine(
            f"/online/trajectories/{k}", np.asfortranarray(samples.T), 1.0, Rgba(*PLAN_RGBA)
        )


def write_replay_html(
    meshcat: Meshcat,
    visualizer: MeshcatVisualizer,
    path: str | os.PathLike,
    *,
    require_animation: bool = True,
    trail=None,
) -> Path:
    """Stops and publishes ``visualizer``'s recording, then saves a replay file.

    Order: ``visualizer.StartRecording()`` before ``simulator.AdvanceTo(...)``
    (before the simulator initializes, so that the first frame is recorded);
    then this function calls ``visualizer.StopRecording()`` and
    ``visualizer.PublishRecording()`` (the animation is part of the scene only
    after PublishRecording; calling them yourself first does no harm) and
    writes ``meshcat.StaticHtml()``: one self-contained HTML file (the
    viewer's JavaScript, ~2.2 MB, is inlined) that replays the flight in a
    browser without the Meshcat server. It plays once on opening and stays
    on the last frame.

    The file is written atomically: a temporary file in the same directory,
    then ``os.replace``; mode 0644.

    trail: optional (3, N) positions [m] drawn as a line at "/flown_path"
    (TRAIL_RGBA): the whole flown path stays visible while the vehicle moves.

    Raises RuntimeError (and writes nothing) when ``require_animation`` and
    the page holds no recorded frames, i.e. StartRecording() was not called.
    Returns the path written.
    """
    path = Path(path)
    if trail is not None:
        meshcat.SetLine(
            "/flown_path", np.asfortranarray(np.asarray(trail, float)), 3.0, Rgba(*TRAIL_RGBA)
        )
    visualizer.StopRecording()
    visualizer.PublishRecording()
    html = meshcat.StaticHtml()
    if require_animation and not _has_recorded_animation(html):
        raise RuntimeError(
            f"write_replay_html({path}): the Meshcat scene has no recorded "
            "animation; call visualizer.StartRecording() before simulating "
            "(or pass require_animation=False for a still scene)"
        )
    write_text_atomic(path, html)
    return path
