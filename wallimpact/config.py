"""The configuration schema: every key, its type, default, unit and allowed range.

One entry point, :func:`resolve`, turns untrusted input (a YAML file read with
``yaml.safe_load``, ``--set`` overrides, CLI shortcuts) into an immutable,
validated :class:`Config`.  Anything unknown, of the wrong type or out of range
raises :class:`ConfigError` with one line naming the key, the value and what is
allowed; nothing else in the package validates input.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import solvers as _solvers


class ConfigError(ValueError):
    """Bad input: the message is one line naming the key, the value and what is allowed."""


@dataclass(frozen=True)
class Field:
    """One configuration key: its type, default, unit, range and meaning."""

    key: str
    kind: str  # "float", "int", "str", "bool", or a structured kind ("fluid_boxes", "polylines", "segments")
    default: Any
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False  # lo is exclusive
    choices: tuple = ()
    nullable: bool = False  # None means "derive it from the scene" (documented in doc)
    pattern: str | None = None

    def allowed(self) -> str:
        """Human description of the allowed values (used in error messages and the reference)."""
        if self.choices:
            text = "one of " + ", ".join(str(c) for c in self.choices)
        elif self.kind in ("float", "int"):
            lo = "-inf" if self.lo is None else f"{self.lo:g}"
            hi = "+inf" if self.hi is None else f"{self.hi:g}"
            text = f"a{'n integer' if self.kind == 'int' else ' number'} in {'(' if self.lo_open else '['}{lo}, {hi}]"
        elif self.kind == "str" and self.pattern:
            text = f"a string matching {self.pattern}"
        elif self.kind == "bool":
            text = "true or false"
        else:
            text = STRUCTURED_DOC.get(self.kind, self.kind)
        if self.nullable:
            text += " or null (derived from the scene)"
        return text


STRUCTURED_DOC = {
    "fluid_boxes": "a list of {box: [x0, y0, x1, y1], velocity: [u, v]} with x0 < x1, y0 < y1",
    "polylines": "a list of polylines, each a list of at least two [x, y] points",
    "segments": "a list of segments, each two [x, y] points",
}

SOLVERS = _solvers.NAMES
GUARD_KEYS = ("max_density_error", "max_steps")
# run keys a complete result does not depend on: left out of a case's hash (with the guards)
RUN_ONLY_KEYS = GUARD_KEYS + ("checkpoint_every",)

# Fidelity presets: resolution, sound speed and sampling named together.  Each is a set of
# dotted keys applied on top of the defaults and below everything the user gives explicitly.
# Their measured cost and error on the study scenes are in docs/study.md (section "Presets
# against the finest runs") and results/tradeoff/.  The quasi-static window is 10 h0/c0 (rounded up): the
# acoustic phase rings for several periods 4 h0/c0 of the block's depth, and at a reduced c0
# a shorter window lets it into the "quasi-static" peak (measured, alpha = 0, v0 = 4 m/s,
# c0 = 120 m/s: a 20 ms window gave SPH 63 kPa at t = 9 ms against the VOF solver's 32 kPa;
# a 40 ms window gives 23.6 and 23.2 kPa, both in the run-up phase).  probes.qs_window is the
# window of the raw ``quasi_static`` peak; the reports' default ``quasi_static_scaled`` uses at
# least 40 ms whatever the preset (report.QS_MIN_WINDOW_S: at c0 = 1400 m/s the collapse pulses
# of cavitated liquid last 5-20 ms).  Kept as they are, so that stored cases keep their hashes.
FIDELITY: dict[str, dict[str, Any]] = {
    # The paper's resolution and sound speed (section 2 and 3): days of CPU for Table 1.
    "paper": {"sph.d0": 0.005, "vof.dx": 0.01, "fluid.c0": 1400.0, "probes.spacing": 0.005,
              "probes.qs_window": 0.005, "run.sample_dt": 1e-4},
    # Half the paper's SPH resolution, the paper's VOF grid, c0 = 40 x the largest v0 (6 m/s).
    "standard": {"sph.d0": 0.01, "vof.dx": 0.01, "fluid.c0": 240.0, "probes.spacing": 0.005,
                 "probes.qs_window": 0.025, "run.sample_dt": 1e-4, "run.max_density_error": 0.5},
    # What make table1 runs: c0 = 20 x the largest v0, a quarter of the paper's SPH resolution.
    "fast": {"sph.d0": 0.02, "vof.dx": 0.02, "fluid.c0": 120.0, "probes.spacing": 0.01,
             "probes.qs_window": 0.04, "run.sample_dt": 2e-4, "run.max_density_error": 0.5},
    # Checks that a set-up runs end to end in seconds; its numbers are not results.
    "smoke": {"sph.d0": 0.04, "vof.dx": 0.04, "fluid.c0": 60.0, "probes.spacing": 0.02,
              "probes.qs_window": 0.1, "run.sample_dt": 5e-4, "run.max_density_error": 0.5},
}
FIDELITY_NAMES = tuple(FIDELITY)

# The schema. Defaults reproduce the paper (Viccione, Bovolin & Pugliese Carratelli), sections 2-4.
SCHEMA: dict[str, tuple[Field, ...]] = {
    "": (
        Field("name", "str", "wall_impact", "Name of the run; used in output file names.",
              pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"),
        Field("solver", "str", "sph", "Which solver runs the scene.", choices=SOLVERS),
        Field("fidelity", "str", "custom", "A named preset of resolution, sound speed and sampling "
              "(see FIDELITY and docs/study.md); keys given explicitly (in the file or by --set) "
              "override it; custom: no preset.", choices=("custom",) + tuple(FIDELITY_NAMES)),
    ),
    "scene": (
        Field("kind", "str", "wall_impact", "wall_impact: the paper's block against an inclined wall; "
              "custom: boxes, walls and probes given below.", choices=("wall_impact", "custom")),
        Field("angle_deg", "float", 0.0, "Wall inclination from the vertical, counterclockwise "
              "(> 0 leans back over the water, < 0 slopes away like a seawall).", "deg", -45.0, 45.0),
        Field("v0", "float", 2.0, "Initial horizontal velocity of the block, toward the wall.", "m/s", 0.0, 20.0),
        Field("length", "float", 4.0, "Block length (paper: 4.00 m).", "m", 0.0, 50.0, lo_open=True),
        Field("h0", "float", 0.5, "Block height (paper: 0.50 m).", "m", 0.0, 10.0, lo_open=True),
        Field("gap", "float", 0.02, "Horizontal distance between the block's front face and the wall where "
              "they are closest (the paper says only 'close').", "m", 0.0, 1.0),
        Field("gravity", "float", 9.81, "Gravitational acceleration, acting in -y.", "m/s^2", 0.0, 100.0),
        Field("wall_thickness", "float", 0.05, "Thickness of every rigid wall; the solid lies on the right "
              "of the polyline's direction.", "m", 0.0, 1.0, lo_open=True),
        Field("runup_factor", "float", 1.5, "Wall height = h0 + runup_factor * v0^2/(2 g) (the stagnation "
              "head with a margin for the jet); water above it overtops.", "", 0.0, 10.0),
        Field("wall_height", "float", None, "Vertical height of the struck wall.", "m", 0.0, 100.0,
              lo_open=True, nullable=True),
        Field("floor_behind", "float", None, "Floor length behind the block's rear face "
              "(default: how far the rear collapse travels back in run.t_end).", "m", 0.0, 100.0, nullable=True),
        Field("fluid", "fluid_boxes", (), "custom scenes: fluid rectangles with their initial velocity; "
              "the initial pressure is hydrostatic below each box's top."),
        Field("walls", "polylines", (), "custom scenes: rigid walls as polylines (solid on the right)."),
        Field("probes", "segments", (), "custom scenes: wall segments where pressure is sampled "
              "(fluid on the left of the segment's direction)."),
    ),
    "fluid": (
        Field("rho0", "float", 1000.0, "Reference density.", "kg/m^3", 1.0, 20000.0),
        Field("nu", "float", 1.0e-6, "Kinematic viscosity (water at 20 C).", "m^2/s", 0.0, 1.0),
        Field("c0", "float", 1400.0, "Reference speed of sound (paper: 1400 m/s).", "m/s", 0.1, 10000.0),
        Field("gamma", "float", 7.0, "Tait exponent.", "", 1.0, 10.0),
    ),
    "sph": (
        Field("d0", "float", 0.005, "Initial particle spacing (paper: 0.005 m).", "m", 1e-4, 1.0),
        Field("h_over_d0", "float", 1.3, "Smoothing length over spacing (paper: 1.3); support is 2h.",
              "", 1.0, 2.0),
        Field("delta", "float", 0.1, "delta-SPH density-diffusion coefficient (paper's xi).", "", 0.0, 1.0),
        Field("alpha", "float", 0.02, "Monaghan artificial viscosity coefficient (0: laminar only; "
              "with 0 the thin run-up jet goes unstable at c0 = 1400 m/s).", "", 0.0, 1.0),
        Field("cfl", "float", 0.25, "Acoustic Courant number: dt = cfl * h / (c0 + max|u|). The upper "
              "bound is the measured stability limit (a tank at rest: stable over 1.5 s at 0.8, its density "
              "error doubling at 0.9).", "", 0.0, 0.8, lo_open=True),
        Field("contact_fill", "float", 0.9, "Wall contact: while a particle's kernel sum is below 1, wall "
              "particles entering its support fill void instead of compressing it (fully so below this "
              "value, a linear ramp up to 1); 0 switches the correction off.", "", 0.0, 0.99),
        Field("wall_slip", "str", "no_slip", "The walls' velocity condition: no_slip (the dummy particles carry the "
              "mirrored fluid velocity, -u~: the paper's) or free_slip (only its normal part mirrored: no drag along a "
              "wall, from the laminar or the artificial viscosity).", choices=("no_slip", "free_slip")),
        Field("max_neighbours", "int", 64, "Neighbour-list width per particle (grown automatically).",
              "", 16, 1024),
    ),
    "vof": (
        Field("dx", "float", 0.01, "Cell size (paper's Flow3D runs: 0.01 m).", "m", 1e-4, 1.0),
        Field("cfl", "float", 0.5, "Courant number of the time step: dt = cfl * dx / (c0 + max|u|). The "
              "upper bound is the measured stability limit with the default damping (a tank at rest and a "
              "water hammer: stable over 2 s at 0.6; growing at 0.62, blown up within 60 steps at 0.68).",
              "", 0.0, 0.6, lo_open=True),
        Field("damping", "float", 0.1, "Acoustic damping: a bulk viscosity damping * c0 * dx on the "
              "velocity divergence of full cells (0: none; above 0.25 the explicit step is unstable "
              "at cfl = 0.5).", "", 0.0, 0.25),
        Field("pressure", "str", "explicit", "Time integration of the acoustic pressure: explicit (symplectic "
              "Euler, dt = cfl * dx / (c0 + max|u|)), split (split-explicit: the PLIC donor weights, advection and "
              "velocity extension once per advective step dt = min(substeps * cfl * dx / (c0 + max|u|), "
              "flow_cfl * dx / max|u|), the pressure gradient, mass fluxes and equation of state on the acoustic "
              "substeps of the explicit step; no air pockets) or implicit (a theta-scheme, the new pressure from "
              "a Helmholtz solve, dt = min(acoustic_cfl * dx / (c0 + max|u|), cfl * dx / max|u|); vof.damping unused). "
              "docs/solvers/vof.md compares them.", choices=("explicit", "split", "implicit")),
        Field("substeps", "int", 8, "vof.pressure = split: the most acoustic substeps per advective step (1: "
              "the explicit step's cost and nearly its results).", "", 1, 256),
        Field("flow_cfl", "float", 0.05, "vof.pressure = split: the largest flow Courant number max|u| dt / dx "
              "of the advective step: the interface moves at most this fraction of a cell while the substeps "
              "use the PLIC geometry of the step's start (a square carried diagonally keeps its shape within "
              "the explicit step's 3% at 0.05; 3.6% at 0.1).", "", 0.0, 0.5, lo_open=True),
        Field("acoustic_cfl", "float", 4.0, "vof.pressure = implicit: acoustic Courant number c0 dt / dx of "
              "the step (the flow Courant number stays below vof.cfl). The upper bound is the measured stability "
              "limit (paper scene, alpha = 0, v0 = 4 m/s, dx = 0.02 m, c0 = 1400 m/s, theta = 0.5, against the "
              "explicit step: peak force +6% / +2%, impulse +10% / +19% at 2 / 4; at 6 the run completes with an "
              "impulse 7 x too large and compressions of 0.54, at 8 it blows up).", "", 0.0, 4.0, lo_open=True),
        Field("theta", "float", 0.5, "vof.pressure = implicit: time weight of the new pressure and velocity "
              "in the acoustic step (0.5: Crank-Nicolson, second order and without acoustic damping; 1: "
              "backward Euler, first order, damping sound waves of period below ~2 pi dt).", "", 0.5, 1.0),
        Field("solver_rtol", "float", 1e-6, "vof.pressure = implicit: relative residual of the conjugate-"
              "gradient pressure solve.", "", 1e-14, 1e-2),
        Field("tension", "float", 1.0e5, "Largest tension (negative gauge pressure) the liquid holds "
              "inside the liquid before it cavitates into void at p = 0 (1e5: water under one "
              "atmosphere; 0: no tension). Free-surface cells never hold tension.", "Pa", 0.0, 1.0e9),
    ),
    "air": (
        Field("model", "str", "auto", "Trapped air: none (every void at p = 0), adiabatic (a void the liquid seals "
              "off from the open air is an adiabatic pocket, p = p_atm ((V_atm/V)^gamma - 1), applied as the "
              "liquid's free-surface pressure and felt by the wall inside it), or auto (adiabatic in a scene that "
              "can trap air: a custom scene, or the paper's scene at alpha > 0; none at alpha <= 0, where the "
              "liquid seals nothing, and with the VOF solver's semi-implicit or split pressure).",
              choices=("none", "adiabatic", "auto")),
        Field("p_atm", "float", 101325.0, "The atmospheric pressure the air is sealed at.", "Pa", 1.0, 1.0e7),
        Field("gamma", "float", 1.4, "Adiabatic exponent of the air (1: isothermal).", "", 1.0, 2.0),
    ),
    "run": (
        Field("t_end", "float", 0.3, "Simulated time.", "s", 0.0, 100.0, lo_open=True),
        Field("sample_dt", "float", 1.0e-4, "Interval of the stored wall-pressure samples "
              "(max, mean and instantaneous value over each interval; peaks use every step).", "s",
              1e-7, 1.0),
        Field("snapshot_dt", "float", 0.0, "Interval of field snapshots (0: none).", "s", 0.0, 100.0),
        Field("max_density_error", "float", 0.2, "Blow-up guard: max |rho/rho0 - 1| before the run is stopped.",
              "", 0.0, 1.0, lo_open=True),
        Field("max_steps", "int", 50_000_000, "Hard cap on the number of time steps.", "", 1, 10**10),
        Field("checkpoint_every", "float", 600.0, "Wall-clock interval of the case's restart file, <case>.<hash>.ckpt "
              "beside its result, also written when the run is interrupted; a run of the same case and code "
              "that finds one goes on from it (0: no restart file).", "s", 0.0, 1.0e6),
        Field("stop_fraction", "float", 0.0, "End-time rule: stop before run.t_end once the "
              "quasi-static wall force (running median over probes.qs_window) has stayed below this "
              "fraction of its maximum for run.stop_hold seconds (0: always run to run.t_end).", "",
              0.0, 1.0),
        Field("stop_hold", "float", 0.05, "End-time rule: how long the quasi-static force must stay "
              "below run.stop_fraction of its maximum (at least probes.qs_window).", "s", 0.0, 100.0),
        Field("stop_after_contact", "float", 0.0, "Impact stage: stop this many h0/v0 after first contact "
              "(the wall force first above 1% of rho0 v0^2 h0), run.t_end being the cap; the impact_stage "
              "peak needs its stage and half its window, peaks.IMPACT_T + IMPACT_K/2 = 0.75 (0: always run to "
              "run.t_end; scene.kind wall_impact only).", "", 0.0, 100.0),
    ),
    "probes": (
        Field("spacing", "float", None, "Spacing of wall pressure points along the wall "
              "(default: the solver's own: sph.d0 for SPH, at most sph.d0; vof.dx / 2 for VOF).", "m", 1e-4, 1.0,
              nullable=True),
        Field("qs_window", "float", 0.005, "Quasi-static peak: length of the centred running median "
              "applied to each point's pressure before taking the max (more than twice the "
              "acoustic phase, ~h0/c0).", "s", 0.0, 10.0),
        Field("dry_fraction", "float", 0.1, "A wall point reads 0 Pa while the kernel-weighted liquid "
              "fraction around it is below this.", "", 0.0, 1.0),
    ),
}


# Keys added to the schema after results were stored, with the value that reproduces the results
# of before: at that value a key is left out of a case's hash, so stored results stay valid.
HASH_NEUTRAL = {("run", "stop_after_contact"): 0.0, ("sph", "wall_slip"): "no_slip"}

# VOF keys that only one time integration of the pressure reads: they are left out of the hash
# of a case that uses another one (with vof.pressure itself for the explicit step), so results
# stored before a key existed remain valid.
IMPLICIT_ONLY = ("acoustic_cfl", "theta", "solver_rtol")
SPLIT_ONLY = ("substeps", "flow_cfl")
UNUSED_BY = {"explicit": ("pressure",) + IMPLICIT_ONLY + SPLIT_ONLY, "implicit": SPLIT_ONLY, "split": IMPLICIT_ONLY}


def _section_dataclass_repr(section: str, values: dict) -> str:
    inner = ", ".join(f"{k}={v!r}" for k, v in values.items())
    return f"{section}({inner})"


class Section:
    """An immutable, attribute-access view of one validated config section."""

    __slots__ = ("_name", "_values")

    def __init__(self, name: str, values: dict):
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_values", dict(values))

    def __getattr__(self, key: str):
        try:
            return self._values[key]
        except KeyError:
            raise AttributeError(f"{self._name}.{key}") from None

    def __setattr__(self, key, value):
        raise AttributeError("config sections are immutable")

    def as_dict(self) -> dict:
        return copy.deepcopy(self._values)

    def __repr__(self):
        return _section_dataclass_repr(self._name, self._values)


@dataclass(frozen=True)
class Config:
    """A validated, immutable configuration.  Build it with :func:`resolve`."""

    name: str
    solver: str
    scene: Section
    fluid: Section
    sph: Section
    vof: Section
    air: Section
    run: Section
    probes: Section
    _tree: dict = field(repr=False, compare=False)
    notes: tuple = field(default=(), repr=False, compare=False)  # what resolving decided, for the user

    def as_dict(self) -> dict:
        """The full resolved configuration as plain Python (lists, not tuples)."""
        return _to_plain(copy.deepcopy(self._tree))

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.as_dict(), sort_keys=False)

    def hash(self) -> str:
        """sha256 (first 16 hex digits) of the canonical JSON of what this case's result depends on.

        The section of the solver that does not run is left out (changing a VOF setting does
        not invalidate an SPH result), so are the blow-up guards (raising
        run.max_density_error reruns only the cases it stopped) and run.checkpoint_every, and derived defaults are
        filled in first (a null probes.spacing is sph.d0), so equal results have equal hashes.
        """
        tree = self.as_dict()
        tree.pop("fidelity", None)  # a preset's name: its values are in the tree
        for guard in RUN_ONLY_KEYS:  # they stop or checkpoint a run: a complete result does not depend on them
            tree["run"].pop(guard, None)
        tree["probes"]["spacing"] = _solvers.probe_spacing(tree)
        for (section, key), neutral in HASH_NEUTRAL.items():
            if tree.get(section, {}).get(key, neutral) == neutral:
                tree.get(section, {}).pop(key, None)
        for solver in SOLVERS:
            if solver != tree["solver"]:
                tree.pop(solver, None)
        if not air_active(tree):  # no pocket can seal: the results are those of no air model
            tree.pop("air", None)
        vof = tree.get("vof")
        if vof is not None:
            for key in UNUSED_BY[vof.get("pressure", "explicit")]:  # unused by this case's time integration
                vof.pop(key, None)
        text = json.dumps(tree, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def replace(self, **dotted: Any) -> "Config":
        """A new validated config with dotted keys replaced, e.g. ``replace(**{"sph.d0": 0.01})``."""
        tree = self.as_dict()
        for key, value in dotted.items():
            _set_dotted(tree, key, value)
        return resolve(tree)


def air_active(tree: dict) -> bool:
    """Whether the air model acts in a resolved config tree: adiabatic, or auto in a scene that
    can trap air (a custom scene, or the paper's scene with the wall leaning over the block)."""
    model = tree.get("air", {}).get("model", "auto")
    if model == "none":
        return False
    if model == "adiabatic":
        return True
    if tree.get("solver") == "vof" and tree.get("vof", {}).get("pressure") in ("implicit", "split"):
        return False  # the semi-implicit and split steps have no pockets (auto means none there)
    sc = tree["scene"]
    return sc["kind"] == "custom" or sc["angle_deg"] > 0


def _to_plain(value):
    if isinstance(value, dict):
        return {k: _to_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_plain(v) for v in value]
    return value


def defaults() -> dict:
    """The default configuration tree (plain dicts)."""
    tree: dict = {}
    for section, fields in SCHEMA.items():
        target = tree if section == "" else tree.setdefault(section, {})
        for f in fields:
            target[f.key] = _to_plain(copy.deepcopy(f.default))
    return tree


def _fmt(value) -> str:
    text = repr(value) if isinstance(value, str) else json.dumps(_to_plain(value)) if isinstance(
        value, (list, tuple, dict)) else str(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _fail(key: str, value, allowed: str):
    raise ConfigError(f"{key}: {_fmt(value)} is not allowed; expected {allowed}")


def _number(key: str, value, f: Field) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(key, value, f.allowed())
    value = float(value)
    if not math.isfinite(value):
        _fail(key, value, f.allowed())
    return value


def _check_value(key: str, value, f: Field):
    if value is EMPTY:
        if f.nullable:
            return None
        raise ConfigError(f"{key}: an empty value is not allowed; expected {f.allowed()}")
    if value is None:
        if f.nullable:
            return None
        _fail(key, value, f.allowed())
    if f.kind in ("float", "int"):
        number = _number(key, value, f)
        if f.kind == "int":
            if number != int(number):
                _fail(key, value, f.allowed())
            number = int(number)
        too_low = f.lo is not None and (number <= f.lo if f.lo_open else number < f.lo)
        too_high = f.hi is not None and number > f.hi
        if too_low or too_high:
            _fail(key, value, f.allowed())
        return number
    if f.kind == "str":
        if not isinstance(value, str):
            _fail(key, value, f.allowed())
        if f.choices and value not in f.choices:
            _fail(key, value, f.allowed())
        if f.pattern and not re.match(f.pattern, value):
            _fail(key, value, f.allowed())
        return value
    if f.kind == "bool":
        if not isinstance(value, bool):
            _fail(key, value, f.allowed())
        return value
    if f.kind == "fluid_boxes":
        return _check_fluid_boxes(key, value, f)
    if f.kind == "polylines":
        return _check_polylines(key, value, f, min_points=2, exact=None)
    if f.kind == "segments":
        return _check_polylines(key, value, f, min_points=2, exact=2)
    raise AssertionError(f.kind)


def _point(key: str, value, f: Field) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        _fail(key, value, "an [x, y] pair of numbers")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)) \
                or abs(float(v)) > 1e4:
            _fail(key, value, "an [x, y] pair of finite numbers within +-1e4 m")
        out.append(float(v))
    return tuple(out)


