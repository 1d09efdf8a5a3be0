"""The run loop: a :class:`Simulation` owns the clock, the stop criteria and the callbacks.

After Oceananigans' ``Simulation``: the solver is the physics (it takes a step of a given
length and reports its state); the simulation decides how long each step is, what happens
between steps and when to stop.  Each iteration:

0. a checkpoint (:mod:`wallimpact.checkpoint`), when one is attached and due, or when an
   interrupt has been received; then an interrupt received since the last step stops the run
   (:mod:`wallimpact.interrupts`).  The checkpoint is the state at the top of an iteration, so a
   run resumed from it takes the very steps, calls the very callbacks, of the run it continues;
1. the time step: the solver's stable step, cut to land on ``t_end``; a step that is not finite
   or collapses below 1e-14 s stops the run (a SimulationError naming the time and step);
2. the stop criteria (``t_end``, then the added ones, e.g. the end-time rule); the first that
   holds ends the run, and ``stopped_by`` names it;
3. the callbacks whose schedule is due (every step, or every interval of simulated time), in the
   order they were added, with the state at time t and the step about to be taken; at the
   last state every callback with ``at_end`` is called once more;
4. ``max_steps`` stops the run;
5. the step, then the one blow-up check of the run: non-finite elements, or the liquid's
   density error above ``max_density_error``, stop the run with the time, the step, the
   cause, where the liquid is furthest from rho0 (the solver's ``worst_point``) and what to
   change.

Tests, benchmarks and :func:`wallimpact.runner.run_case` all run solvers through this loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from . import interrupts
from .errors import SimulationError


class EveryStep:
    """A schedule that is due at every step."""

    def due(self, t: float) -> bool:
        return True

    def fired(self) -> None:
        pass


class TimeInterval:
    """A schedule due every ``interval`` seconds of simulated time, from t = 0: at the first step
    at or after each multiple (within 1e-12 s)."""

    def __init__(self, interval: float):
        self.interval = interval
        self.next = 0.0

    def due(self, t: float) -> bool:
        return t >= self.next - 1e-12

    def fired(self) -> None:
        self.next += self.interval


class StepCount:
    """A stop criterion: ``n`` more steps from the solver's current step count (benchmarks)."""

    name = "step count"

    def __init__(self, solver, n: int):
        self.solver, self.until = solver, solver.n_steps + n

    def should_stop(self, t: float) -> bool:
        return self.solver.n_steps >= self.until


@dataclass
class Callback:
    func: Callable[["Simulation", float, float], None]  # (simulation, t, the next step's dt; 0 at the end)
    schedule: object
    at_end: bool = True
    name: str = ""


class Simulation:
    """Runs a solver (see :class:`wallimpact.solvers.Solver`) from its current time to ``t_end``."""

    def __init__(self, solver, t_end: float, max_steps: int = 50_000_000, max_density_error: float = 0.2,
                 stability_hint: str = "", progress=None, checkpointer=None):
        self.solver = solver
        self.t_end = t_end
        self.max_steps = max_steps
        self.max_density_error = max_density_error
        self.stability_hint = stability_hint
        self.progress = progress
        self.callbacks: list[Callback] = []
        self.stop_criteria: list = []
        self.stopped_by: str | None = None
        self.checkpointer = checkpointer  # wallimpact.checkpoint.Checkpointer, or None

    def add_callback(self, func, schedule=None, at_end: bool = True, name: str = "") -> Callback:
        cb = Callback(func, schedule or EveryStep(), at_end, name or getattr(func, "__name__", ""))
        self.callbacks.append(cb)
        return cb

    def add_stop(self, criterion) -> None:
        """``criterion.should_stop(t) -> bool`` is asked before the callbacks of every step;
        ``criterion.name`` is what ``stopped_by`` says when it ends the run."""
        self.stop_criteria.append(criterion)

    @property
    def time(self) -> float:
        return self.solver.time

    def run(self) -> "Simulation":
        solver = self.solver
        first_step = solver.n_steps
        while True:
            t = solver.time
            done = t >= self.t_end * (1 - 1e-12)
            if not done:
                self._checkpoint_and_interrupts(t, solver.n_steps > first_step)
            if done:
                self.stopped_by = self.stopped_by or "run.t_end"
            dt = 0.0 if done else min(solver.stable_dt(), self.t_end - t)
            if not done and not (math.isfinite(dt) and dt > 1e-14):
                raise SimulationError(t, solver.n_steps, f"time step collapsed to {dt:.3g} s",
                                      "the flow has become singular; reduce the CFL number")
            if not done:
                for criterion in self.stop_criteria:
                    if criterion.should_stop(t):
                        done, dt, self.stopped_by = True, 0.0, criterion.name
                        break
            for cb in self.callbacks:
                if cb.schedule.due(t) or (done and cb.at_end):
                    cb.func(self, t, dt)
                    cb.schedule.fired()
            if done:
                break
            if solver.n_steps >= self.max_steps:
                raise SimulationError(t, solver.n_steps, f"run.max_steps = {self.max_steps} reached before "
                                      f"run.t_end = {self.t_end:g} s", "raise run.max_steps or lower run.t_end")
            solver.advance(dt)
            self.check_health()
            if self.progress is not None:
                self.progress.update(solver.time, solver.n_steps)
        return self

    def _checkpoint_and_interrupts(self, t: float, stepped: bool) -> None:
        """Write the checkpoint when it is due, or when an interrupt is pending (and this run has
        taken a step: there is something to keep); then honour the interrupt.  The pending signal
        is read once: one that arrives after that is honoured, with its checkpoint, a step later."""
        ck = self.checkpointer
        signum = interrupts.pending()
        try:
            if ck is not None and stepped and (signum is not None or ck.due()):
                ck.save()
            if signum is not None:
                raise interrupts.Interrupted(signum, t, self.solver.n_steps)
        except interrupts.Interrupted as exc:  # this one, or a second signal during the save
            # the checkpoint this run wrote or resumed from (a save cut short leaves the one before)
            exc.checkpoint = ck.path if ck is not None and ck.current else None
            if exc.time is None:
                exc.time, exc.step = t, self.solver.n_steps
            raise

    def check_health(self) -> None:
        """The blow-up check: raises SimulationError when the state is not finite or too compressed."""
        s = self.solver
        h = s.health()
        hint = self.stability_hint or "reduce the CFL number or raise fluid.c0"
        if h["n_nonfinite"]:
            raise SimulationError(s.time, s.n_steps, f"{h['n_nonfinite']} {h.get('what', 'elements')} have a "
                                  "non-finite state (position, velocity, density or volume fraction)",
                                  hint + " or check the scene")
        err = h["max_density_error"]
        if not err <= self.max_density_error:
            raise SimulationError(s.time, s.n_steps, f"max |rho/rho0 - 1| = {err:.3g} exceeds "
                                  f"run.max_density_error = {self.max_density_error:g}{_where(s)}", hint)


def _where(solver) -> str:
    """' at the <cell|particle> (x, y) = (..) m, rho/rho0 = .., <notes>': where the solver's
    liquid is furthest from rho0 (its worst_point; '' if it has no liquid)."""
    w = solver.worst_point()
    if not w:
        return ""
    notes = "".join(f", {n}" for n in w.get("notes", ()))
    return (f" at the {w['what']} (x, y) = ({w['x']:.4g}, {w['y']:.4g}) m, rho/rho0 = {w['ratio']:.3g}{notes}")
