"""3-D scene, replay HTML and headless-browser check (quad_drake.visualization).

The browser tests need Chromium; see tests/browser_helpers.py for when they
are skipped and when a missing browser fails them (CI).
"""

import html.parser
import math
import re
import stat
import time

import numpy as np
import pytest
from browser_helpers import requires_browser
from pydrake.geometry import FrameId, Meshcat, Role, SceneGraph, SourceId
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from quad_drake.params import QuadrotorParams
from quad_drake.planning.world import Bounds, Box, Tree, World
from quad_drake.plant import QuadrotorPlant
from quad_drake.visualization.browser import (
    ChromiumError,
    ChromiumNotFoundError,
    image_is_rendered,
    screenshot_html,
)
from quad_drake.visualization.replay import (
    COLORS,
    QuadrotorPoseSource,
    add_forest_and_vehicle_geometry,
    add_meshcat_visualizer,
    camera_pose_for_bounds,
    replay_commands,
    scene_extent,
    set_camera_to_bounds,
    write_replay_html,
)

browser = requires_browser

FLIGHT_S = 1.0
HOVER_STATE = np.array([3.0, 3.0, 2.0, 0.0, 0.0, 0.6] + [0.0] * 6)


def small_world() -> World:
    return World(
        bounds=Bounds(min=[-1.0, -1.0, 0.0], max=[9.0, 7.0, 5.0]),
        trees=[
            Tree(x=1.0, y=5.0, radius=0.3, height=6.0),
            Tree(x=5.5, y=1.5, radius=0.4, height=5.5),
            Tree(x=7.0, y=5.5, radius=0.3, height=6.5),
        ],
        boxes=[Box(center=[5.0, 4.5, 0.75], size=[1.0, 2.0, 1.5])],
    )


# ---- independent geometry written out in the test ---------------------------
def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


# ---- one recorded flight shared by the tests --------------------------------
@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    """QuadrotorPlant at hover speed, scene, Meshcat; 1 s recorded to replay.html."""
    out = tmp_path_factory.mktemp("replay")
    world = small_world()
    params = QuadrotorParams()
    builder = DiagramBuilder()
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    plant = builder.AddNamedSystem("plant", QuadrotorPlant(params))
    rotors = builder.AddNamedSystem("rotors", ConstantVectorSource(plant.hover_rotor_speeds()))
    builder.Connect(rotors.get_output_port(), plant.rotor_speeds_input_port)
    pose_source = add_forest_and_vehicle_geometry(
        builder,
        scene_graph,
        world=world,
        params=params,
        state_port=plant.state_output_port,
        start=[0.0, 0.0, 1.0],
        goal=[8.0, 6.0, 4.0],
    )
    meshcat = Meshcat()
    visualizer = add_meshcat_visualizer(builder, scene_graph, meshcat)
    diagram = builder.Build()
    set_camera_to_bounds(meshcat, world)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant.GetMyMutableContextFromRoot(context).SetContinuousState(HOVER_STATE)
    visualizer.StartRecording()
    simulator.AdvanceTo(FLIGHT_S)
    path = write_replay_html(meshcat, visualizer, out / "replay.html")
    final = plant.GetMyContextFromRoot(context).get_continuous_state_vector()
    yield dict(
        out=out,
        path=path,
        world=world,
        params=params,
        meshcat=meshcat,
        scene_graph=scene_graph,
        diagram=diagram,
        context=context,
        pose_source=pose_source,
        final_state=final.CopyToVector(),
    )


def test_flight_hovers_in_view(flight):
    drift = np.linalg.norm(flight["final_state"][:3] - HOVER_STATE[:3])
    assert drift < 1e-6, f"hover at exact hover speed drifted {drift} m in 1 s"


def test_replay_html_written_atomically(flight):
    path = flight["path"]
    assert path.name == "replay.html" and path.is_file()
    assert path.stat().st_size > 1_000_000, (
        f"{path.stat().st_size} bytes: StaticHtml inlines ~2.2 MB of viewer JS"
    )
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    leftovers = [p.name for p in path.parent.iterdir() if p.name.startswith(".")]
    assert leftovers == [], f"temporary files left beside replay.html: {leftovers}"


