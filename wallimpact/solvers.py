"""The solver registry: the interface every solver offers, and one spec per solver.

The CLI's choices, the config's solver names, the run loop, the reports, the study, the field
readers and the parametrised tests all read :data:`SPECS`; nothing else in the package names a
solver.  A new solver is a subpackage with a class that satisfies :class:`Solver` and one
:class:`SolverSpec` here.

This module imports neither NumPy-heavy solver code nor the config module at import time:
``spec.solver_class()`` imports the solver's driver (and so compiles or loads its kernels)
only when a run needs it.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Solver(Protocol):
    """What the run loop (:class:`wallimpact.simulation.Simulation`) needs of a solver.

    Built by ``cls(scene, fluid, section, probes)``: the scene geometry, the ``fluid`` config
    section, the solver's own config section, and the probe points it must report pressure at.
    It knows nothing of files, schedules, stop criteria or sweeps.
    """

    name: str
    element_name: str  # the summary key of its element count: n_particles, n_cells
    time: float  # simulated time [s]
    n_steps: int
    timers: dict  # wall seconds spent per part of the step

    @property
    def n_elements(self) -> int: ...

    def stable_dt(self) -> float:
        """The largest stable time step [s] at the current state."""

    def advance(self, dt: float) -> None:
        """One time step of length dt [s]."""

    def wall_pressure(self) -> np.ndarray:
        """Pressure [Pa] at every probe point at the current state."""

    def diagnostics(self) -> dict:
        """mass, kinetic_energy, max_density_error, escaped_mass_fraction, n_in_walls."""

    def health(self) -> dict:
        """What the run loop's blow-up check reads after every step: max_density_error (max
        |rho/rho0 - 1| of the liquid, NaN if not finite) and n_nonfinite (elements whose state
        is not finite)."""

    def worst_point(self) -> dict:
        """Where the liquid's |rho/rho0 - 1| is largest, for the blow-up message: x, y [m], ratio
        (rho/rho0), what ("cell", "particle") and notes (short phrases: a cut cell, a wall)."""

    def snapshot(self) -> dict[str, np.ndarray]:
        """The fields to store at a snapshot instant (float32 arrays)."""

    def wall_geometry(self) -> dict[str, np.ndarray]:
        """Points x, y outlining the walls as the solver sees them (for the field plots)."""


@dataclass(frozen=True)
class SolverSpec:
    """Everything outside a solver needs to know about it."""

    name: str  # the config's solver name
    title: str  # in plots and messages
    driver: str  # "module:Class" of the driver, imported on demand
    resolution_key: str  # the dotted config key of its resolution
    resolution_name: str  # its symbol in tables and plots
    element_name: str  # the summary key of its element count
    element_word: str  # what an element is, in messages
    paper_counterpart: str  # the paper's method it is the counterpart of (a column of Table 1)
    snapshot_layout: str  # "particles" (1D arrays x, y, ...) or "grid" (2D images on xc, yc)
    default_probe_spacing: Callable[[dict], float]  # from the resolved config tree
    max_probe_spacing: Callable[[dict], float | None]  # None: no limit
    stability_keys: tuple[str, ...]  # what to change when a run blows up (for the message)
    line_style: str  # Figure 7 and the study's plots
    marker: str

    def solver_class(self):
        module, cls = self.driver.split(":")
        return getattr(importlib.import_module(module), cls)

    def resolution(self, tree: dict) -> float:
        section, key = self.resolution_key.split(".")
        return float(tree[section][key])

    def build(self, scene, config, probes) -> Solver:
        """The solver for a resolved config: it sees the fluid section, its own section, and the air
        section where the air model acts (config.air_active)."""
        from .config import air_active
        air = config.air if air_active(config.as_dict()) else None
        return self.solver_class()(scene, config.fluid, getattr(config, self.name), probes, air=air)


SPECS: dict[str, SolverSpec] = {
    "sph": SolverSpec(
        name="sph", title="WCSPH", driver="wallimpact.sph.solver:SPHSolver",
        resolution_key="sph.d0", resolution_name="d0", element_name="n_particles", element_word="particles",
        paper_counterpart="SPH", snapshot_layout="particles",
        # A wall point reads the kernel sum around it: points no farther apart than the particles.
        default_probe_spacing=lambda tree: float(tree["sph"]["d0"]),
        max_probe_spacing=lambda tree: float(tree["sph"]["d0"]),
        stability_keys=("sph.cfl", "fluid.c0"), line_style="-", marker="o"),
    "vof": SolverSpec(
        name="vof", title="VOF", driver="wallimpact.vof.solver:VOFSolver",
        resolution_key="vof.dx", resolution_name="dx", element_name="n_cells", element_word="cells",
        paper_counterpart="Flow3D", snapshot_layout="grid",
        # A wall point interpolates the cells half a cell off the wall: two points a cell.
        default_probe_spacing=lambda tree: 0.5 * float(tree["vof"]["dx"]),
        max_probe_spacing=lambda tree: None,
        stability_keys=("vof.cfl", "fluid.c0"), line_style="--", marker="s"),
}
NAMES: tuple[str, ...] = tuple(SPECS)


def get(name: str) -> SolverSpec:
    try:
        return SPECS[name]
    except KeyError:
        raise ValueError(f"solver: {name!r} is not allowed; expected one of {', '.join(NAMES)}") from None


def probe_spacing(tree: dict) -> float:
    """The probe spacing of a resolved config tree: probes.spacing, or the solver's default."""
    spacing = tree["probes"]["spacing"]
    return float(spacing) if spacing is not None else SPECS[tree["solver"]].default_probe_spacing(tree)


def counterpart(name: str) -> str:
    return SPECS[name].paper_counterpart


def by_counterpart() -> dict[str, str]:
    return {s.paper_counterpart: s.name for s in SPECS.values()}


def describe() -> list[dict[str, Any]]:
    """The registry as plain rows (for docs and ``wallimpact info``)."""
    return [{"name": s.name, "title": s.title, "resolution": s.resolution_key, "elements": s.element_word,
             "paper_counterpart": s.paper_counterpart} for s in SPECS.values()]
