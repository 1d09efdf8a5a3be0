"""A one-line progress display on a terminal; silent otherwise."""

from __future__ import annotations

import sys
import time


def _clock(seconds: float) -> str:
    seconds = max(0, int(seconds))
    return f"{seconds // 3600:d}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


class Progress:
    """Shows simulated time, steps/s and ETA once a run has lasted ``delay`` seconds."""

    def __init__(self, t_end: float, enabled: bool | None = None, stream=None, delay: float = 3.0,
                 every: float = 0.5):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.t_end = t_end
        self.delay, self.every = delay, every
        self.t0 = time.perf_counter()
        self.last = self.t0
        self.shown = False

    def update(self, t: float, steps: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.t0 < self.delay or now - self.last < self.every:
            return
        self.last = now
        elapsed = now - self.t0
        frac = min(max(t / self.t_end, 1e-12), 1.0)
        eta = elapsed * (1 - frac) / frac
        self.stream.write(f"\r  t = {t:.5f} / {self.t_end:g} s  {100 * frac:5.1f}%  steps {steps}  "
                          f"{steps / elapsed:,.0f} steps/s  elapsed {_clock(elapsed)}  ETA {_clock(eta)}  ")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
