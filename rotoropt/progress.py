"""Progress lines on stderr for long sweeps: the command line's (:class:`Progress`) and a
study's (:class:`StudyProgress`); redrawn in place on a terminal, a few plain lines otherwise."""

from __future__ import annotations

import math
import sys
import time

__all__ = ["Progress", "StudyProgress"]


def _bar(frac: float, width: int) -> str:
    fill = int(round(width * frac))
    return "#" * fill + "-" * (width - fill)


class _ProgressLine:
    """What both progress lines share: label, total, stream, clock and the time left."""

    def __init__(self, label: str, total: int, *, stream=None, enabled: bool = True) -> None:
        self.label = label
        self.total = total
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()

    def _eta(self, elapsed: float, done: int) -> str:
        left = elapsed / done * (self.total - done) if done else float("nan")
        return f", ~{left:.0f} s left" if done < self.total and math.isfinite(left) else ""


class Progress(_ProgressLine):
    """A progress line on stderr: redrawn in place on a terminal, a few plain lines otherwise."""

    def __init__(self, label: str, total: int, *, stream=None, enabled: bool = True) -> None:
        super().__init__(label, max(int(total), 1), stream=stream, enabled=enabled)
        self._last_draw = 0.0
        self._next_quarter = 1
        self._drawn = False

    def _line(self, done: int) -> str:
        frac = done / self.total
        bar = _bar(frac, 28)
        elapsed = time.perf_counter() - self.t0
        eta = self._eta(elapsed, done)
        return (f"{self.label} [{bar}] {100 * frac:3.0f}% {done}/{self.total} "
                f"{elapsed:.1f} s{eta}")

    def __call__(self, done: int, total: int | None = None) -> None:
        if not self.enabled:
            return
        if total is not None:
            self.total = max(int(total), 1)
        now = time.perf_counter()
        if self.tty:
            if done < self.total and now - self._last_draw < 0.1:
                return
            self._last_draw = now
            self.stream.write("\r" + self._line(done) + "\x1b[K")
            self._drawn = True
            if done >= self.total:
                self.stream.write("\n")
                self._drawn = False
            self.stream.flush()
        else:
            while self._next_quarter <= 4 and done >= self._next_quarter * self.total / 4:
                self._next_quarter += 1
                if done >= self.total and self._next_quarter <= 4:
                    continue
                self.stream.write(self._line(done) + "\n")
                self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.tty and self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False


class StudyProgress(_ProgressLine):
    """A progress bar on stderr: points done, failed, time left."""

    def __init__(self, label: str, total: int, *, stream=None, enabled: bool = True) -> None:
        super().__init__(label, max(int(total), 0), stream=stream, enabled=enabled)
        self.done = 0
        self.failed = 0
        self._last = 0.0
        self._tenth = 0

    def line(self) -> str:
        n = max(self.total, 1)
        bar = _bar(self.done / n, 24)
        el = time.perf_counter() - self.t0
        eta = self._eta(el, self.done)
        return (f"{self.label} [{bar}] {self.done}/{self.total} done, {self.failed} not "
                f"optimal, {el:.1f} s{eta}")

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.tty:
            if self.done < self.total and now - self._last < 0.1:
                return
            self._last = now
            self.stream.write("\r" + self.line() + "\x1b[K")
            if self.done >= self.total:
                self.stream.write("\n")
        else:
            tenth = int(10 * self.done / max(self.total, 1))
            if tenth <= self._tenth and self.done < self.total:
                return
            self._tenth = tenth
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.tty and 0 < self.done < self.total:
            self.stream.write("\n")
            self.stream.flush()
