"""Progress of long steps (planning, grid search, region growing) as log records.

Long steps report through the logger ``quad_drake.progress`` at INFO. A
library user sees nothing unless they configure logging; the command line
calls :func:`enable_cli_progress`, which prints the records on stderr.

A step that ends quickly says nothing: a :class:`Step` first reports once it
has run for ``DELAY_S`` seconds (from a watcher thread, so a single long call
into compiled code that releases the GIL, e.g. Drake's convex solvers, still
reports), then repeats a "still running" line every ``REPEAT_S`` seconds, and
its counted progress (``advance``) at most every ``INTERVAL_S`` seconds. A
step known to be long and spent in code that holds the GIL (skimage's
Dijkstra on a large grid) is announced at once instead. So a short run prints
no progress at all, and a long one a few lines per second at most.
"""

from __future__ import annotations

import logging
import sys
import threading
import time

__all__ = ["LOGGER_NAME", "Step", "enable_cli_progress", "DELAY_S", "INTERVAL_S", "REPEAT_S"]

LOGGER_NAME = "quad_drake.progress"
_logger = logging.getLogger(LOGGER_NAME)
_logger.addHandler(logging.NullHandler())  # silent in library use

#: s a step runs before its first line (shorter steps print nothing).
DELAY_S = 2.0
#: s, least time between two counted-progress lines of one step.
INTERVAL_S = 0.5
#: s between two "still running" lines of a step that reports no count.
REPEAT_S = 10.0

_CLI_HANDLER_NAME = "quad_drake.cli_progress"
_LATE_S = 0.25  # s, a watcher woken this much after its time was held up by the GIL


class _StderrHandler(logging.StreamHandler):
    """A StreamHandler on whatever ``sys.stderr`` is when a record comes."""

    def __init__(self):
        super().__init__(sys.stderr)

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):  # StreamHandler.__init__ sets it; sys.stderr is used instead
        pass


def enable_cli_progress() -> None:
    """Prints progress records as ``"  message"`` lines on stderr.

    Idempotent: a second call adds no second handler. The records do not
    propagate to the root logger, so a logging configuration of the caller
    does not print them twice.
    """
    if any(h.get_name() == _CLI_HANDLER_NAME for h in _logger.handlers):
        return
    handler = _StderrHandler()
    handler.set_name(_CLI_HANDLER_NAME)
    handler.setFormatter(logging.Formatter("  %(message)s"))
    handler.setLevel(logging.INFO)
    _logger.addHandler(handler)
    _logger.setLevel(logging.INFO)
    _logger.propagate = False


class Step:
    """A long step that reports what it is doing, throttled (module docstring).

    Use as a context manager::

        with Step("grid search (Dijkstra) over 2.4e7 cells") as step:
            ...
            step.advance(k, total, "regions grown")   # optional counted progress

    Lines: ``"<what> ..."`` once the step has run DELAY_S, ``"<what>: k/total
    detail"`` from ``advance`` (at most every INTERVAL_S), ``"<what>: still
    running (N s)"`` after REPEAT_S without another line, and ``"<what>: done
    in N s"`` at the end if anything was printed.
    """

    def __init__(self, what: str, *, announce: bool = False):
        self.what = what
        self.announce = announce  # say "<what> ..." at once (a step known to be long)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._start = self._last = 0.0
        self._spoke = False

    def _say(self, message: str) -> None:
        """Logs ``message``; the caller holds the lock."""
        self._last = time.monotonic()
        self._spoke = True
        _logger.info(message)

    def _watch(self) -> None:
        """Watcher thread: the first line after DELAY_S, then "still running" lines."""
        wait = DELAY_S if not self._spoke else REPEAT_S
        while True:
            due = time.monotonic() + wait
            if self._stop.wait(wait):
                return
            with self._lock:
                now = time.monotonic()
                if self._stop.is_set():
                    return
                if now - due > _LATE_S:
                    # Woken late: a call holding the GIL has just returned and the step
                    # may be about to end; look again shortly rather than speak late.
                    wait = _LATE_S
                    continue
                if not self._spoke:
                    self._say(f"{self.what} ...")
                elif now - self._last >= REPEAT_S:
                    self._say(f"{self.what}: still running ({now - self._start:.0f} s)")
                wait = max(0.05, self._last + REPEAT_S - now)

    def __enter__(self) -> Step:
        self._start = self._last = time.monotonic()
        if not _logger.isEnabledFor(logging.INFO):
            self._stop.set()  # nobody listens: no lines, no thread
            return self
        if self.announce or DELAY_S <= 0:
            with self._lock:
                self._say(f"{self.what} ...")
        threading.Thread(target=self._watch, name="quad_drake.progress", daemon=True).start()
        return self

    def advance(self, done: int, total: int | None = None, detail: str = "") -> None:
        """Counted progress: ``done`` of ``total`` (None: unknown) and what they are."""
        now = time.monotonic()
        if self._stop.is_set() or now - self._start < DELAY_S or now - self._last < INTERVAL_S:
            return
        count = f"{done}/{total}" if total is not None else f"{done}"
        with self._lock:
            self._say(f"{self.what}: {count}" + (f" {detail}" if detail else ""))

    def __exit__(self, kind, value, traceback) -> None:
        with self._lock:
            running = not self._stop.is_set()
            self._stop.set()
            if running and self._spoke and kind is None:
                self._say(f"{self.what}: done in {time.monotonic() - self._start:.1f} s")