def _check_polylines(key, value, f, min_points, exact):
    if not isinstance(value, (list, tuple)):
        _fail(key, value, f.allowed())
    lines = []
    for i, line in enumerate(value):
        k = f"{key}[{i}]"
        if not isinstance(line, (list, tuple)) or len(line) < min_points or (exact and len(line) != exact):
            _fail(k, line, f.allowed())
        pts = tuple(_point(f"{k}[{j}]", p, f) for j, p in enumerate(line))
        for j in range(len(pts) - 1):
            if math.dist(pts[j], pts[j + 1]) < 1e-9:
                _fail(f"{k}[{j + 1}]", list(pts[j + 1]), "a point distinct from the previous one")
        lines.append(pts)
    return tuple(lines)


def _check_fluid_boxes(key, value, f):
    if not isinstance(value, (list, tuple)):
        _fail(key, value, f.allowed())
    boxes = []
    for i, item in enumerate(value):
        k = f"{key}[{i}]"
        if not isinstance(item, dict):
            _fail(k, item, f.allowed())
        unknown = set(item) - {"box", "velocity"}
        if unknown:
            u = sorted(unknown)[0]
            _fail(f"{k}.{u}", item[u], "only the keys box and velocity")
        box = item.get("box")
        if not isinstance(box, (list, tuple)) or len(box) != 4:
            _fail(f"{k}.box", box, "[x0, y0, x1, y1] with x0 < x1 and y0 < y1")
        x0, y0 = _point(f"{k}.box", box[:2], f)
        x1, y1 = _point(f"{k}.box", box[2:], f)
        if not (x0 < x1 and y0 < y1):
            _fail(f"{k}.box", box, "[x0, y0, x1, y1] with x0 < x1 and y0 < y1")
        vel = _point(f"{k}.velocity", item.get("velocity", [0.0, 0.0]), f)
        if max(abs(vel[0]), abs(vel[1])) > 100.0:
            _fail(f"{k}.velocity", list(vel), "components within +-100 m/s")
        boxes.append({"box": (x0, y0, x1, y1), "velocity": vel})
    return tuple(boxes)


