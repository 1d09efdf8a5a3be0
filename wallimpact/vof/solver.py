"""The finite-volume VOF solver's driver: grid and cut-cell geometry from the scene, one
explicit acoustic step, wall probes.

Model
-----
* Uniform Cartesian grid of square cells (``vof.dx``), staggered (MAC) velocities, covering
  ``scene.bounds`` (snapped to multiples of dx, so that a wall foot at the origin, a floor at
  y = 0 or a box edge on a multiple of dx fall on grid lines).  Beyond the domain edges is
  void: liquid leaves through them (counted in ``diagnostics()['escaped_mass_fraction']`` as a mass
  fraction) and never comes in.
* Obstacles by fractional areas and volumes (FAVOR, Hirt & Sicilian 1985): each cell's open
  area fraction and each face's open length fraction are computed exactly from the solid
  polygons of the walls (Sutherland-Hodgman clipping; segment/polygon intersection).  A
  face blocked on either side carries no flux.  Small cut cells: each cell's *capacity*
  (what its liquid mass and F refer to) is ``max(V, sum of its face fractions / 4)``, which
  keeps the explicit acoustic step of a sliver cell as stable as that of a full cell (the
  classic small-cell problem); it enlarges only cells cut to less than a quarter of their
  faces' mean opening, and it changes smoothly with the wall's position and angle.
* Single phase, void at p = 0.  The conserved variable is the liquid mass M of every cell.
  It is transported by direction-split geometric fluxes (PLIC with Youngs normals, line
  geometry of Scardovelli & Zaleski 2000; the sweep order alternates every step, as in
  Weymouth & Yue 2010): the volume a face sweeps is the PLIC liquid area of the donor's strip,
  and the mass flux is that volume times the donor's density, so M is conserved to round-off.
  The volume fraction follows from the mass: F = min(1, M / (rho0 V)), because liquid at
  p = 0 has the density rho0.  So F is in [0, 1] by construction and no mass is ever clipped;
  a cell offered more liquid than it holds at rho0 is full and compressed instead.  (Unlike
  Weymouth & Yue, F is not advected separately with a dilatation term: under acoustic
  compression that term made F and M disagree in interface cells.)
* Acoustic compressibility, explicit: a full cell holds rho = M / V and
  p = c0^2 (rho - rho0) >= 0; any other cell is at the void's p = 0.  The liquid cannot hold
  tension: a full cell that expands below rho0 opens void (cavitation at p = 0).  A trapped
  void (at alpha > 0 between the block, the floor and the overhanging wall) is therefore a
  cavity at p = 0, with no gas in it: it implodes, and the closing jets give short local
  pressure spikes that a real air pocket would cushion.
* Momentum on the faces: pressure gradient over rho0 (the acoustic approximation), gravity,
  limited second-order upwind advection, laminar viscosity nu, and an acoustic damping
  ``vof.damping * rho0 c0 dx * div(u)`` added to the pressure of full cells (zero in uniform
  compression: Joukowsky plateaus and hydrostatics are untouched).  Cells with F >= 1/2 carry
  their pressure (0 unless full); from a full cell the free surface next to a cell with
  F < 1/2 is placed (F_l - 1/2 + F_v) dx away (ghost fluid), which is exact for a level
  surface and continuous when F_v crosses 1/2.  Faces with no such neighbour are ballistic,
  except next to the liquid, where the velocity is extended from the liquid faces.
* Symplectic Euler step: velocities from the pressure at t^n, then the mass transport with
  the new velocities, then the equation of state.  (``vof.pressure: implicit`` replaces the
  pressure of the momentum update by a theta-weighted one from a Helmholtz solve, see
  :mod:`wallimpact.vof.pressure`; everything else is the same.)  dt = cfl dx / (c0 + max|u|) (and the
  viscous limit dx^2/(4 nu)); the explicit acoustic update is stable for cfl <= 1/sqrt(2).
* ``vof.pressure: split`` (:meth:`VOFSolver._split_step`, :mod:`wallimpact.vof.kernels.acoustic`):
  split-explicit, the slow momentum terms and the donors' PLIC weights once per advective step of
  up to ``vof.substeps`` explicit steps (and a flow Courant number of at most ``vof.flow_cfl``), the
  pressure gradient, every face's mass flux and the equation of state on each acoustic substep.

Wall pressure: at each probe point, the cells around the point 0.5 dx along the normal
(bilinear weights; only open cells not behind the wall line), each liquid cell's pressure
carried hydrostatically to the wall point; 0 where the stencil is dry.

The step loop
-------------
Each step calls the Numba kernels of :mod:`wallimpact.vof.kernels`: damped pressure and
momentum (face velocities and codes), velocity extension (u and v), two sweeps each followed
by the volume fractions, the equation of state.  They visit only an active region around the
liquid, one range of j per row i of cells (the liquid occupies a fraction of the domain: at
dx = 0.01 m in the paper scene 20,000 of 76,540 cells at the start, 25,000 at t = 0.1 s, when
its bounding box has grown to 63,000 by the jet up the wall); see :meth:`VOFSolver.advance` for
the invariant that keeps everything outside the region correct.  Every kernel is
``@njit(parallel=True)`` with ``prange`` over blocks of rows i of about equal work, one per
thread (``kernels.balanced_split``, every step; threads: ``numba.set_num_threads``);
none has a race (each loop writes only its own face or cell; the flux limiter and the
held-flag update go through work arrays; reductions through per-row arrays reduced in
order), so the results do not depend on the number of threads, and they are those of the
serial full-grid loops they replaced, bit for bit.
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np

from ..config import Section
from ..errors import SimulationError
from ..probes import ProbeSet
from ..scene import Scene
from . import kernels as K
from .grid import Grid, liquid_fractions
from .pressure import ImplicitPressure

THETA_MIN = 0.5  # smallest free-surface distance (in dx) used in the ghost-fluid gradient
FEPS = 1e-8  # a cell with F above this wets its faces
FULL = 1.0 - 1e-9  # a cell this full is liquid with its own pressure; others are at p = 0
PROBE_DIST = 0.5  # probes interpolate at this many dx along the wall normal
N_PASS = 2  # passes of the velocity extension into dry faces (kernels.extrapolate)
VBOX_GROW = 2  # the velocity region: the liquid region (liquid + 2 cells) grown by this many cells
# Below this many cells in the velocity region a step runs on one thread: each step starts some
# 25 parallel loops, a few microseconds each on an idle machine, but up to a scheduler time
# slice each when the other cores are busy (seen: 20x slower steps on a shared 2-core machine).
MIN_PARALLEL_CELLS = 10_000
# Trapped air: the void is relabelled and the pockets' pressure updated every this many steps.  At
# the acoustic step a pocket's volume changes by ~0.1% a step (the liquid's speed times its
# perimeter times dt), but the liquid at a pocket's surface is full only while its pressure is above
# the pocket's (kernels.equation_of_state), and a pressure held for 4 steps lags the surface's by
# about the acoustic time of a cell: the surface then tears in the suction phase (the two-pocket
# oscillation's expanding pocket swung erratically with 4, follows the adiabat with 2 and 1).
# Labelling every 2 steps costs 7-8% of a step on the paper scene's 0.01 m grid at alpha = +45 deg,
# 2 m/s, 9% at 6 m/s (one thread; bench/bench_air.py, docs/performance.md).
AIR_EVERY = 2
# A void region of fewer cells than this (a bubble less than 4 cells across) holds no air: the PLIC
# interface cannot resolve it, and its volume changes by large fractions from step to step, so an
# adiabatic pressure of it would be noise (a part that small splitting off a pocket leaves its air with the rest).
AIR_MIN_CELLS = 16
# The liquid within this many cells of a pocket is tagged with the pocket's pressure at each
# labelling (kernels.apply_pockets): more than the interface can move between two labellings.
AIR_BAND = 3


def _blend(out, a, b, theta):
    """out = theta a + (1 - theta) b, in place (the theta-scheme's time-weighted velocity)."""
    np.multiply(a, theta, out=out)
    out += (1.0 - theta) * b


class VOFSolver:
    """Explicit acoustic finite-volume VOF on cut cells; see the module docstring."""

    name = "vof"
    element_name = "n_cells"
    # what the constructor builds from the config and the scene alone (not in a checkpoint)
    CHECKPOINT_STATIC = ("scene", "probes", "grid", "polygons", "_probe_args", "_air_vol", "_air_open_rows",
                         "_air_open")

    def __init__(self, scene: Scene, fluid: Section, vof: Section, probes: ProbeSet, air: Section | None = None):
        f = fluid
        self.scene = scene
        self.probes = probes
        self.rho0, self.c0, self.nu = f.rho0, f.c0, f.nu
        self.g = scene.gravity
        self.dx = vof.dx
        self.cfl = vof.cfl
        self.damping = vof.damping
        self.implicit = vof.pressure == "implicit"
        self.split = vof.pressure == "split"
        self.substeps = vof.substeps
        self.flow_cfl = vof.flow_cfl
        self.acoustic_cfl = vof.acoustic_cfl
        self.theta = vof.theta
        self.rho_min = f.rho0 - vof.tension / (f.c0 * f.c0)
        self.dry_fraction = probes.dry_fraction
        self.polygons = [np.ascontiguousarray(p, dtype=float) for p in scene.solid_polygons()]
        t0 = time.perf_counter()
        self.grid = g = Grid(scene.bounds, self.dx, self.polygons)
        nx, ny = g.shape
        # Speed limit of non-liquid faces above the fastest liquid one: free fall over the domain.
        self._v_extra = math.sqrt(2.0 * max(self.g, 0.0) * (scene.bounds[3] - scene.bounds[1])) + 1e-3
        self.F, owner = liquid_fractions(g, scene.fluids, self.polygons)
        self.F[g.vol_c <= 0.0] = 0.0
        # Hydrostatic pressure below each box's top, uniform velocity of the box.
        yc = np.broadcast_to(g.yc[None, :], g.shape)
        p0 = np.zeros(g.shape)
        for k, box in enumerate(scene.fluids):
            sel = owner == k
            p0[sel] = np.maximum(self.rho0 * self.g * (box.y1 - yc[sel]), 0.0)
        rho = np.where(self.F >= FULL, self.rho0 + p0 / (self.c0 * self.c0), self.rho0)
        self.M = rho * self.F * g.vol_c * self.dx * self.dx
        # The liquid region: per row i of cells, the range of j of the cells with liquid (or held)
        # grown by 2 cells (see kernels.volume_fraction); the first call visits the whole grid.
        self._rows = np.zeros((nx, 2), dtype=np.int64)
        self._rows[:, 1] = ny
        self._ext = np.zeros((nx, 2), dtype=np.int64)
        self.held = (self.F >= FULL).astype(np.int8)
        # Blocks of rows of about equal work, one per thread (kernels.balanced_split): of the
        # liquid region for the mass kernels, of the velocity region for the velocity kernels.
        self._split = np.array([0, nx], dtype=np.int64)
        self._vsplit = self._split.copy()
        K.volume_fraction(self.M, g.vol_c, self.dx, self.rho0, self.rho_min, self.held, self.F, self._rows,
                          self._ext, self._split)
        self.u = np.zeros((nx + 1, ny))
        self.v = np.zeros((nx, ny + 1))
        for k, box in enumerate(scene.fluids):
            sel = (owner == k) & (self.F > 0)
            ii, jj = np.nonzero(sel)
            self.u[ii, jj] = box.u
            self.u[ii + 1, jj] = box.u
            self.v[ii, jj] = box.v
            self.v[ii, jj + 1] = box.v
        self.u *= g.au > 0
        self.v *= g.av > 0
        self.rho = np.full(g.shape, self.rho0)
        self.p = np.zeros(g.shape)
        self._pd = np.zeros(g.shape)
        self._un = np.zeros_like(self.u)
        self._vn = np.zeros_like(self.v)
        self._code_u = np.zeros(self.u.shape, dtype=np.int8)
        self._code_v = np.zeros(self.v.shape, dtype=np.int8)
        self._gen_u = np.full(self.u.shape, 1000, dtype=np.int16)
        self._gen_v = np.full(self.v.shape, 1000, dtype=np.int16)
        self._fluxm = np.zeros((nx + 1, ny + 1))
        self._ratio = np.zeros(g.shape)
        self._held_new = np.zeros(g.shape, dtype=np.int8)
        self._colmax = np.zeros(nx + 1)
        self._colerr = np.zeros(nx)
        self._colbad = np.zeros(nx, dtype=np.int64)
        # The velocity region of the previous step (see advance); the first step visits everything.
        self._vrows_prev = np.zeros((nx, 2), dtype=np.int64)
        self._vrows_prev[:, 1] = ny
        self._vrows = np.zeros((nx, 2), dtype=np.int64)
        self._uc = np.zeros(g.shape)
        self._vc = np.zeros(g.shape)
        self._probe_out = np.zeros(len(probes))
        # the probes' points and normals as contiguous columns, once (the probe kernel reads them every step)
        self._probe_args = (probes.xy[:, 0].copy(), probes.xy[:, 1].copy(), probes.normal[:, 0].copy(),
                            probes.normal[:, 1].copy())
        self._implicit = ImplicitPressure(g.shape, rtol=vof.solver_rtol) if self.implicit else None
        if self.implicit:
            self._u_old = np.zeros_like(self.u)
            self._v_old = np.zeros_like(self.v)
            self._ub = np.zeros_like(self.u)
            self._vb = np.zeros_like(self.v)
        if self.split:  # the substeps' work arrays (kernels.acoustic)
            self._zero_p = np.zeros(g.shape)
            self._wu = np.zeros(self.u.shape + (2,))
            self._wv = np.zeros(self.v.shape + (2,))
            self._Fs = np.zeros(g.shape)
            self._Fs_new = np.zeros(g.shape)
            self._out = np.zeros(g.shape + (4,))  # each cell's outflow through its 4 faces (kernels.acoustic)
            # the wall pressure at the substeps inside the last step (substep_wall_pressures)
            self._sub_wall = np.zeros((self.substeps - 1, len(probes)))
            self._sub_t = np.zeros(self.substeps - 1)
            self._n_sub_wall = 0
            self._sub_dt = 0.0
        self.n_substeps = 0
        # Trapped air (wallimpact.air): the void's pressure per cell, 0 in the open air.
        self._pv = np.zeros(g.shape)
        self._air_band = np.zeros(g.shape, dtype=np.int8)
        self.air = None
        if air is not None and self.split:
            raise ValueError("vof.pressure = split has no air pockets (config refuses air.model = adiabatic with it)")
        if air is not None:
            from ..air import PocketTracker
            # a pocket smaller than AIR_MIN_CELLS cells is too small for the grid to hold: it is gone
            self.air = PocketTracker(air.p_atm, air.gamma, min_volume=AIR_MIN_CELLS * self.dx * self.dx)
            self._air_prev = np.zeros(g.shape, dtype=np.int32)
            self._air_label = np.full(g.shape, -1, dtype=np.int32)
            self._air_parent = np.zeros(3 * ((nx * (ny + 1)) // 2 + nx + 1) + 2, dtype=np.int64)
            # the box of the last labelling's pocket cells, and the row below which it wrote (all at first)
            self._air_pbox = np.array([0, 0, 0, 0, ny], dtype=np.int64)
            # the open cells the air model sees: the dry cavities the walls close off as -1 (kernels.dry_cavities)
            self._air_vol = np.where(K.dry_cavities(g.vol_c, g.au, g.av, self.M), -1.0, g.vol_c)
            self._air_open_rows = K.open_air_rows(self._air_vol, g.au, g.av)  # where the labelling may stop
            self._air_open = K.open_masks(self._air_vol, g.au, g.av)  # open cells and faces as bytes
        self.mass0 = float(math.fsum(self.M.ravel()))
        self.escaped_mass = 0.0
        self.time = 0.0
        self.n_steps = 0
        self.timers = {"setup": time.perf_counter() - t0, "momentum": 0.0, "pressure_solve": 0.0,
                       "extrapolation": 0.0, "advection": 0.0, "state": 0.0, "probes": 0.0}
        if self.split:
            self.timers["acoustic"] = 0.0
        self._err, self._bad = self._state()
        if self.air is not None:
            self._update_air()
        self._vmax = float(max(np.abs(self.u).max(initial=0.0), np.abs(self.v).max(initial=0.0)))

    # --- the solver interface --------------------------------------------------------------
    @property
    def n_elements(self) -> int:
        return int(self.grid.nx * self.grid.ny)

    def _acoustic_dt(self) -> float:
        """The explicit (and the split step's substep) limit cfl dx / (c0 + max|u|)."""
        return self.cfl * self.dx / (self.c0 + self._vmax)

    def substeps_of(self, dt: float) -> int:
        """The number of acoustic substeps a split step of dt takes now (1 for the other steps)."""
        if not self.split:
            return 1
        return max(1, math.ceil(dt / self._acoustic_dt() * (1.0 - 1e-12)))

    def substep_wall_pressures(self):
        """The split step's wall record inside the last step: (times, pressures [k, point], the
        substep's length) of its substeps but the last (whose state is the step's end, read by
        :meth:`wall_pressure`), so that the wall is sampled at the acoustic step, as the explicit
        step's is: a short impact spike falls between two advective steps (the peak force of the
        corner contacts at alpha < 0 read 0.45-0.8 of the explicit step's with 8 substeps when
        only the steps' ends were sampled).  Empty for the other steps."""
        if not self.split or self._n_sub_wall == 0:
            return np.zeros(0), np.zeros((0, len(self.probes))), 0.0
        k = self._n_sub_wall
        return self._sub_t[:k], self._sub_wall[:k], self._sub_dt

    def stable_dt(self) -> float:
        """Explicit: dt = cfl dx / (c0 + max|u|); split: min(substeps cfl dx / (c0 + max|u|),
        flow_cfl dx / max|u|) (at least one substep); implicit: min(acoustic_cfl dx / (c0 + max|u|),
        cfl dx / max|u|); all at most dx^2 / (4 nu)."""
        if self.split:
            dt = self.substeps * self._acoustic_dt()
            if self._vmax > 0.0:
                dt = max(min(dt, self.flow_cfl * self.dx / self._vmax), self._acoustic_dt())
        elif self.implicit:
            dt = self.acoustic_cfl * self.dx / (self.c0 + self._vmax)
            if self._vmax > 0.0:
                dt = min(dt, self.cfl * self.dx / self._vmax)
        else:
            dt = self.cfl * self.dx / (self.c0 + self._vmax)
        if self.nu > 0:
            dt = min(dt, 0.25 * self.dx * self.dx / self.nu)
        return dt

    def _state(self):
        g = self.grid
        return K.equation_of_state(self.F, self.M, g.vol_c, g.au, g.av, self.dx, self.rho0, self.c0, self.rho_min,
                                   self.held, self.rho, self.p, self._rows, self._held_new, self._colerr,
                                   self._colbad, self._split, self._pv, self._air_band)

    def _update_air(self) -> None:
        """Label the void, update the pockets (wallimpact.air), write their pressure to the void."""
        g = self.grid
        # Every column, from the floor up to a row above the liquid's region (the liquid grown by 2
        # cells), the last labelling's pockets and any void the walls close off above them
        # (kernels.open_air_rows): a pocket is bounded by liquid and walls, so it may reach beyond the
        # liquid's own bounding box (under an overhanging wall it lies between the block and the
        # wall's foot), but above that row all of the void is open air.  The labels, volumes and
        # pressures are those of the whole grid's labelling, to the bit; the empty rows above (most
        # of a tall domain) cost nothing.
        i0, i1, j0 = 0, g.nx, 0
        j1 = min(g.ny, max(int(self._rows[:, 1].max(initial=0)), int(self._air_pbox[3])) + 1)
        while not self._air_open_rows[j1]:
            j1 += 1
        tracker = self.air
        slots = sorted(tracker.live)
        slot_of = np.full(tracker.next_id + 1, -1, dtype=np.int64)
        for s, pid in enumerate(slots):
            slot_of[pid] = s
        volume, atmosphere, from_atm, overlap = K.label_voids(
            self.held, *self._air_open, self._air_vol, self.F, self.dx, i0, i1, j0, j1, self._air_prev, slot_of,
            len(slots), self._air_pbox, self._air_parent, self._air_label)
        ids, pressure = tracker.update(self.time, volume, atmosphere, from_atm, overlap[:, :len(slots)], slots)
        K.apply_pockets(self._air_label, ids, pressure, i0, i1, j0, j1, self.held, self._air_open[0], self._pv, self.p,
                        self._air_prev, AIR_BAND, self._air_band, self._air_pbox)

    def air_pockets(self) -> list:
        """The live pockets (wallimpact.air.Pocket), for the run loop's air record."""
        return [] if self.air is None else [self.air.live[k] for k in sorted(self.air.live)]

    def advance(self, dt: float) -> None:
        """One explicit step: momentum, then split VOF/mass transport, then the equation of state.

        Every kernel visits only a region around the liquid: per row i of cells one range of j
        (kernels.velocity_rows).  The mass kernels (sweep, volume_fraction, equation_of_state)
        visit the liquid region ``_rows``: the cells holding liquid (M != 0 or held) grown by 2
        cells in i and j.  Outside it M = F = held = 0, p = 0 (with air, a pocket's void cells hold
        its pressure, written at each labelling) and rho = rho0, because a sweep
        moves liquid by at most one cell and every cell that held liquid or was held is inside
        the region of the next call, which resets it.

        The velocity kernels (damped_pressure, momentum, extrapolate) visit the velocity region:
        the union of this step's and the last step's liquid region grown by VBOX_GROW more
        cells.  Invariant, at the start and end of every step: outside the last step's grown
        region every face has u = v = 0, code 0 and an unknown extension generation, and pd is
        0.  It holds because the faces with a code are those next to a cell with F > 0 and the
        extension reaches N_PASS + 1 = 3 faces beyond them, all inside the grown region
        (liquid + 4 cells); inside the visited region everything is recomputed (so a face that
        leaves the region is zeroed once), and outside it nothing changes and nothing needs
        to.  The momentum update goes to the scratch _un, _vn and extrapolate copies it to u, v
        inside the region: a swap would leave values two steps old outside it."""
        vrows = self._vrows
        n_active = K.velocity_rows(self._ext, 2 + VBOX_GROW, self.grid.ny, self._vrows_prev, vrows)
        threads = numba.get_num_threads()
        if self._split.shape[0] != threads + 1:
            self._split = np.zeros(threads + 1, dtype=np.int64)
            self._vsplit = np.zeros(threads + 1, dtype=np.int64)
        K.balanced_split(self._rows, self._split)
        K.balanced_split(vrows, self._vsplit)
        step = self._split_step if self.split else self._step
        if threads > 1 and n_active < MIN_PARALLEL_CELLS:
            numba.set_num_threads(1)  # a small region: the thread pool's start-up costs more than it saves
            try:
                step(dt, vrows)
            finally:
                numba.set_num_threads(threads)
        else:
            step(dt, vrows)

    def _step(self, dt: float, vrows) -> None:
        g = self.grid
        t0 = time.perf_counter()
        th = self.theta
        if self._implicit is None:
            K.damped_pressure(self.p, self.F, self.u, self.v, g.au, g.av, g.vol_c, self.dx, self.rho0, self.c0,
                              self.damping, FULL, self._pd, vrows, self._vsplit)
        else:  # the explicit part (1 - theta) p^n of the theta-weighted pressure
            np.multiply(self.p, 1.0 - th, out=self._pd)
            self._u_old[...] = self.u
            self._v_old[...] = self.v
        K.momentum(self.u, self.v, self._pd, self.F, g.au, g.av, dt, self.dx, self.rho0, self.g, self.nu,
                   FULL, THETA_MIN, FEPS, self._un, self._vn, self._code_u, self._code_v, vrows, self._vsplit)
        t1 = time.perf_counter()
        if self._implicit is not None:
            try:
                # The continuity equation's velocity: theta u^{n+1} + (1 - theta) u^n.
                _blend(self._ub, self._un, self.u, th)
                _blend(self._vb, self._vn, self.v, th)
                self._implicit.solve(self.F, self.M, g.vol_c, g.au, g.av, self._un, self._vn, self._ub, self._vb,
                                     self._code_u, self._code_v, self._rows, dt, self.dx, self.rho0, self.c0, th,
                                     FULL, THETA_MIN)
            except RuntimeError as exc:
                raise SimulationError(self.time, self.n_steps, str(exc),
                                      "reduce vof.acoustic_cfl or raise vof.solver_rtol") from None
        t1s = time.perf_counter()
        vu = K.extrapolate(self._un, self.u, g.au, self._code_u, N_PASS, self._gen_u, self._v_extra, vrows, 0,
                           self._colmax, self._vsplit)
        vv = K.extrapolate(self._vn, self.v, g.av, self._code_v, N_PASS, self._gen_v, self._v_extra, vrows, 1,
                           self._colmax, self._vsplit)
        self._vmax = max(vu, vv)
        t2 = time.perf_counter()
        if self._implicit is not None:  # transport with the continuity equation's velocity
            _blend(self._ub, self.u, self._u_old, th)
            _blend(self._vb, self.v, self._v_old, th)
            tu, tv = self._ub, self._vb
        else:
            tu, tv = self.u, self.v
        order = (0, 1) if self.n_steps % 2 == 0 else (1, 0)
        for axis in order:
            vel, aper = (tu, g.au) if axis == 0 else (tv, g.av)
            self.escaped_mass += K.sweep(self.F, self.M, g.vol_c, vel, aper, g.vol, g.nbr, dt, self.dx, axis,
                                         self._fluxm, self._rows, self._ratio, self._split)
            K.volume_fraction(self.M, g.vol_c, self.dx, self.rho0, self.rho_min, self.held, self.F, self._rows,
                              self._ext, self._split)
        t3 = time.perf_counter()
        self._err, bad = self._state()
        t4 = time.perf_counter()
        self.timers["momentum"] += t1 - t0
        self.timers["pressure_solve"] += t1s - t1
        self.timers["extrapolation"] += t2 - t1s
        self.timers["advection"] += t3 - t2
        self.timers["state"] += t4 - t3
        self._end_step(dt, 1, bad)
        if self.air is not None and not self._bad and self.n_steps % AIR_EVERY == 0:
            t5 = time.perf_counter()
            self._update_air()
            self.timers["air"] = self.timers.get("air", 0.0) + time.perf_counter() - t5

    def _split_step(self, dt: float, vrows) -> None:
        """One split-explicit step (``vof.pressure = split``; kernels.acoustic): the slow momentum
        terms (advection, gravity, viscosity) over dt, held as a tendency; the liquid's weights
        (each donor's density, or rho0 times its PLIC strip's liquid fraction) from the volume
        fractions of the start of the step; then n acoustic substeps of dt / n (n the fewest that
        keep each within the explicit step's limit), each the face velocities from the pressure,
        the mass fluxes of all faces and the equation of state; then the velocity extension, the
        volume fractions and the equation of state with its held flags.  (No air pockets: a
        pocket's pressure held over the substeps lags its surface.)"""
        g = self.grid
        t0 = time.perf_counter()
        n = self.substeps_of(dt)
        dtau = dt / n
        K.momentum(self.u, self.v, self._zero_p, self.F, g.au, g.av, dt, self.dx, self.rho0, self.g, self.nu,
                   FULL, THETA_MIN, FEPS, self._un, self._vn, self._code_u, self._code_v, vrows, self._vsplit)
        K.slow_tendency(self.u, self._un, self._code_u, dt, vrows, 0, self._vsplit)
        K.slow_tendency(self.v, self._vn, self._code_v, dt, vrows, 1, self._vsplit)
        K.damped_pressure(self.p, self.F, self.u, self.v, g.au, g.av, g.vol_c, self.dx, self.rho0, self.c0,
                          self.damping, FULL, self._pd, vrows, self._vsplit)
        K.copy_region(self.F, self._Fs, self._rows, self._split)
        K.donor_densities(self.F, g.vol, g.nbr, self.held, self.rho, self.rho0, self.u, self.v, dt, self.dx,
                          self._wu, self._wv, self._rows, self._split)
        t1 = time.perf_counter()
        px, py, nxs, nys = self._probe_args
        self.escaped_mass, self._n_sub_wall, swapped = K.acoustic_substeps(
            n, dtau, self.u, self.v, self._un, self._vn, self._pd, self.p, self._pv, self.M, self.F, self.held,
            self._Fs, self._Fs_new, g.au, g.av, g.vol, g.vol_c, self._code_u, self._code_v, self._wu, self._wv,
            self._out, self._colerr, self._air_band, self.dx, self.rho0, self.c0, self.rho_min,
            self.damping, FULL, THETA_MIN, self._rows, self._split, vrows, self._vsplit, px, py, nxs, nys, g.x0, g.y0,
            PROBE_DIST * self.dx, self.g, self.dry_fraction, self._sub_wall, self.time, self._sub_t,
            float(self.escaped_mass))
        if swapped:
            self._Fs, self._Fs_new = self._Fs_new, self._Fs
        self._sub_dt = dtau
        t2 = time.perf_counter()
        vu = K.extrapolate(self.u, self.u, g.au, self._code_u, N_PASS, self._gen_u, self._v_extra, vrows, 0,
                           self._colmax, self._vsplit)
        vv = K.extrapolate(self.v, self.v, g.av, self._code_v, N_PASS, self._gen_v, self._v_extra, vrows, 1,
                           self._colmax, self._vsplit)
        self._vmax = max(vu, vv)
        t3 = time.perf_counter()
        K.held_from_substeps(self.held, self._Fs, self._rows, self._split)
        K.volume_fraction(self.M, g.vol_c, self.dx, self.rho0, self.rho_min, self.held, self.F, self._rows,
                          self._ext, self._split)
        self._err, bad = self._state()
        t4 = time.perf_counter()
        self.timers["momentum"] += t1 - t0
        self.timers["acoustic"] += t2 - t1
        self.timers["extrapolation"] += t3 - t2
        self.timers["state"] += t4 - t3
        self._end_step(dt, n, bad)

    def _end_step(self, dt: float, n_acoustic: int, bad: int) -> None:
        """The clock, the step counts and the blow-up flag after a step of n_acoustic substeps."""
        self.time += dt
        self.n_steps += 1
        self.n_substeps += n_acoustic
        self._bad = int(bad) + (0 if math.isfinite(self._vmax) else 1)

    def health(self) -> dict:
        """The liquid's max |rho/rho0 - 1| and the cells (or faces) whose state is not finite."""
        return {"max_density_error": float(self._err), "n_nonfinite": self._bad, "what": "cells or faces"}

    def worst_point(self) -> dict:
        """Where the liquid is most compressed or stretched (the cell of max |rho/rho0 - 1|): its
        centre, its density ratio, and what sets it apart (a cut cell's open fraction, a
        trapped-air pocket beside it).  Read by the run loop's blow-up message only."""
        g = self.grid
        err = np.where(self.held == 1, np.abs(self.rho / self.rho0 - 1.0), -1.0)
        err[~np.isfinite(err)] = np.inf
        i, j = np.unravel_index(int(np.argmax(err)), err.shape)
        notes = []
        if g.vol[i, j] < 1.0:
            notes.append(f"a cut cell {g.vol[i, j]:.2g} open")
        if self._air_band[i, j] == 1:  # the band's pv is its pocket's gauge pressure
            pv = float(self._pv[i, j])
            bulk = self.rho0 * self.c0 ** 2
            notes.append(f"beside a trapped-air pocket at {pv:.3g} Pa ({pv / bulk:.2g} rho0 c0^2)")
        return {"x": float(g.xc[i]), "y": float(g.yc[j]), "ratio": float(self.rho[i, j] / self.rho0),
                "what": "cell", "notes": notes}

    def wall_pressure(self) -> np.ndarray:
        """Pressure [Pa] at every probe point: the liquid cells next to the wall, carried
        hydrostatically to the wall point (see :func:`kernels.probe_pressure`)."""
        t0 = time.perf_counter()
        g = self.grid
        px, py, nxs, nys = self._probe_args
        K.probe_pressure(px, py, nxs, nys, self.p, self.F, g.vol, g.x0, g.y0, self.dx, PROBE_DIST * self.dx, self.rho0,
                         self.g, self.dry_fraction, self._pv, self._probe_out)
        self.timers["probes"] += time.perf_counter() - t0
        return self._probe_out

    def diagnostics(self) -> dict:
        """Liquid mass per unit width (in the domain plus what left through its edges, as the SPH
        solver counts escaped particles), kinetic energy, density error, escaped mass fraction."""
        K.cell_velocity(self.u, self.v, self._uc, self._vc)
        inside = float(K.region_sum(self.M, self._rows))  # M = 0 outside the liquid region
        ke = 0.5 * float(np.sum(self.M * (self._uc ** 2 + self._vc ** 2)))
        return {"mass": inside + self.escaped_mass, "mass_in_domain": inside, "kinetic_energy": ke,
                "max_density_error": float(self._err),
                "escaped_mass_fraction": self.escaped_mass / self.mass0 if self.mass0 > 0 else 0.0,
                "n_in_walls": 0}

    def snapshot(self) -> dict[str, np.ndarray]:
        """Cell fields as [ny, nx] images (row j is y, column i is x): p, u, v (cell-centred), F,
        rho, open volume fraction; and the cell-centre coordinates x = xc [nx], y = yc [ny]
        (both names: ``frames`` reads x, y and the XDMF sidecar xc, yc).  float32."""
        K.cell_velocity(self.u, self.v, self._uc, self._vc)
        g = self.grid
        xc, yc = g.xc.astype(np.float32), g.yc.astype(np.float32)

        def image(a):
            return np.ascontiguousarray(a.T, dtype=np.float32)

        return {"x": xc, "y": yc, "xc": xc.copy(), "yc": yc.copy(),
                "p": image(self.p), "u": image(self._uc), "v": image(self._vc), "F": image(self.F),
                "rho": image(self.rho), "open_volume": image(g.vol)}

    def wall_geometry(self) -> dict[str, np.ndarray]:
        """The outlines of the solid polygons the cut cells were computed from, as points x, y
        (1D, spacing at most dx/2), like the SPH solver's wall particles."""
        xs, ys = [], []
        for poly in self.polygons:
            closed = np.vstack([poly, poly[:1]])
            for a, b in zip(closed[:-1], closed[1:]):
                n = max(1, int(math.ceil(float(np.hypot(*(b - a))) / (0.5 * self.dx))))
                t = np.arange(n) / n
                xs.append(a[0] + t * (b[0] - a[0]))
                ys.append(a[1] + t * (b[1] - a[1]))
        if not xs:
            return {"x": np.zeros(0, np.float32), "y": np.zeros(0, np.float32)}
        return {"x": np.concatenate(xs).astype(np.float32), "y": np.concatenate(ys).astype(np.float32)}
