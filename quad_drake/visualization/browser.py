"""Headless-Chromium screenshots of replay files and a pixel check that they rendered.

The command line renders a Meshcat ``StaticHtml()`` file without a GPU:
software WebGL through SwiftShader, and no network, sync or first-run
activity that could stall or change the page; each run gets
a fresh ``--user-data-dir`` and its whole process group is killed when it
outlives ``timeout_s``. Headless Chromium with ``--virtual-time-budget``
sometimes hangs instead of exiting (here 3 runs in 20 on a 2.3 MB replay
page; html2image's bug tracker, #97, reports 1 in 10): a run that has written a
complete PNG is stopped and accepted, and a run that hangs before that is
killed and retried ``retries`` times before giving up.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

__all__ = [
    "ChromiumError",
    "ChromiumNotFoundError",
    "find_chromium",
    "screenshot_html",
    "image_is_rendered",
    "CHROMIUM_NAMES",
]

#: Executable names tried by find_chromium(), in order.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

#: Environment variable naming the browser executable explicitly.
CHROMIUM_ENV = "QUAD_DRAKE_CHROMIUM"


class ChromiumError(RuntimeError):
    """Headless Chromium failed, timed out or wrote no screenshot."""


class ChromiumNotFoundError(ChromiumError, FileNotFoundError):
    """No Chromium executable was found."""


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome executable, or None when there is none.

    ``$QUAD_DRAKE_CHROMIUM`` wins when set (it must then exist); otherwise the
    first of CHROMIUM_NAMES on ``$PATH``.
    """
    explicit = os.environ.get(CHROMIUM_ENV)
    if explicit:
        found = shutil.which(explicit)
        if found is None:
            raise ChromiumNotFoundError(f"${CHROMIUM_ENV} = {explicit!r} is not an executable")
        return found
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found is not None:
            return found
    return None


def _chromium_command(
    chromium: str,
    url: str,
    png: Path,
    user_data_dir: str,
    width: int,
    height: int,
    virtual_time_budget_ms: int,
):
    # SwiftShader flags give WebGL without a GPU; the others keep Chromium off the
    # network and out of first-run and update work, which would stall the screenshot.
    return [
        chromium,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={user_data_dir}",
        f"--window-size={width},{height}",
        f"--virtual-time-budget={virtual_time_budget_ms}",
        f"--screenshot={png}",
        url,
    ]


_PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"  # the IEND chunk closes every PNG


def _png_complete(png: Path) -> bool:
    try:
        with open(png, "rb") as f:
            f.seek(0, os.SEEK_END)
            if f.tell() < 64:
                return False
            f.seek(-len(_PNG_END), os.SEEK_END)
            return f.read() == _PNG_END
    except OSError:
        return False


def _run_once(command, png: Path, timeout_s: float, exit_grace_s: float = 3.0):
    """Runs Chromium once; returns (status, output tail).

    status is "ok" (exited 0, or wrote a complete PNG and then hung on exit,
    a known headless-Chromium habit), "timeout", or "exit <code>".
    """
    # A new session makes Chromium's helper processes one process group that
    # can be killed together, and only them.
    proc = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
    )
    lines: list[str] = []
    written = threading.Event()

    def read():
        for raw in proc.stdout:
            line = raw.decode("utf-8", "replace")
            lines.append(line)
            if "bytes written to file" in line:
                written.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    deadline = time.monotonic() + timeout_s
    status = None
    try:
        while status is None:
            now = time.monotonic()
            try:
                returncode = proc.wait(timeout=min(0.2, max(deadline - now, 0.01)))
                status = "ok" if returncode == 0 else f"exit {returncode}"
            except subprocess.TimeoutExpired:
                if written.is_set() and _png_complete(png):
                    # Give it a moment to exit by itself, then stop it.
                    try:
                        proc.wait(timeout=exit_grace_s)
                    except subprocess.TimeoutExpired:
                        pass
                    status = "ok"
                elif time.monotonic() >= deadline:
                    status = "timeout"
    finally:
        # Helpers (GPU, renderer, crashpad) may outlive the main process.
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        proc.wait()
        reader.join(timeout=5)
        if proc.stdout is not None:  # always: stdout=PIPE
            proc.stdout.close()
    return status, "".join(lines)[-2000:]