class _TagCollector(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


# URLs that pydrake 1.51.1's inlined viewer bundle contains but never loads
# when the page opens: an XML namespace, a link text shown when WebXR is
# unavailable, WebXR controller models (fetched only inside a VR session) and
# two references in comments.
_INERT_URLS = {
    "http://www.w3.org/1999/xhtml",
    "https://immersiveweb.dev/",
    "https://cdn.jsdelivr.net/npm/@webxr-input-profiles/assets@1.0/dist/profiles",
    "https://developer.mozilla.org/en-US/docs/Web/Security/Secure_Contexts",
    "https://beej.us/blog/data/javascript-gamepad/",
}


def test_replay_html_is_self_contained(flight):
    text = flight["path"].read_text(encoding="utf-8")
    parser = _TagCollector()
    parser.feed(text)
    for tag, attrs in parser.tags:
        for key in ("src", "href", "data"):
            value = attrs.get(key)
            assert value is None or value.startswith(("data:", "blob:", "#")), (
                f"<{tag} {key}={value!r}> loads an external resource"
            )
        assert tag not in ("link", "iframe", "img"), f"unexpected <{tag} {attrs}>"
    scripts = [attrs for tag, attrs in parser.tags if tag == "script"]
    assert scripts and all("src" not in a for a in scripts), scripts
    # Every fetch of a literal URL is a data: URL (the scene commands and a
    # wasm decoder); the bundle's other fetch(variable) calls serve loaders.
    fetched = [m.group(2) for m in re.finditer(r"fetch\(\s*([\"'`])(.*?)\1", text)]
    assert len(fetched) > 10, "StaticHtml replays its scene through fetch(data:...)"
    for url in fetched:
        assert url.startswith(("data:", "blob:")), f"fetch({url[:80]!r})"
    for url in re.findall(r"url\(([^)]*)\)", text):
        assert url.strip("'\"").startswith(("data:", "blob:")) or "http" not in url, url
    urls = set(re.findall(r"https?://[^\s\"'<>)`]*", text))
    assert urls <= _INERT_URLS, f"new absolute URLs in StaticHtml: {urls - _INERT_URLS}"


def test_replay_html_holds_scene_and_animation(flight):
    commands = replay_commands(flight["path"].read_text(encoding="utf-8"))
    kinds = [re.search(rb"type.(\w+)", c).group(1).decode() for c in commands]
    world = flight["world"]
    # ground + trees + boxes + start + goal (a sphere and two pole pieces), 9 vehicle parts.
    n_geometry = 1 + len(world.trees) + len(world.boxes) + 1 + 3 + 9
    objects = [c for c, k in zip(commands, kinds) if k == "set_object"]
    assert sum(b"/drake/visualizer/" in c for c in objects) == n_geometry, kinds
    assert any(b"/Cameras/default" in c for c in objects), "set_camera_to_bounds camera"
    animations = [c for c in commands if b"set_animation" in c]
    assert len(animations) == 1 and b"/drake/visualizer/quadrotor" in animations[0], (
        "expected one recorded animation of the vehicle frame"
    )


def test_write_replay_html_refuses_an_unrecorded_scene(tmp_path):
    builder = DiagramBuilder()
    scene_graph = builder.AddSystem(SceneGraph())
    states = builder.AddSystem(ConstantVectorSource(HOVER_STATE))
    add_forest_and_vehicle_geometry(
        builder,
        scene_graph,
        world=small_world(),
        params=QuadrotorParams(),
        state_port=states.get_output_port(),
    )
    meshcat = Meshcat()
    visualizer = add_meshcat_visualizer(builder, scene_graph, meshcat)
    Simulator(builder.Build()).AdvanceTo(0.1)
    with pytest.raises(RuntimeError, match="StartRecording"):
        write_replay_html(meshcat, visualizer, tmp_path / "replay.html")
    assert list(tmp_path.iterdir()) == []
    still = write_replay_html(meshcat, visualizer, tmp_path / "still.html", require_animation=False)
    assert still.stat().st_size > 1_000_000


def test_two_meshcats_get_different_ports(flight):
    other = Meshcat()
    assert other.port() != flight["meshcat"].port()


def test_registered_geometry(flight):
    scene_graph, params = flight["scene_graph"], flight["params"]
    inspector = scene_graph.model_inspector()
    source_id = flight["pose_source"].source_id
    frame_id = flight["pose_source"].frame_id
    assert inspector.GetName(source_id) == "quad_drake"
    assert inspector.GetName(frame_id) == "quadrotor"
    parts = {inspector.GetName(g): g for g in inspector.GetGeometries(frame_id)}
    assert sorted(parts) == sorted(
        ["body"] + [f"arm_{i}" for i in range(1, 5)] + [f"rotor_{i}" for i in range(1, 5)]
    )
    l = params.arm_length
    # equations.md §1.1 "+": 1 front (+l, 0), 2 right (0, -l), 3 rear, 4 left.
    for i, xy in {1: (l, 0), 2: (0, -l), 3: (-l, 0), 4: (0, l)}.items():
        p = inspector.GetPoseInFrame(parts[f"rotor_{i}"]).translation()
        np.testing.assert_allclose(p[:2], xy, atol=1e-12, err_msg=f"rotor {i}")
        assert inspector.GetShape(parts[f"rotor_{i}"]).radius() == params.propeller_radius

    def diffuse(g):
        props = inspector.GetIllustrationProperties(g)
        return tuple(props.GetProperty("phong", "diffuse").rgba)

    assert diffuse(parts["rotor_1"]) == pytest.approx(COLORS["rotor_front"])
    assert len({diffuse(parts[f"rotor_{i}"]) for i in (2, 3, 4)}) == 1
    assert diffuse(parts["rotor_1"]) != diffuse(parts["rotor_2"])
    anchored = {
        inspector.GetName(g): g
        for g in inspector.GetGeometries(inspector.world_frame_id(), Role.kIllustration)
    }
    world = flight["world"]
    assert sorted(anchored) == sorted(
        ["ground", "start", "goal", "goal_pole_below", "goal_pole_above"]
        + [f"tree_{i}" for i in range(len(world.trees))]
        + [f"box_{i}" for i in range(len(world.boxes))]
    )
    for i, tree in enumerate(world.trees):
        g = anchored[f"tree_{i}"]
        shape = inspector.GetShape(g)
        assert (shape.radius(), shape.length()) == (tree.radius, tree.height)
        np.testing.assert_allclose(
            inspector.GetPoseInFrame(g).translation(), [tree.x, tree.y, tree.height / 2]
        )
        assert diffuse(g) == pytest.approx(COLORS["trunk"])
    ground = inspector.GetShape(anchored["ground"])
    assert (ground.width(), ground.depth()) == (10.0, 8.0), "ground covers the bounds"


def recorded_translation(html: str, path: str) -> np.ndarray:
    """The translation [m] of the set_transform command for ``path`` in a replay page.

    The command's msgpack holds "matrix" as an array16 (0xdc) of 16 float64
    (0xcb, big-endian), the column-major 4x4 pose: the translation is 12..14.
    """
    import struct

    command = next(
        c
        for c in replay_commands(html)
        if b"set_transform" in c and path.encode() + b"\xa6matrix" in c
    )
    data = command.split(b"matrix\xdc\x00\x10", 1)[1]
    values = [struct.unpack(">d", data[9 * k + 1 : 9 * k + 9])[0] for k in range(16)]
    assert all(data[9 * k] == 0xCB for k in range(16))
    return np.array(values[12:15])


def test_goal_marker_stands_at_the_goal_above_the_trees(flight):
    """A red sphere at the goal and a pole through it from the ground to the tallest trunk."""
    goal, radius = np.array([8.0, 6.0, 4.0]), 0.25  # the fixture's goal, the default radius
    top = 6.5  # the tallest of small_world's trunks (the map top is 5 m)
    inspector = flight["scene_graph"].model_inspector()
    anchored = {
        inspector.GetName(g): g
        for g in inspector.GetGeometries(inspector.world_frame_id(), Role.kIllustration)
    }
    sphere = anchored["goal"]
    assert inspector.GetShape(sphere).radius() == radius
    np.testing.assert_allclose(inspector.GetPoseInFrame(sphere).translation(), goal)
    for name, (z0, z1) in {
        "goal_pole_below": (0.0, goal[2] - radius),
        "goal_pole_above": (goal[2] + radius, top),
    }.items():
        g = anchored[name]
        shape, p = inspector.GetShape(g), inspector.GetPoseInFrame(g).translation()
        np.testing.assert_allclose(p, [goal[0], goal[1], 0.5 * (z0 + z1)], err_msg=name)
        assert shape.length() == pytest.approx(z1 - z0) and 0 < shape.radius() < radius
    assert flight["meshcat"].HasPath("/drake/visualizer/goal")
    html = flight["path"].read_text(encoding="utf-8")
    np.testing.assert_allclose(recorded_translation(html, "/drake/visualizer/goal"), goal)
    np.testing.assert_allclose(
        recorded_translation(html, "/drake/visualizer/goal_pole_above"),
        [goal[0], goal[1], 0.5 * (goal[2] + radius + top)],
    )


def test_pose_source_matches_rz_ry_rx(flight):
    source_id, frame_id = SourceId.get_new_id(), FrameId.get_new_id()
    system = QuadrotorPoseSource(source_id=source_id, frame_id=frame_id)
    assert system.state_input_port.get_name() == "state"
    assert system.geometry_pose_output_port.get_name() == "geometry_pose"
    assert system.HasDirectFeedthrough(0, 0)
    context = system.CreateDefaultContext()
    rng = np.random.default_rng(20160707)
    for _ in range(20):
        state = rng.uniform(-3.0, 3.0, 12)
        state[3:6] = rng.uniform([-1.5, -1.5, -math.pi], [1.5, 1.5, math.pi])
        system.state_input_port.FixValue(context, state)
        X_WB = system.geometry_pose_output_port.Eval(context).value(frame_id)
        R_expected = rz(state[5]) @ ry(state[4]) @ rx(state[3])
        np.testing.assert_allclose(
            X_WB.rotation().matrix(),
            R_expected,
            atol=1e-12,
            err_msg=f"R_WB at roll, pitch, yaw = {state[3:6]}",
        )
        np.testing.assert_allclose(
            X_WB.translation(), state[:3], atol=0, err_msg="p_WB must be the state position"
        )
        # The body +x axis (rotor 1) points along the first column of R.
        np.testing.assert_allclose(
            X_WB.multiply([1.0, 0, 0]) - state[:3], R_expected[:, 0], atol=1e-12
        )


def test_pose_source_in_the_flight_diagram(flight):
    pose_source, diagram = flight["pose_source"], flight["diagram"]
    context = pose_source.GetMyContextFromRoot(flight["context"])
    X_WB = pose_source.geometry_pose_output_port.Eval(context).value(pose_source.frame_id)
    np.testing.assert_allclose(X_WB.translation(), flight["final_state"][:3])
    assert diagram.GetSubsystemByName("quad_drake_pose") is pose_source


def _project(camera, target, point, fov_deg, aspect):
    """Normalized image coordinates (|u|, |v| <= 1 in view) of a look-at camera."""
    forward = (target - camera) / np.linalg.norm(target - camera)
    right = np.cross(forward, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = point - camera
    depth = d @ forward
    t = math.tan(math.radians(fov_deg) / 2)
    return (d @ right) / (depth * t * aspect), (d @ up) / (depth * t), depth


@pytest.mark.parametrize("azimuth, elevation", [(-115, 35), (0, 10), (90, 60), (200, 45)])
def test_camera_frames_every_corner(azimuth, elevation):
    world = small_world()
    world.trees.append(Tree(x=20.0, y=-3.0, radius=0.5, height=12.0))  # taller, outside
    lo, hi = scene_extent(world)
    np.testing.assert_allclose(lo, [-1.0, -3.5, 0.0])
    np.testing.assert_allclose(hi, [20.5, 7.0, 12.0])
    margin, fov, aspect = 1.05, 60.0, 4 / 3
    camera, target, distance = camera_pose_for_bounds(
        world,
        azimuth_deg=azimuth,
        elevation_deg=elevation,
        fov_deg=fov,
        aspect=aspect,
        margin=margin,
    )
    np.testing.assert_allclose(target, (lo + hi) / 2)
    assert distance == pytest.approx(np.linalg.norm(camera - target))
    extremes = []
    for corner in np.array(np.meshgrid(*zip(lo, hi))).reshape(3, -1).T:
        u, v, depth = _project(camera, target, corner, fov, aspect)
        assert depth > 0, f"corner {corner} behind the camera"
        assert max(abs(u), abs(v)) <= 1 / margin + 1e-9, f"corner {corner} out of view"
        extremes.append(max(abs(u), abs(v)))
    assert max(extremes) == pytest.approx(1 / margin), "the fit should be tight"


# ---- browser ------------------------------------------------------------------
@pytest.mark.slow
@browser
def test_screenshot_of_replay_shows_the_forest(flight):
    png = flight["out"] / "replay.png"
    screenshot_html(flight["path"], png)
    rendered, stats = image_is_rendered(png)
    print(f"\nreplay.png: {stats}")
    assert rendered, f"replay.html did not render a forest: {stats}"
    # The vehicle's blue body and the orange front rotor are on screen.
    import matplotlib.image as mpimg
    from matplotlib.colors import rgb_to_hsv

    hsv = rgb_to_hsv(mpimg.imread(png)[..., :3]).reshape(-1, 3)
    blue = ((hsv[:, 0] > 0.55) & (hsv[:, 0] < 0.7) & (hsv[:, 1] > 0.5) & (hsv[:, 2] > 0.3)).sum()
    assert blue >= 20, f"only {blue} vehicle-blue pixels in {png}"


@pytest.mark.slow
@browser
def test_blank_and_empty_pages_are_not_rendered(tmp_path):
    blank = tmp_path / "blank.html"
    blank.write_text("<!DOCTYPE html><html><body></body></html>\n")
    screenshot_html(blank, tmp_path / "blank.png", virtual_time_budget_ms=1000)
    rendered, stats = image_is_rendered(tmp_path / "blank.png")
    print(f"\nblank page: {stats}")
    assert not rendered, f"a blank page was judged rendered: {stats}"
    # A Meshcat page with WebGL working but no forest in it (gradient
    # background and grid: many colours, none brown) must fail too.
    empty = tmp_path / "empty.html"
    empty.write_text(Meshcat().StaticHtml(), encoding="utf-8")
    screenshot_html(empty, tmp_path / "empty.png")
    rendered, stats = image_is_rendered(tmp_path / "empty.png")
    print(f"empty Meshcat scene: {stats}")
    assert not rendered, f"an empty Meshcat scene was judged rendered: {stats}"


def test_missing_chromium_is_an_error(tmp_path, monkeypatch):
    page = tmp_path / "page.html"
    page.write_text("<html></html>")
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("QUAD_DRAKE_CHROMIUM", raising=False)
    with pytest.raises(ChromiumNotFoundError, match="apt-get install -y chromium"):
        screenshot_html(page, tmp_path / "page.png")


def test_hanging_chromium_is_killed_and_reported(tmp_path):
    page = tmp_path / "page.html"
    page.write_text("<html></html>")
    pid_file = tmp_path / "child.pid"
    fake = tmp_path / "fake-chromium"
    # A "browser" that never exits, with a child process like Chromium's helpers.
    fake.write_text(f"#!/bin/sh\nsleep 600 &\necho $! > {pid_file}\nwait\n")
    fake.chmod(0o755)
    # The retry after a timeout gets twice the time (a loaded machine), then it gives up.
    with pytest.raises(ChromiumError, match=r"(?s)timed out after 0.5 s.*timed out after 1 s"):
        screenshot_html(page, tmp_path / "page.png", timeout_s=0.5, retries=1, chromium=str(fake))
    # The helper was killed with the process group: it ends (or is a zombie waiting for its
    # new parent to reap it) long before its sleep would; the deadline is a hang guard.
    child = int(pid_file.read_text())
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            state = open(f"/proc/{child}/stat").read().rsplit(")", 1)[1].split()[0]
        except FileNotFoundError:
            break
        if state in ("Z", "X"):
            break
        time.sleep(0.05)
    else:
        pytest.fail(f"helper process {child} of the hung browser still runs")


def test_chromium_that_hangs_after_the_screenshot_is_accepted(tmp_path):
    import matplotlib.image as mpimg

    page = tmp_path / "page.html"
    page.write_text("<html></html>")
    source_png = tmp_path / "source.png"
    mpimg.imsave(source_png, np.random.default_rng(1).uniform(size=(8, 8, 3)))
    fake = tmp_path / "fake-chromium"
    # Writes the screenshot, says so like Chromium does, then never exits.
    fake.write_text(
        '#!/bin/sh\nfor a in "$@"; do case $a in --screenshot=*) out=${a#--screenshot=};; '
        f'esac; done\ncp {source_png} "$out"\n'
        'echo "123 bytes written to file $out"\nsleep 600\n'
    )
    fake.chmod(0o755)
    # No retry and a deadline far beyond its sleep's start: a helper that waited for the
    # exit (or the deadline) would raise ChromiumError instead of returning the screenshot.
    png = screenshot_html(page, tmp_path / "shot.png", timeout_s=300, retries=0, chromium=str(fake))
    assert png.read_bytes() == source_png.read_bytes()
