"""Errors the CLI reports in one line: bad input and numerical failure."""

from __future__ import annotations

from .config import ConfigError

__all__ = ["ConfigError", "SimulationError"]


class SimulationError(RuntimeError):
    """A numerical failure: carries the time, the step, the cause and what to change."""

    def __init__(self, time: float, step: int, cause: str, hint: str = ""):
        self.time, self.step, self.cause, self.hint = time, step, cause, hint
        text = f"numerical failure at t = {time:.6g} s (step {step}): {cause}"
        super().__init__(text + (f"; {hint}" if hint else ""))