def screenshot_html(
    html_path: str | os.PathLike,
    png_path: str | os.PathLike,
    *,
    width: int = 1024,
    height: int = 768,
    timeout_s: float = 300.0,
    virtual_time_budget_ms: int = 8000,
    retries: int = 2,
    chromium: str | None = None,
) -> Path:
    """Renders ``html_path`` in headless Chromium and saves a PNG screenshot.

    Args:
        html_path: the page (e.g. a replay.html); opened as a file:// URL.
        png_path: where the screenshot goes (overwritten).
        width, height: window size [px].
        timeout_s: wall-clock limit of the first Chromium run [s]; each retry
            after a timeout gets twice the previous limit, so that a machine
            under load gets the time it needs (what is checked is unchanged).
            The default allows for a loaded machine: a replay page took 36-71 s
            with 2.5 runnable processes per core.
        virtual_time_budget_ms: page time Chromium lets pass before the
            screenshot [ms] (scripts and the replay animation run meanwhile).
        retries: further attempts after a run that timed out or wrote no file.
        chromium: executable; default find_chromium().
    Returns the PNG path.
    Raises:
        ChromiumNotFoundError: no Chromium is installed.
        ChromiumError: every attempt failed or timed out (the message has the
            end of Chromium's output).
        FileNotFoundError: html_path does not exist.
    """
    html = Path(html_path).resolve()
    if not html.is_file():
        raise FileNotFoundError(f"screenshot_html: no such file {html}")
    png = Path(png_path).resolve()
    chromium = chromium or find_chromium()
    if chromium is None:
        raise ChromiumNotFoundError(
            "screenshot_html: no Chromium found (tried "
            f"{', '.join(CHROMIUM_NAMES)} and ${CHROMIUM_ENV}); "
            "install it with `apt-get install -y chromium`"
        )
    failures = []
    limit = timeout_s
    for attempt in range(1 + max(0, retries)):
        if png.exists():
            png.unlink()
        with tempfile.TemporaryDirectory(
            prefix="quad_drake_chromium_", ignore_cleanup_errors=True
        ) as profile:
            command = _chromium_command(
                chromium, html.as_uri(), png, profile, width, height, virtual_time_budget_ms
            )
            start = time.monotonic()
            status, output = _run_once(command, png, limit)
            elapsed = time.monotonic() - start
        if status == "ok" and _png_complete(png):
            return png
        if status == "timeout":
            failures.append(f"attempt {attempt + 1}: timed out after {limit:g} s")
            limit *= 2
        else:
            failures.append(
                f"attempt {attempt + 1}: {status} after {elapsed:.1f} s, "
                f"complete screenshot written: {_png_complete(png)}"
            )
    raise ChromiumError(
        f"screenshot_html({html.name}) failed: {'; '.join(failures)}.\n"
        f"Command: {' '.join(command)}\nLast output:\n{output}"
    )


def _to_uint8_rgb(image: np.ndarray) -> np.ndarray:
    if image.ndim == 2:
        image = np.stack([image] * 3, axis=-1)
    rgb = image[..., :3]
    if rgb.dtype.kind == "f":
        rgb = np.clip(np.rint(rgb * 255.0), 0, 255)
    return rgb.astype(np.uint8)


def image_is_rendered(
    png_path: str | os.PathLike,
    *,
    trunk_hue_deg: tuple[float, float] = (10.0, 45.0),
    min_foreground_fraction: float = 0.05,
    min_distinct_colors: int = 200,
    min_trunk_fraction: float | None = 0.002,
):
    """Decides from the pixels whether a 3-D forest scene was drawn.

    A blank, error or uniform page has few colours and almost every pixel
    equal to the background (the most common colour). An empty Meshcat scene
    (WebGL up, but no geometry arrived) has Meshcat's grey gradient background:
    many colours but no saturated ones. So the test is all of:

    - ``distinct_colors`` (8-bit RGB triples) >= min_distinct_colors;
    - ``foreground_fraction``, the share of pixels differing from the most
      common colour by more than 24/255 in some channel, >= min_foreground_fraction;
    - ``trunk_fraction``, the share of brown pixels (hue in ``trunk_hue_deg``,
      saturation >= 0.4, value in [0.12, 0.92] -- the shaded trunk colour
      ``replay.COLORS["trunk"]``), >= min_trunk_fraction (None skips this).

    Returns (rendered: bool, stats: dict) with the three numbers, the
    background colour, the image size and the thresholds.
    """
    import matplotlib.image as mpimg
    from matplotlib.colors import rgb_to_hsv

    rgb = _to_uint8_rgb(np.asarray(mpimg.imread(os.fspath(png_path))))
    height, width = rgb.shape[:2]
    flat = rgb.reshape(-1, 3)
    colors, counts = np.unique(flat, axis=0, return_counts=True)
    background = colors[np.argmax(counts)]
    differs = np.abs(flat.astype(np.int16) - background.astype(np.int16)).max(axis=1) > 24
    hsv = rgb_to_hsv(flat.astype(np.float32) / 255.0)
    hue_deg = hsv[:, 0] * 360.0
    brown = (
        (hue_deg >= trunk_hue_deg[0])
        & (hue_deg <= trunk_hue_deg[1])
        & (hsv[:, 1] >= 0.4)
        & (hsv[:, 2] >= 0.12)
        & (hsv[:, 2] <= 0.92)
    )
    stats = {
        "width": width,
        "height": height,
        "distinct_colors": int(len(colors)),
        "background_rgb": tuple(int(c) for c in background),
        "foreground_fraction": float(differs.mean()),
        "trunk_fraction": float(brown.mean()),
        "min_distinct_colors": min_distinct_colors,
        "min_foreground_fraction": min_foreground_fraction,
        "min_trunk_fraction": min_trunk_fraction,
    }
    rendered = (
        stats["distinct_colors"] >= min_distinct_colors
        and stats["foreground_fraction"] >= min_foreground_fraction
        and (min_trunk_fraction is None or stats["trunk_fraction"] >= min_trunk_fraction)
    )
    return bool(rendered), stats
