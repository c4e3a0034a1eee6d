"""Progress bars on stderr for long sweeps: the command line's (:class:`Progress`) and a
study's (:class:`StudyProgress`), both drawn by ``tqdm`` (redrawn in place on a terminal;
in a log file at most every few seconds).

The two small classes only keep the call signatures the rest of rotoropt uses
(``progress(done, total)`` callbacks and ``update(ok)``); drawing, rates and the time
left are tqdm's. A run's steps report by :func:`say`, one line of text to a callable
the caller gives (or to nobody).
"""

from __future__ import annotations

import sys
from collections.abc import Callable

from tqdm import tqdm

__all__ = ["Progress", "StudyProgress", "say"]

# In a log (stderr not a terminal) a redraw every 0.1 s would flood it.
_LOG_INTERVAL_S = 5.0


def _bar(label: str, total: int, stream, enabled: bool, unit: str) -> tqdm:
    stream = sys.stderr if stream is None else stream
    tty = bool(getattr(stream, "isatty", lambda: False)())
    return tqdm(total=total, desc=label, file=stream, disable=not enabled, unit=unit,
                dynamic_ncols=tty, ncols=None if tty else 100, ascii=not tty,
                mininterval=0.1 if tty else _LOG_INTERVAL_S, leave=True)


class Progress:
    """A progress bar for ``progress(done, total)`` callbacks (grid sweeps, batch solves)."""

    def __init__(self, label: str, total: int, *, stream=None, enabled: bool = True) -> None:
        self.label = label
        self._bar = _bar(label, max(int(total), 1), stream, enabled, "pt")

    @property
    def total(self) -> int:
        return int(self._bar.total)

    def __call__(self, done: int, total: int | None = None) -> None:
        if total is not None and int(total) != self._bar.total:
            self._bar.total = max(int(total), 1)
        step = int(done) - self._bar.n
        if step > 0:
            self._bar.update(step)

    def close(self) -> None:
        self._bar.close()


class StudyProgress:
    """A study's progress bar: points done, how many were not optimal, time left."""

    def __init__(self, label: str, total: int, *, stream=None, enabled: bool = True) -> None:
        self.label = label
        self.total = max(int(total), 0)
        self.done = 0
        self.failed = 0
        self._bar = _bar(label, self.total, stream, enabled, "point")
        self._bar.set_postfix_str("0 not optimal", refresh=False)

    def line(self) -> str:
        """The bar as text (what is drawn)."""
        return str(self._bar)

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        self._bar.set_postfix_str(f"{self.failed} not optimal", refresh=False)
        self._bar.update(1)

    def close(self) -> None:
        self._bar.close()


def say(progress: Callable[[str], None] | None, text: str) -> None:
    """One line of a run's progress, if the caller asked for it (``progress`` not None)."""
    if progress is not None:
        progress(text)
