"""Ctrl-C and SIGTERM stop a run wherever it is, and the run publishes nothing.

`run_interruptibly(function)` (the CLI runs every command through it) turns SIGINT and
SIGTERM into a `KeyboardInterrupt` inside `function`. Library code that catches every
exception can swallow one (trimesh falls back to a slower path inside ``except
BaseException``, and goes on), so after the first signal a watchdog thread interrupts the
main thread again every `REPEAT_S` seconds for as long as `function` still runs; however the
interrupt ends, `function` ends in `Interrupted`. Code that swallows every interrupt (a
loop around ``except BaseException``) is cut off after `GIVE_UP_S` seconds: the process
exits at once with the signal's status, leaving its staging folder for the next run to
remove (nothing is published either way). Code that must not be cut halfway (an
output folder being swapped in) runs in `deferred()`, which holds the interrupt until it is
done; `received()` says whether one came, so that an `vsurgery.io.OutputFolder` never
publishes the result of an interrupted run.

Signals reach Python code only between its bytecodes: a long call into compiled code (a
boolean of large meshes) ends before the interrupt acts.
"""

from __future__ import annotations

import _thread
import contextlib

# _decimal (which scipy.optimize imports) prints "mpd_setminalloc: ignoring request to
# set MPD_MINALLOC a second time" to stderr when it is set up again after a first set-up
# was cut short: a run interrupted while scipy.optimize was being imported printed that
# line before its own one. Imported here, it is set up before any run can be stopped.
import decimal  # noqa: F401
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from types import FrameType
from typing import TypeVar

#: How often the watchdog interrupts the main thread again after a signal, s.
REPEAT_S = 0.1
#: How long after a signal the watchdog waits for the run to stop before it ends the
#: process, s.
GIVE_UP_S = 10.0
SIGNALS = (signal.SIGINT, signal.SIGTERM)

T = TypeVar("T")


class Interrupted(KeyboardInterrupt):
    """The run was stopped by `signal` (SIGINT for Ctrl-C, SIGTERM)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signal = signum


class _State:
    """What the handler knows during one `run_interruptibly` call."""

    def __init__(self) -> None:
        self.signal: int | None = None
        self.deferring = 0
        self.pending = False
        self.stop = threading.Event()
        self.watchdog: threading.Thread | None = None
        self.finishing = False  # `run_interruptibly` cleaning up: interrupts ignored


_state = _State()


def received() -> int | None:
    """Return the signal that interrupted the running command, or None."""
    return _state.signal


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold interrupts back inside the block; one that came is raised when it ends."""
    _state.deferring += 1
    try:
        yield
    finally:
        _state.deferring -= 1
    if not _state.deferring and _state.pending:
        _state.pending = False
        raise KeyboardInterrupt


def run_interruptibly(function: Callable[[], T]) -> T:
    """Return `function()`, run so that SIGINT and SIGTERM stop it with `Interrupted`.

    Off the main thread (where Python cannot take signals) `function` runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        return function()
    global _state
    signals = _state = _State()
    previous = {signum: signal.signal(signum, _handler) for signum in SIGNALS}
    try:
        try:
            result = function()
        except BaseException as exc:
            if signals.signal is not None:
                raise Interrupted(signals.signal) from exc
            raise
    finally:
        # A re-interrupt of the watchdog's that lands in the clean-up (in Event.set or
        # Thread.join, called from here) would end it half-way: the handlers left in
        # place, a bare KeyboardInterrupt instead of `Interrupted`.
        signals.finishing = True
        signals.stop.set()
        if signals.watchdog is not None:
            signals.watchdog.join()
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        _state = _State()  # what comes after the run is not interrupted
        if signals.signal is not None:
            _forget_interrupts_caught_in_eval()
    if signals.signal is not None:  # swallowed to the end: the output was refused
        raise Interrupted(signals.signal)
    return result


def _forget_interrupts_caught_in_eval() -> None:
    """Undo CPython 3.11's mark of an interrupt that left code run by ``eval`` or ``exec``
    of a string (a namedtuple's or a dataclass's generated methods, made while a module is
    imported) as one nobody caught, even after a caller did catch it.

    With that mark, ``python -m vsurgery`` ends by killing itself with SIGINT whatever status
    `main` returned: the caller sees -2, not 130 or 143. Each ``eval`` of a string starts by
    clearing the mark.
    """
    eval("None")


def _handler(signum: int, frame: FrameType | None) -> None:
    if _state.finishing:
        return
    if _state.signal is None:
        _state.signal = signum
        _state.watchdog = threading.Thread(
            target=_repeat, args=(signum, _state.stop), name="vsurgery-interrupt", daemon=True
        )
        _state.watchdog.start()
    if _state.deferring:
        _state.pending = True
    elif _inside_function(frame):
        raise KeyboardInterrupt


def _inside_function(frame: FrameType | None) -> bool:
    """Whether `frame` is code that `run_interruptibly` called (not its own clean-up)."""
    if frame is None or frame.f_code is run_interruptibly.__code__:
        return False
    while frame is not None:
        if frame.f_code is run_interruptibly.__code__:
            return True
        frame = frame.f_back
    return False


def _repeat(signum: int, stop: threading.Event) -> None:
    for _ in range(round(GIVE_UP_S / REPEAT_S)):
        if stop.wait(REPEAT_S):
            return
        _thread.interrupt_main(signum)
    sys.stderr.write(
        f"vsurgery: interrupted; the run did not stop within {GIVE_UP_S:g} s, so it was "
        "ended; nothing was written\n"
    )
    sys.stderr.flush()
    os._exit(128 + signum)
