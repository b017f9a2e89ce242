"""Interrupts that always mean the same: Ctrl-C (SIGINT) and SIGTERM stop what is running.

Python turns Ctrl-C into a KeyboardInterrupt raised wherever the main thread
is.  Inside a solver written in C++ that is not enough: CasADi catches the
KeyboardInterrupt raised in a Python callback or at its own signal check, and
IPOPT then ends its solve with a failure status (``NonIpopt_Exception_Thrown``,
``User_Requested_Stop``), which a multi-start would follow with its next start;
a CasADi function called outside IPOPT turns it into a RuntimeError.  So what
a Ctrl-C did would depend on where it fell.

:func:`noticed` makes it mean one thing: in its block every SIGINT and SIGTERM
whose Python handler runs is recorded, and on leaving the block after one, the
interrupt is raised again, in place of whatever the block returned or raised.
The solves (:func:`railtune.optim.ipopt.run_ipopt`, the tuning solve, the
calibration fit) and the command line run inside it.  :func:`sigterm_interrupts`
lets SIGTERM raise :class:`Terminated`, a KeyboardInterrupt, where its default
would end the process at once (a batch's workers left running as orphans), and
:func:`held` keeps both signals out of a few statements that must not be cut
(create a temporary file and note it for removal, rename files into place), and
:func:`shielded` out of the clean-up after one (ending a batch's workers): a second
Ctrl-C asks for what is being done already.

Signals reach Python's handlers in the main thread only; in another thread
these context managers do nothing, and no KeyboardInterrupt can arise there.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from types import FrameType
from typing import Any

__all__ = ["SIGNALS", "Noticed", "Terminated", "held", "noticed", "raise_if_pending",
           "shielded", "sigterm_interrupts"]

SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals that stop a run: Ctrl-C and ``kill``'s default."""

_Handler = Callable[[int, FrameType | None], Any]


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised as Ctrl-C raises KeyboardInterrupt (:func:`sigterm_interrupts`)."""


@dataclass
class Noticed:
    """The signals that arrived in a :func:`noticed` block, in order.

    Attributes
    ----------
    signals : list of int
        Their numbers.
    """

    signals: list[int] = field(default_factory=list)

    def __bool__(self) -> bool:
        """Return True once a signal has arrived."""
        return bool(self.signals)

    @property
    def terminated(self) -> bool:
        """True if SIGTERM arrived (a command then exits 143, not 130)."""
        return signal.SIGTERM in self.signals

    def interrupt(self) -> KeyboardInterrupt:
        """Return the exception the signals stand for: Terminated after SIGTERM."""
        return Terminated() if self.terminated else KeyboardInterrupt()


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _python_handlers() -> dict[int, _Handler]:
    """Return the Python handler of each of :data:`SIGNALS` that has one (not SIG_DFL/SIG_IGN)."""
    handlers: dict[int, _Handler] = {}
    for signum in SIGNALS:
        handler = signal.getsignal(signum)
        if callable(handler):
            handlers[signum] = handler
    return handlers


_ACTIVE: list[Noticed] = []
"""The records of the :func:`noticed` blocks open now, innermost last."""


def raise_if_pending() -> None:
    """Raise KeyboardInterrupt if a signal has arrived in an open :func:`noticed` block.

    Code that a solver calls back (the receptance callbacks of the NLP) calls it first:
    some CasADi releases take an exception in a callback for a failed evaluation and let
    IPOPT try a shorter step, so without the check IPOPT would go on evaluating until
    its run ends.  The block's end raises the interrupt the signal stands for.
    """
    if any(_ACTIVE):
        raise KeyboardInterrupt


@contextlib.contextmanager
def noticed() -> Iterator[Noticed]:
    """Record the interrupts arriving in the block; raise one on leaving it after any.

    Each Python handler of SIGINT and SIGTERM is wrapped to record its signal and
    then do what it did (raise KeyboardInterrupt, as a rule).  On leaving the block
    after a signal, a KeyboardInterrupt already on its way out goes on (a batch's
    :class:`~railtune.batch.BatchInterrupted` keeps its message); anything else,
    a result or another exception (CasADi's RuntimeError wrapping the interrupt),
    gives way to ``KeyboardInterrupt``, or :class:`Terminated` after SIGTERM.

    Yields
    ------
    Noticed
        The signals recorded so far; it stays readable after the block.
    """
    seen = Noticed()
    if not _main_thread():
        yield seen
        return
    previous = _python_handlers()

    def wrap(handler: _Handler) -> _Handler:
        def record(signum: int, frame: FrameType | None) -> Any:
            seen.signals.append(signum)
            return handler(signum, frame)
        return record

    for signum, handler in previous.items():
        signal.signal(signum, wrap(handler))
    _ACTIVE.append(seen)
    try:
        yield seen
    except KeyboardInterrupt:
        raise
    except BaseException:
        if not seen:
            raise
        raise seen.interrupt() from None
    finally:
        _ACTIVE[:] = [record for record in _ACTIVE if record is not seen]  # equal is not it
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    if seen:
        raise seen.interrupt()


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    raise Terminated


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """Let SIGTERM raise :class:`Terminated` in the block, where it would end the process.

    A SIGTERM whose disposition is already a Python handler, or ignored, is
    left as it is.
    """
    if not _main_thread() or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return
    signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


@contextlib.contextmanager
def held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back during the block; act on them as it ends.

    For a few statements that must run together: a signal arriving meanwhile
    is recorded, and its handler runs (raises) when the block is left.  Keep
    the block short: a Ctrl-C cannot stop it.
    """
    if not _main_thread():
        yield
        return
    previous = _python_handlers()
    pending: list[tuple[int, FrameType | None]] = []

    def record(signum: int, frame: FrameType | None) -> None:
        pending.append((signum, frame))

    for signum in previous:
        signal.signal(signum, record)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum, frame in pending:
            previous[signum](signum, frame)


@contextlib.contextmanager
def shielded() -> Iterator[None]:
    """Ignore SIGINT and SIGTERM during the block: the clean-up after an interrupt.

    A second Ctrl-C while a stopped run ends its workers and writes what it kept
    asks for what is being done; acting on it would leave that half done.
    """
    if not _main_thread():
        yield
        return
    previous = _python_handlers()
    for signum in previous:
        signal.signal(signum, signal.SIG_IGN)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