def _set_dotted(tree: dict, key: str, value):
    parts = key.split(".")
    if len(parts) == 1:
        tree[parts[0]] = value
    elif len(parts) == 2:
        section = tree.setdefault(parts[0], {})
        if not isinstance(section, dict):
            raise ConfigError(f"{parts[0]}: {_fmt(section)} is not allowed; expected a mapping of keys")
        section[parts[1]] = value
    else:
        raise ConfigError(f"{key}: is not a config key; expected section.key or key")


class Loader(yaml.SafeLoader):
    """PyYAML's safe loader with two fixes for config files.

    * Numbers in every YAML spelling: PyYAML resolves floats by YAML 1.1, which needs a dot and a
      signed exponent, so ``1e-4``, ``1e+09`` and ``1.0e9`` would be strings; here they are the
      floats of YAML 1.2's core schema.
    * A key given twice in one mapping is an error naming both lines (PyYAML keeps the last one).
    """

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            line = key_node.start_mark.line + 1
            try:
                if key in seen:
                    raise DuplicateKey(key, seen[key], line)
                seen[key] = line
            except TypeError:  # an unhashable key: construct_mapping below reports it
                pass
        return super().construct_mapping(node, deep=deep)


class DuplicateKey(yaml.YAMLError):
    def __init__(self, key, first: int, second: int):
        self.key, self.first, self.second = key, first, second
        super().__init__(f"{key}: given twice, at lines {first} and {second}")


