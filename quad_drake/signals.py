"""Ctrl-C and SIGTERM for the command line: one line, exit 130 or 143, outputs cleaned up.

``install()`` replaces Python's default handlers (SIGINT raises
KeyboardInterrupt, SIGTERM kills without cleanup) by one that raises
:class:`Interrupted`, a KeyboardInterrupt that remembers its signal. The
first signal also ignores every later one, so that a second Ctrl-C cannot
interrupt the cleanup of the first (removing a half-written output folder)
and end in a traceback.
"""

import contextlib
import signal
import threading

__all__ = [
    "Interrupted",
    "install",
    "restore",
    "deferred",
    "exit_code",
    "describe",
    "interruption_in",
    "defer_during_compiles",
]

_HANDLED = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """The run was stopped by ``signum`` (SIGINT: Ctrl-C, or SIGTERM)."""

    def __init__(self, signum: int = signal.SIGINT):
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)


def _handler(signum, frame):
    for s in _HANDLED:
        signal.signal(s, signal.SIG_IGN)
    raise Interrupted(signum)


def install() -> dict:
    """Makes SIGINT and SIGTERM raise Interrupted in this process (the CLI's first step).

    Returns the handlers it replaced, for :func:`restore`.
    """
    previous = {s: signal.getsignal(s) for s in _HANDLED}
    for s in _HANDLED:
        signal.signal(s, _handler)
    return previous


def restore(previous: dict) -> None:
    """Puts back the handlers :func:`install` replaced (main() called from a program)."""
    for s, handler in previous.items():
        signal.signal(s, handler if handler is not None else signal.SIG_DFL)


@contextlib.contextmanager
def deferred():
    """A signal arriving inside is raised as Interrupted when the block ends.

    For code that must not be interrupted halfway: pydrake's C++ module
    initialisation, interrupted, logs a CRITICAL message with a stack.
    """
    pending = []

    def hold(signum, frame):
        for s in _HANDLED:
            signal.signal(s, signal.SIG_IGN)
        pending.append(signum)

    previous = {s: signal.getsignal(s) for s in _HANDLED}
    for s in _HANDLED:
        signal.signal(s, hold)
    try:
        yield
    finally:
        if not pending:
            restore(previous)
    if pending:
        raise Interrupted(pending[0])


def exit_code(error: BaseException | None) -> int:
    """The shell's code for a run ended by ``error``'s signal: 128 + signum (130 for Ctrl-C,
    and for an error, or None, that names no signal)."""
    return 128 + getattr(error, "signum", signal.SIGINT)


def describe(error: BaseException | None) -> str:
    """'interrupted' (Ctrl-C; an error, or None, that names no signal) or 'terminated (SIGTERM)'."""
    signum = getattr(error, "signum", signal.SIGINT)
    return (
        "interrupted" if signum == signal.SIGINT else f"terminated ({signal.Signals(signum).name})"
    )


def interruption_in(error: BaseException | None) -> KeyboardInterrupt | None:
    """The KeyboardInterrupt (a signal) behind ``error``, if its chain holds one.

    A signal handled while a C extension runs Python code (numba compiling or
    calling back, a pydrake callback) comes back wrapped: a SystemError or
    RuntimeError whose ``__context__`` is the Interrupted. Such an error is
    the interruption, not a bug.
    """
    seen = set()
    while error is not None and id(error) not in seen:
        if isinstance(error, KeyboardInterrupt):
            return error
        seen.add(id(error))
        error = error.__cause__ or error.__context__
    return None


_COMPILE_HOLD: list[object] = []  # the numba event listener, once installed


def defer_during_compiles() -> None:
    """Holds SIGINT and SIGTERM while numba compiles or loads compiled code (main thread).

    A KeyboardInterrupt raised inside numba's compiler leaves it half-built:
    the process then fails later ("no compiled object yet") or crashes at exit.
    Each compile holds the global compiler lock; while the main thread holds it
    a signal is kept, and raised (signal.raise_signal) once the lock is free.
    Installed once per process (the command line's, after importing Drake).
    """
    if _COMPILE_HOLD:
        return
    from numba.core import event

    class Hold(event.Listener):
        def __init__(self):
            self.depth, self.previous, self.pending = 0, {}, []

        def _keep(self, signum, frame):
            self.pending.append(signum)

        def on_start(self, ev):
            if threading.current_thread() is not threading.main_thread():
                return
            self.depth += 1
            if self.depth == 1:
                self.previous = {s: signal.getsignal(s) for s in _HANDLED}
                for s in _HANDLED:
                    signal.signal(s, self._keep)

        def on_end(self, ev):
            if threading.current_thread() is not threading.main_thread():
                return
            self.depth -= 1
            if self.depth == 0:
                restore(self.previous)
                if self.pending:
                    signum, self.pending = self.pending[0], []
                    signal.raise_signal(signum)

    hold = Hold()
    event.register("numba:compiler_lock", hold)
    _COMPILE_HOLD.append(hold)
