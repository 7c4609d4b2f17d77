"""SIGINT and SIGTERM as exceptions: what the command line, the integrator and the result sets
share about interrupts.

:func:`interrupts_raised` turns both signals into :class:`Interrupted` inside a block (the
command line's handlers), so the stack unwinds and every temporary is removed on the way out;
:func:`signals_deferred` holds them back around a block that must not be split (a commit's
renames); :func:`interrupt_in` finds an interrupt that compiled code wrapped in another
exception. Imports nothing of hmdyn: every layer may use it.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

__all__ = ["Interrupted", "interrupts_raised", "interrupt_in", "signals_deferred",
           "take_pending"]


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM (``signum``) arrived: raised by the handlers of the command line."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


#: signals caught by :func:`interrupts_raised` and not yet acted on (process-wide, as signals)
_PENDING: list[int] = []
_TIMERS: list[threading.Timer] = []


def _on_signal(signum, frame):
    _PENDING.append(signum)
    if _inside_redelivery(frame):
        # raised here, the exception would leave sys.unraisablehook and be dropped with it (a
        # redelivered signal that arrives before Thread.start() has returned in _redeliver, on
        # a slow machine): deliver it once more, later, instead of losing it
        _deliver_later(signum)
        return
    raise Interrupted(signum)


def _inside_redelivery(frame) -> bool:
    """Whether ``frame`` (where a handler runs) is inside :func:`_redeliver`: the frame chain
    says so whatever the timing, where a flag set and cleared around the hook would leave a
    window of a few bytecodes at its ends."""
    while frame is not None:
        if frame.f_code is _redeliver.__code__:
            return True
        frame = frame.f_back
    return False


def _deliver_later(signum: int) -> None:
    """Raise ``signum`` again from another thread a moment later: its handler then runs in the
    main thread's ordinary code (or, if it lands inside :func:`_redeliver` again, comes back
    once more)."""
    t = threading.Timer(0.01, signal.raise_signal, (signum,))
    t.daemon = True
    _TIMERS.append(t)
    t.start()


def take_pending() -> int | None:
    """The first caught signal not yet acted on (None if none), now acted on: the caller
    raises it. Its redeliveries are cancelled, so that the same interrupt does not arrive
    again later, inside the cleanup its own exception starts (a redelivery 10 ms after a
    drop reached a result set's removal of its staging folder on a loaded machine)."""
    if not _PENDING:
        return None
    for t in _TIMERS:
        t.cancel()
    _TIMERS.clear()
    signum = _PENDING[0]
    _PENDING.clear()
    return signum


def interrupt_in(exc: BaseException | None) -> Interrupted | None:
    """The :class:`Interrupted` an exception carries (itself, its cause or context), if any:
    compiled code that is interrupted inside a call back into Python can turn the handler's
    exception into a ``SystemError`` ("returned a result with an exception set", seen in h5py's
    lock while the GIF read the result file) whose cause is the interrupt."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, Interrupted):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def _redeliver(unraisable, hook):
    """An :class:`Interrupted` raised where Python can only print and drop it (a weakref
    callback, ``__del__``) would be lost: deliver the signal again instead of a traceback."""
    if isinstance(unraisable.exc_value, Interrupted):
        # from another thread, a moment later: the handler then runs in the main thread's
        # ordinary code, not again inside this hook or the callback that dropped it (if the
        # timer fires before start() returns here, _on_signal sees it and defers once more)
        _deliver_later(unraisable.exc_value.signum)
        return
    hook(unraisable)


@contextmanager
def interrupts_raised():
    """SIGINT and SIGTERM raise :class:`Interrupted` in the block (the command line's handlers).

    Both unwind the stack, so every temporary is removed on the way out. A signal handler runs
    between any two bytecodes, also inside garbage collection, where its exception would be
    dropped: such a drop re-delivers the signal, and :meth:`ResultSet.commit` refuses to commit
    while a caught signal is pending, so an interrupted run never writes its files.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    import functools
    import sys

    old = {}
    old_hook = sys.unraisablehook
    _PENDING.clear()
    try:
        for s in (signal.SIGINT, signal.SIGTERM):
            old[s] = signal.signal(s, _on_signal)
        sys.unraisablehook = functools.partial(_redeliver, hook=old_hook)
        yield
    finally:
        for t in _TIMERS:  # a signal already acted on is not delivered again
            t.cancel()
        _TIMERS.clear()
        sys.unraisablehook = old_hook
        for s, h in old.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)
        _PENDING.clear()


@contextmanager
def signals_deferred():
    """Hold SIGINT and SIGTERM back until the block ends, then deliver the first that came.

    A block that must not be split (the commit's renames) runs whole; the signal then takes
    its usual course. Only the main thread can change handlers: elsewhere the block runs as is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []
    old = {}
    try:  # a signal between the two swaps still finds both handlers restored
        for s in (signal.SIGINT, signal.SIGTERM):
            old[s] = signal.signal(s, lambda n, f: got.append(n))
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)
        if got:
            signal.raise_signal(got[0])
