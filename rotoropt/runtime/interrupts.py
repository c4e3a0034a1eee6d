"""Ctrl-C and kill: an interrupted run stops and never leaves a result behind.

The command line installs :func:`handling` around a command. From then on a
SIGINT or SIGTERM

* is remembered (:func:`received`), and
* raises :class:`Interrupted` (a :class:`KeyboardInterrupt`) where Python next runs.

CasADi catches a ``KeyboardInterrupt`` raised inside IPOPT's callbacks and returns
a failed solve instead ("NonIpopt_Exception_Thrown", an "infeasible" verdict, or a
``RuntimeError`` from a mapped call that mentions ``KeyboardInterrupt``). Because
the signal is remembered, :func:`check` (called by the atomic writer before a file
of results is put in place, by the study store before a record is stored, and by
progress reports) turns such a swallowed interrupt back into :class:`Interrupted`:
nothing computed after the signal is ever written.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["Interrupted", "check", "exit_code", "handling", "held", "looks_interrupted",
           "received", "reset"]

#: Exit status after a signal: 128 + the signal number (the shell's convention).
EXIT_SIGINT = 130
EXIT_SIGTERM = 143

_got: list[int] = []
_hold = 0


class Interrupted(KeyboardInterrupt):
    """The run was stopped by SIGINT (Ctrl-C) or SIGTERM (``kill``)."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)


def received() -> int | None:
    """The first signal received since :func:`reset` (None if none)."""
    return _got[0] if _got else None


def reset() -> None:
    """Forget earlier signals (a new command starts)."""
    _got.clear()


def check() -> None:
    """Raise :class:`Interrupted` if a signal arrived (even one that CasADi swallowed)."""
    if _got:
        raise Interrupted(_got[0])


def exit_code(exc: BaseException | None = None) -> int:
    """130 for SIGINT, 143 for SIGTERM."""
    signum = getattr(exc, "signum", None) or received() or signal.SIGINT
    return EXIT_SIGTERM if signum == signal.SIGTERM else EXIT_SIGINT


def looks_interrupted(exc: BaseException) -> bool:
    """An exception that is an interrupt in disguise (CasADi's wrapping of a Ctrl-C)."""
    if isinstance(exc, KeyboardInterrupt) or _got:
        return True
    return "KeyboardInterrupt" in str(exc)


def _handler(signum, frame) -> None:
    if not _got:
        _got.append(signum)
    if _hold == 0:
        raise Interrupted(signum)


@contextlib.contextmanager
def handling(*, sigterm: bool = True) -> Iterator[None]:
    """Install the handlers for the block (main thread only; re-entrant).

    The command line takes SIGINT and SIGTERM. A library call (``sigterm=False``:
    :func:`rotoropt.runs.design.run_problem`, :func:`rotoropt.study.run.run_study`) takes only
    SIGINT, and only where it still has Python's default handler, so that a Ctrl-C
    CasADi swallows is noticed there too; a block inside an active one changes nothing.
    """
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is _handler:
        yield
        return
    reset()
    sigs = [signal.SIGINT]
    if sigterm:
        sigs.append(signal.SIGTERM)
    elif signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        sigs = []  # someone else's handler (or SIG_IGN in a pool worker): leave it
    old = {}
    for sig in sigs:
        try:
            old[sig] = signal.signal(sig, _handler)
        except (ValueError, OSError):  # pragma: no cover - not the main interpreter
            pass
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        reset()  # a signal of this block must not stop a later one


@contextlib.contextmanager
def held(*, check_after: bool = True) -> Iterator[None]:
    """Let a signal wait until the block is done (a store line, a file put in place).

    The signal is still remembered; it is raised at the end of the block (or at the
    next :func:`check`) when :func:`handling` is active. Outside :func:`handling`, a
    SIGINT with Python's default handler is held back too (an ignored one stays ignored).
    """
    global _hold
    own = None
    if threading.current_thread() is threading.main_thread() and \
            signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        got: list[int] = []

        def _defer(signum, frame):
            got.append(signum)

        try:
            own = (signal.signal(signal.SIGINT, _defer), got)
        except (ValueError, OSError):  # pragma: no cover
            own = None
    _hold += 1
    try:
        yield
    finally:
        _hold -= 1
        if own is not None:
            signal.signal(signal.SIGINT, own[0])
            if own[1]:
                raise KeyboardInterrupt
    if _hold == 0 and check_after:
        check()