# YAML 1.2 core-schema floats (a dot or an exponent, the exponent's sign optional); integers keep
# the int resolver, which comes first for digits.
Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+\.[0-9]*|\.[0-9]+|[0-9]+)(?:[eE][-+]?[0-9]+)?$|^[-+]?[0-9]+[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def yaml_load(text: str):
    """Parse YAML text with :class:`Loader` (safe: plain data only)."""
    return yaml.load(text, Loader=Loader)  # noqa: S506 - Loader is a SafeLoader


EMPTY = object()  # ``--set key=`` with nothing after the '='


def parse_set(assignment: str) -> tuple[str, Any]:
    """Parse one ``--set section.key=value``; the value is read as a YAML scalar or list (safe loader)."""
    if "=" not in assignment:
        raise ConfigError(f"--set: {assignment!r} is not allowed; expected section.key=value")
    key, text = assignment.split("=", 1)
    key = key.strip()
    if text.strip() == "":
        return key, EMPTY
    try:
        value = yaml_load(text)
    except yaml.YAMLError:
        raise ConfigError(f"{key}: {text!r} is not allowed; expected a YAML value") from None
    return key, value


def load_yaml(path: str | Path, label: str = "--config") -> dict:
    """Read a YAML config file with the safe loader; the top level must be a mapping.  ``label``
    names the file in messages (the option or argument it came from)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"{label}: {str(path)!r} cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{label}: {str(path)!r} is not a text file; expected a YAML config") from None
    try:
        data = yaml_load(text)
    except DuplicateKey as exc:
        raise ConfigError(f"{label}: {str(path)!r}: key {exc.key!r} is given twice, at lines {exc.first} and "
                          f"{exc.second}; expected each key once") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise ConfigError(f"{label}: {str(path)!r} is not valid YAML{where}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{label}: {str(path)!r} holds a {type(data).__name__}; expected a mapping of keys")
    return data


# Scene keys read only by scene.kind = wall_impact (the paper's block and wall).
WALL_IMPACT_ONLY = ("angle_deg", "v0", "length", "h0", "gap", "runup_factor", "wall_height", "floor_behind")

# Keys a file may carry that are not part of one run's config (read by other commands).
EXTRA_TOP_LEVEL = ("sweep",)


def resolve(tree: dict | None = None, overrides: dict[str, Any] | None = None) -> Config:
    """Validate ``tree`` (from YAML) plus dotted ``overrides`` (the command line) on top of the
    defaults.

    Precedence, lowest first, so that what a user types last wins: the defaults; the preset the
    file names (``fidelity:``); the file's own keys; a preset given on the command line
    (``--fidelity``, or ``fidelity`` in ``overrides``); every other override (``--set`` and the
    shortcut options).  The file keys a command-line preset replaced are listed in the config's
    ``notes``.
    """
    tree = copy.deepcopy(tree or {})
    for key in EXTRA_TOP_LEVEL:
        tree.pop(key, None)
    overrides = dict(overrides or {})
    fields_by_section = {s: {f.key: f for f in fs} for s, fs in SCHEMA.items()}
    cli_fidelity = overrides.pop("fidelity", None)
    if cli_fidelity is not None:
        cli_fidelity = _check_value("fidelity", cli_fidelity, fields_by_section[""]["fidelity"])
    notes = []
    merged = defaults()
    fidelity = tree.get("fidelity", "custom")
    if fidelity != "custom":
        fidelity = _check_value("fidelity", fidelity, fields_by_section[""]["fidelity"])
        for key, value in FIDELITY[fidelity].items():
            _set_dotted(merged, key, value)
    if cli_fidelity is not None:  # above the file's keys, below the other overrides
        tree["fidelity"] = cli_fidelity
        if cli_fidelity != "custom":
            for key, value in FIDELITY[cli_fidelity].items():
                section, name = key.split(".")
                given = tree.get(section, {}) if isinstance(tree.get(section), dict) else {}
                if name in given and given[name] != value:
                    notes.append(f"--fidelity {cli_fidelity} sets {key} = {value:g} over the file's "
                                 f"{_fmt(given[name])}")
                _set_dotted(tree, key, value)
    for key, value in overrides.items():
        _set_dotted(tree, key, value)
    for key, value in tree.items():
        if key in fields_by_section[""]:
            merged[key] = _check_value(key, value, fields_by_section[""][key])
        elif key in SCHEMA:
            if not isinstance(value, dict):
                _fail(key, value, "a mapping of keys")
            for sub, subvalue in value.items():
                if sub not in fields_by_section[key]:
                    known = ", ".join(fields_by_section[key])
                    raise ConfigError(f"{key}.{sub}: is not a config key; allowed keys in {key}: {known}")
                merged[key][sub] = _check_value(f"{key}.{sub}", subvalue, fields_by_section[key][sub])
        else:
            known = ", ".join([k for k in fields_by_section[""]] + [k for k in SCHEMA if k])
            raise ConfigError(f"{key}: is not a config key; allowed top-level keys: {known}")
    # Normalise defaults through the same checks so types are uniform.
    for section, fields in SCHEMA.items():
        target = merged if section == "" else merged[section]
        for f in fields:
            name = f.key if section == "" else f"{section}.{f.key}"
            target[f.key] = _check_value(name, target[f.key], f)
    _check_cross(merged)
    frozen = {s: Section(s, merged[s]) for s in SCHEMA if s}
    return Config(name=merged["name"], solver=merged["solver"], _tree=merged, notes=tuple(notes), **frozen)


def _check_cross(m: dict):
    """Constraints between keys."""
    scene = m["scene"]
    if scene["kind"] == "custom":
        for f in SCHEMA["scene"]:
            if f.key in WALL_IMPACT_ONLY and scene[f.key] != f.default:
                _fail(f"scene.{f.key}", scene[f.key], f"the default ({_fmt(f.default)}) when scene.kind is custom: "
                      "it sizes the paper's block and wall, which a custom scene gives in scene.fluid and scene.walls")
        if not scene["fluid"]:
            _fail("scene.fluid", [], "at least one fluid box when scene.kind is custom")
        if not scene["probes"]:
            _fail("scene.probes", [], "at least one probe segment when scene.kind is custom")
    else:
        for key in ("fluid", "walls", "probes"):
            if scene[key]:
                _fail(f"scene.{key}", scene[key], "an empty list unless scene.kind is custom")
    if m["run"]["sample_dt"] > m["run"]["t_end"]:
        _fail("run.sample_dt", m["run"]["sample_dt"], f"at most run.t_end = {m['run']['t_end']:g} s")
    if m["air"]["model"] == "adiabatic" and m["solver"] == "vof" and m["vof"]["pressure"] in ("implicit", "split"):
        _fail("air.model", m["air"]["model"], f"none or auto with vof.pressure = {m['vof']['pressure']} (only the "
              "explicit step has air pockets: a pocket's pressure held over the split step's substeps lags its "
              "surface and tears it; use vof.pressure = explicit)")
    if m["run"]["stop_after_contact"] > 0 and (scene["kind"] != "wall_impact" or not scene["v0"] > 0):
        _fail("run.stop_after_contact", m["run"]["stop_after_contact"],
              "0 unless scene.kind is wall_impact with scene.v0 > 0 (it is measured in h0/v0)")
    if 0 < m["run"]["stop_fraction"] and m["run"]["stop_hold"] < m["probes"]["qs_window"]:
        _fail("run.stop_hold", m["run"]["stop_hold"],
              f"at least probes.qs_window = {m['probes']['qs_window']:g} s when run.stop_fraction > 0")
    spacing = m["probes"]["spacing"]
    spec = _solvers.SPECS[m["solver"]]
    limit = spec.max_probe_spacing(m)
    if spacing is not None and limit is not None and spacing > limit * 1.0000001:
        _fail("probes.spacing", spacing, f"at most {spec.resolution_key} = {limit:g} m")


def load(path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> Config:
    """Load a YAML file (or the defaults) and apply dotted overrides."""
    tree = load_yaml(path) if path is not None else {}
    return resolve(tree, overrides)


def defaults_yaml() -> str:
    """The default configuration as commented YAML (configs/default.yaml is this text)."""
    lines = ["# wallimpact default configuration: every key, its default, unit and allowed values.",
             "# Generated by `wallimpact defaults`; tests/test_config.py checks it is current.", ""]

    def emit(f: Field, indent: str):
        unit = f" [{f.unit}]" if f.unit else ""
        lines.append(f"{indent}# {f.doc}{unit} Allowed: {f.allowed()}.")
        value = yaml.safe_dump({f.key: _to_plain(f.default)}, default_flow_style=True).strip()
        lines.append(f"{indent}{value[1:-1] if value.startswith('{') else value}")

    for section, fields in SCHEMA.items():
        if section == "":
            for f in fields:
                emit(f, "")
            lines.append("")
            continue
        lines.append(f"{section}:")
        for f in fields:
            emit(f, "  ")
        lines.append("")
    return "\n".join(lines)


def reference_markdown() -> str:
    """The config reference as a Markdown table (docs/configuration.md's copy is checked by a test)."""
    rows = ["| key | default | unit | allowed | meaning |", "|---|---|---|---|---|"]
    for section, fields in SCHEMA.items():
        for f in fields:
            key = f.key if section == "" else f"{section}.{f.key}"
            default = json.dumps(_to_plain(f.default))
            allowed = f.allowed().replace("|", "\\|")
            rows.append(f"| `{key}` | `{default}` | {f.unit or '-'} | {allowed} | {f.doc.replace('|', '/')} |")
    return "\n".join(rows) + "\n"
