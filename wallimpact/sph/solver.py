"""The WCSPH solver's driver: particles from the scene, one predictor-corrector step, probes.

Model (the paper's section 2): delta-SPH continuity in log-density form (eq. 3, 5),
momentum with pressure and laminar viscosity (eq. 4), Tait equation of state (eq. 6),
Wendland C2 kernel with h = h_over_d0 * d0 and support 2h, a second-order
predictor-corrector.  Walls by fixed dummy particles (3 layers) with the generalised
wall boundary condition of Adami, Hu & Adams (2012): their pressure is extrapolated
from the fluid including the hydrostatic term, which keeps a sharp, gap-free wall and
an accurate wall pressure without the ~h gap and noise of plain dynamic boundaries.

The solver knows nothing about files, sweeps, schedules or stop criteria: the run loop
(:class:`wallimpact.simulation.Simulation`) asks it for a stable time step, advances it,
samples the wall and checks its health.  State lives in flat NumPy arrays sorted by cell every step for memory locality.
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np
from scipy.spatial import cKDTree

from ..config import Section
from ..probes import ProbeSet
from ..scene import Scene, Wall, points_in_polygon
from . import air as A
from . import kernels as K

# Rows of the sortable float state.
X, Y, U, V, LOGR, MASS = range(6)
# Trapped air (sph/air.py): the void is relabelled every this many steps, and each pocket's volume,
# pressure and the particles it acts on are measured once a step, at its start, and held through
# the predictor's half step (the pockets change slowly against the acoustic step: at the paper
# scene's +45 deg, 2 m/s pocket the liquid's speed times the pocket's perimeter times dt moves its
# volume by ~1e-4 a step); a void region of fewer neighbour-grid cells than this holds no air (a
# pocket less than 4 cells across: smaller than the kernel can resolve).
AIR_EVERY = 2
AIR_MIN_CELLS = 16


def fluid_particles(scene: Scene, d0: float, rho0: float, c0: float, gamma: float):
    """Fluid particles on a square lattice of spacing d0 in every box, outside every wall.

    Returns (x, y, u, v, logr, mass): the initial pressure is hydrostatic below each box's
    top, p = rho0 g (y1 - y), and the density follows from the inverse Tait equation; each
    particle's mass is its initial density times d0^2.
    """
    b_tait = c0 * c0 * rho0 / gamma
    xs, ys, us, vs, ls = [], [], [], [], []
    for box in scene.fluids:
        nx = max(1, int(round((box.x1 - box.x0) / d0)))
        ny = max(1, int(round((box.y1 - box.y0) / d0)))
        gx = box.x0 + (np.arange(nx) + 0.5) * (box.x1 - box.x0) / nx
        gy = box.y0 + (np.arange(ny) + 0.5) * (box.y1 - box.y0) / ny
        xx, yy = np.meshgrid(gx, gy, indexing="xy")
        xx, yy = xx.ravel(), yy.ravel()
        p = rho0 * scene.gravity * (box.y1 - yy)
        xs.append(xx)
        ys.append(yy)
        us.append(np.full(xx.size, box.u))
        vs.append(np.full(xx.size, box.v))
        ls.append(np.log1p(p / b_tait) / gamma)
    x, y = np.concatenate(xs), np.concatenate(ys)
    u, v, logr = np.concatenate(us), np.concatenate(vs), np.concatenate(ls)
    keep = ~scene.in_solid(np.column_stack([x, y]), radius=-0.01 * d0) if scene.walls else np.ones(x.size, bool)
    # Overlapping boxes: keep one particle per lattice site.
    xy = np.column_stack([x, y])
    if len(scene.fluids) > 1:
        tree = cKDTree(xy)
        for _, j in sorted(tree.query_pairs(0.5 * d0)):
            keep[j] = False
    x, y, u, v, logr = x[keep], y[keep], u[keep], v[keep], logr[keep]
    mass = rho0 * np.exp(logr) * d0 * d0
    return x, y, u, v, logr, mass


def wall_particles(walls: tuple[Wall, ...], d0: float, n_layers: int) -> tuple[np.ndarray, np.ndarray]:
    """Dummy particles filling the first ``n_layers`` * d0 of every wall's solid band, and
    each one's surface normal (out of the solid: that of the segment whose row it is in).

    Each straight segment gets ``n_layers`` rows parallel to its surface, at depths
    (k + 1/2) d0, spaced ~d0 along it and extended past its ends; rows are clipped to the
    solid band (made at least n_layers * d0 thick) and, where two segments' rows overlap
    at a corner, points closer than 0.6 d0 to an earlier one are dropped.
    """
    out, normals = [], []
    for wall in walls:
        band = Wall(wall.points, max(wall.thickness, n_layers * d0))
        poly = band.solid_polygon()
        pts = np.asarray(wall.points, float)
        cand, cand_n = [], []
        for a, b in zip(pts[:-1], pts[1:]):
            length = float(np.linalg.norm(b - a))
            d = (b - a) / length
            right = np.array([d[1], -d[0]])
            n = max(1, int(round(length / d0)))
            ds = length / n
            s = (np.arange(-n_layers, n + n_layers) + 0.5) * ds
            for k in range(n_layers):
                depth = (k + 0.5) * d0
                cand.append(a[None, :] + s[:, None] * d[None, :] + depth * right[None, :])
                cand_n.append(np.tile(-right, (s.size, 1)))
        cand, cand_n = np.vstack(cand), np.vstack(cand_n)
        inside = points_in_polygon(poly, cand, radius=-1e-9)
        cand, cand_n = cand[inside], cand_n[inside]
        # Deduplicate in order: a point survives if no earlier survivor is within 0.6 d0.
        tree = cKDTree(cand)
        alive = np.ones(len(cand), bool)
        for i, j in sorted(tree.query_pairs(0.6 * d0)):
            if alive[i] and alive[j]:
                alive[j] = False
        out.append(cand[alive])
        normals.append(cand_n[alive])
    if not out:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return np.vstack(out), np.vstack(normals)


class SPHSolver:
    """Weakly-compressible delta-SPH on the scene; see the module docstring."""

    name = "sph"
    element_name = "n_particles"
    # what the constructor builds from the config and the scene alone (not in a checkpoint)
    CHECKPOINT_STATIC = ("scene", "probes", "_normal_by_id", "_open_area", "_open_frac", "_closed")

    def __init__(self, scene: Scene, fluid: Section, sph: Section, probes: ProbeSet, air: Section | None = None):
        f, s = fluid, sph
        self.scene = scene
        self.probes = probes
        self.rho0, self.c0, self.gamma, self.nu = f.rho0, f.c0, f.gamma, f.nu
        self.b_tait = f.c0 * f.c0 * f.rho0 / f.gamma
        self.d0 = s.d0
        self.h = s.h_over_d0 * s.d0
        self.delta, self.alpha, self.cfl = s.delta, s.alpha, s.cfl
        self.fill_lo = s.contact_fill
        self.gx, self.gy = 0.0, -scene.gravity
        self.dry_fraction = probes.dry_fraction
        self.support = 2.0 * self.h
        self.n_layers = int(math.ceil(self.support / self.d0 - 1e-9))

        fx, fy, fu, fv, fl, fm = fluid_particles(scene, self.d0, self.rho0, self.c0, self.gamma)
        wxy, wn = wall_particles(scene.walls, self.d0, self.n_layers)
        n_f, n_w = fx.size, len(wxy)
        self.n_fluid, self.n_wall = n_f, n_w
        n = n_f + n_w
        self.state = np.zeros((6, n))
        self.state[X] = np.concatenate([fx, wxy[:, 0]])
        self.state[Y] = np.concatenate([fy, wxy[:, 1]])
        self.state[U, :n_f] = fu
        self.state[V, :n_f] = fv
        self.state[LOGR, :n_f] = fl
        self.state[MASS] = np.concatenate([fm, np.full(n_w, self.rho0 * self.d0 * self.d0)])
        self.kind = np.concatenate([np.full(n_f, K.FLUID), np.full(n_w, K.WALL)]).astype(np.int8)
        self.ids = np.arange(n, dtype=np.int64)
        self.slip = s.wall_slip == "free_slip"
        # each wall particle's surface normal (the free-slip condition's; 0 for fluid), by particle id
        self._normal_by_id = np.zeros((2, n))
        self._normal_by_id[:, n_f:] = wn.T
        self.normal = self._normal_by_id.copy()
        self._buffer = np.empty_like(self.state)
        self.total_mass0 = float(fm.sum())

        # The domain: the scene's bounds grown by one support so that wall particles fit.
        xmin, ymin, xmax, ymax = scene.bounds
        pad = self.support
        self.escape_box = (xmin, ymin, xmax, ymax)
        self.grid_origin = (min(xmin, self.state[X].min()) - pad, min(ymin, self.state[Y].min()) - pad)
        top = (max(xmax, self.state[X].max()) + pad, max(ymax, self.state[Y].max()) + pad)
        self.cell_size = 0.5 * self.support  # cells of h: a 5 x 5 search, see K.build_neighbours
        self.ncx = int(math.ceil((top[0] - self.grid_origin[0]) / self.cell_size)) + 1
        self.ncy = int(math.ceil((top[1] - self.grid_origin[1]) / self.cell_size)) + 1

        self.width = s.max_neighbours
        self.nbr = np.zeros((n, self.width), dtype=np.int32)
        self.count = np.zeros(n, dtype=np.int64)
        self.rho = np.full(n, self.rho0)
        self.p = np.zeros(n)
        self.ax = np.zeros(n)
        self.ay = np.zeros(n)
        self.dl = np.zeros(n)
        self.packed = np.zeros((n, 8))  # what the rate kernel reads, one row per particle
        self.saved = np.zeros((5, n))  # x0, y0, u0, v0, l0 at the start of a step
        self.start = None
        self.time = 0.0
        self.n_steps = 0
        self.timers = {"neighbours": 0.0, "forces": 0.0, "integration": 0.0, "probes": 0.0}
        self._probe_out = np.zeros(len(probes))
        self._rates_time = None
        self._limits = (0.0, 0.0, 0.0, 0.0)
        self._n_nonfinite = 0
        self._tic = np.zeros(n, dtype=np.int8)  # tensile-instability control (only with the air model)
        self._pcell = np.zeros(self.ncx * self.ncy)  # each cell's pocket pressure (what a dry probe reads)
        self.air = None
        if air is not None:
            self._init_air(air)
        self._prepare()

    # --- the solver interface --------------------------------------------------------------
    @property
    def n_elements(self) -> int:
        return self.n_fluid

    def stable_dt(self) -> float:
        """dt = min(cfl h/(c0 + max|u|), 0.25 sqrt(h/max|a|), 0.125 h^2/nu, 0.01/max|dl/dt|).

        The last limit (at most 1% density change per step) is idle in ordinary flow (at
        c0 = 120 m/s, v0 = 4 m/s it is ~1.3x the acoustic limit) and takes over only in a
        violent void collapse: at alpha = +40 deg, v0 = 4 m/s, c0 = 120 m/s the liquid
        crushed into the wall's foot reached |rho/rho0 - 1| = 0.53 without it.
        """
        vmax, amax, _, dlmax = self._limits
        dt = self.cfl * self.h / (self.c0 + vmax)
        if amax > 0:
            dt = min(dt, 0.25 * math.sqrt(self.h / amax))
        if dlmax > 0:
            dt = min(dt, 0.01 / dlmax)
        if self.nu > 0:
            dt = min(dt, 0.125 * self.h * self.h / self.nu)
        return dt

    def advance(self, dt: float) -> None:
        """One predictor-corrector step of length dt (rates at t^n are already known)."""
        st, sv = self.state, self.saved
        t0 = time.perf_counter()
        np.copyto(sv, st[:5])  # rows X, Y, U, V, LOGR
        K.predict(self.kind, dt, sv[0], sv[1], sv[2], sv[3], sv[4], self.ax, self.ay, self.dl,
                  st[X], st[Y], st[U], st[V], st[LOGR])
        t1 = time.perf_counter()
        t_air = self._rates(False)  # the pockets' state of the step's start (_prepare) is held
        t2 = time.perf_counter()
        xmin, ymin, xmax, ymax = self.escape_box
        bad = K.correct(self.kind, dt, sv[0], sv[1], sv[2], sv[3], sv[4], self.ax, self.ay, self.dl,
                        st[X], st[Y], st[U], st[V], st[LOGR], xmin, ymin, xmax, ymax)
        t3 = time.perf_counter()
        self.time += dt
        self.n_steps += 1
        self.timers["integration"] += (t1 - t0) + (t3 - t2)
        self.timers["forces"] += t2 - t1 - t_air
        self._n_nonfinite = int(bad)
        if bad:  # the run loop stops the run (health()); nothing more is computed on a broken state
            return
        self._prepare()

    def health(self) -> dict:
        """The liquid's max |rho/rho0 - 1| and the particles whose state is not finite."""
        err = float(self._limits[2]) if not self._n_nonfinite else float("nan")
        return {"max_density_error": err, "n_nonfinite": self._n_nonfinite, "what": "particles"}

    def worst_point(self) -> dict:
        """Where the liquid is most compressed or stretched (the fluid particle of max
        |rho/rho0 - 1|): its position, its density ratio, and whether it is by a wall (its
        nearest wall particle within 2 d0).  Read by the run loop's blow-up message only."""
        st = self.state
        fluid = np.flatnonzero(self.kind == K.FLUID)
        if fluid.size == 0:
            return {}
        err = np.abs(np.expm1(st[LOGR, fluid]))
        err[~np.isfinite(err)] = np.inf
        k = fluid[int(np.argmax(err))]
        x, y = float(st[X, k]), float(st[Y, k])
        notes = []
        wall = self.kind == K.WALL
        if wall.any() and math.isfinite(x) and math.isfinite(y):
            d = float(np.sqrt(np.min((st[X, wall] - x) ** 2 + (st[Y, wall] - y) ** 2)))
            if d < 2.0 * self.d0:
                notes.append(f"{d / self.d0:.2g} d0 from a wall particle")
        return {"x": x, "y": y, "ratio": float(np.exp(st[LOGR, k])), "what": "particle", "notes": notes}

    def wall_pressure(self) -> np.ndarray:
        """Pressure [Pa] at every probe point at the current state."""
        t0 = time.perf_counter()
        st = self.state
        K.probe_pressure(self.probes.xy[:, 0], self.probes.xy[:, 1], st[X], st[Y], self.kind, st[MASS],
                         st[LOGR], self.start, self.grid_origin[0], self.grid_origin[1], self.cell_size,
                         self.ncx, self.ncy, self.h, self.gx, self.gy, self.rho0, self.b_tait, self.gamma,
                         self.dry_fraction, self._pcell, self._probe_out)
        self.timers["probes"] += time.perf_counter() - t0
        return self._probe_out

    def diagnostics(self) -> dict:
        """Total liquid mass (all fluid particles, escaped ones included), kinetic energy, density
        error, the mass fraction that left the domain, and the particles through a wall."""
        st = self.state
        fluid = self.kind == K.FLUID
        liquid = self.kind != K.WALL
        ke = 0.5 * float(np.sum(st[MASS, fluid] * (st[U, fluid] ** 2 + st[V, fluid] ** 2)))
        return {"mass": math.fsum(st[MASS, liquid]), "kinetic_energy": ke,
                "max_density_error": float(self._limits[2]),
                "escaped_mass_fraction": math.fsum(st[MASS, self.kind == K.ESCAPED]) / self.total_mass0,
                "n_in_walls": self.count_in_walls()}

    def count_in_walls(self) -> int:
        """Fluid particles that went through a wall: must stay 0.

        A particle counts as through the wall when its centre lies more than d0 inside the
        solid: behind the first row of wall particles (centres at d0/2) by more than half
        their spacing, i.e. it has left the gap between that row's particles.  A fast,
        isolated spray-tip particle skimming along a wall can graze the first row (seen: 0.52
        d0 at -45 deg, 6 m/s, c0 = 120 m/s): its pressure is ~0, so the extrapolated wall
        pressure cannot push it back until the continuity term compresses it.
        """
        fluid = self.kind == K.FLUID
        if not self.scene.walls or not fluid.any():
            return 0
        xy = np.column_stack([self.state[X, fluid], self.state[Y, fluid]])
        return int(np.sum(self.scene.in_solid(xy, radius=self.d0)))

    def snapshot(self) -> dict[str, np.ndarray]:
        """Fluid particle fields (escaped particles left out), float32."""
        fluid = self.kind == K.FLUID
        st = self.state
        return {"id": self.ids[fluid].astype(np.int32),
                "x": st[X, fluid].astype(np.float32), "y": st[Y, fluid].astype(np.float32),
                "u": st[U, fluid].astype(np.float32), "v": st[V, fluid].astype(np.float32),
                "p": self.p[fluid].astype(np.float32), "rho": self.rho[fluid].astype(np.float32)}

    def air_pockets(self) -> list:
        """The live pockets (wallimpact.air.Pocket), for the run loop's air record."""
        return [] if self.air is None else [self.air.live[k] for k in sorted(self.air.live)]

    def wall_geometry(self) -> dict[str, np.ndarray]:
        wall = self.kind == K.WALL
        return {"x": self.state[X, wall].astype(np.float32), "y": self.state[Y, wall].astype(np.float32)}

    # --- internals ---------------------------------------------------------------------------
    def _prepare(self) -> None:
        """Sort by cell, rebuild the neighbour list, and evaluate the rates at the current state."""
        t0 = time.perf_counter()
        st = self.state
        ox, oy = self.grid_origin
        cell = K.assign_cells(st[X], st[Y], self.kind, ox, oy, self.cell_size, self.ncx, self.ncy)
        order, self.start = K.counting_sort(cell, self.ncx * self.ncy + 1, numba.get_num_threads())
        K.permute_rows(st, order, self._buffer)
        self.state, self._buffer = self._buffer, self.state
        self.kind = K.permute_int(self.kind, order)
        self.ids = K.permute_int(self.ids, order)
        if self.slip:
            self.normal = self._normal_by_id[:, self.ids]
        if self.air is not None:  # the last labelling's flags (cleared since where a pocket acts), until the next one
            self._tic = K.permute_int(self._tic, order)
        st = self.state
        while True:
            mx = K.build_neighbours(st[X], st[Y], self.kind, self.start, ox, oy, self.cell_size, self.ncx,
                                    self.ncy, self.support, self.nbr, self.count)
            if mx <= self.width:
                break
            self.width = int(mx * 1.25) + 1
            self.nbr = np.zeros((st.shape[1], self.width), dtype=np.int32)
        self.timers["neighbours"] += time.perf_counter() - t0
        t1 = time.perf_counter()
        t_air = self._rates(True)
        self.timers["forces"] += time.perf_counter() - t1 - t_air
        self._limits = K.step_limits(self.kind, st[U], st[V], self.ax, self.ay, st[LOGR], self.dl,
                                     numba.get_num_threads())

    def _rates(self, step_start: bool) -> float:
        """The rates at the current state; at a step's start (``step_start``) also the trapped
        air's state: the void relabelled (every AIR_EVERY steps) and the pockets' volumes and
        pressures and the particles they act on, which the predictor's half step keeps (its
        particles are in the same order).  Returns the seconds the air model took."""
        st = self.state
        K.equation_of_state(st[X], st[Y], st[U], st[V], st[MASS], st[LOGR], self.kind, self.rho0, self.b_tait,
                            self.gamma, self.rho, self.p, self.packed)
        K.wall_extrapolation(st[X], st[Y], st[U], st[V], st[MASS], self.kind, self.nbr, self.count, self.rho,
                             self.p, self.h, self.gx, self.gy, self.rho0, self.b_tait, self.gamma, self.normal[0],
                             self.normal[1], self.slip, self.packed)
        t_air = 0.0
        if self.air is not None and step_start:
            ta = time.perf_counter()
            labelled = self.n_steps % AIR_EVERY == 0
            if labelled:
                self._update_air()  # also the live pockets' shares at this state
            if self._node_cell.size:
                self._pocket_state(labelled)
            t_air = time.perf_counter() - ta
        K.fluid_rates(self.packed, self.kind, self.nbr, self.count, self.h, self.c0, self.rho0, self.delta,
                      self.nu, self.alpha, self.gx, self.gy, self.fill_lo, self._tic, self.ax, self.ay, self.dl)
        if self.air is None:
            return 0.0
        if self._node_cell.size:
            ta = time.perf_counter()
            A.ghost_forces(st[X], st[Y], st[MASS], self.rho, self.kind, self.nbr, self.count, self.h, self._pext,
                           self.ax, self.ay)
            t_air += time.perf_counter() - ta
        self.timers["air"] += t_air
        return t_air

    # --- trapped air (sph/air.py) ------------------------------------------------------------
    def _init_air(self, air: Section) -> None:
        from ..air import PocketTracker
        self.air = PocketTracker(air.p_atm, air.gamma, min_volume=AIR_MIN_CELLS * self.cell_size ** 2)
        ncell = self.ncx * self.ncy
        in_solid = self.scene.in_solid if self.scene.walls else (lambda xy: np.zeros(len(xy), bool))
        self._open_area, self._open_frac = A.open_cells(in_solid, self.grid_origin, self.cell_size, self.ncx, self.ncy)
        self._closed = (self._open_frac < 0.5).astype(np.int8)
        self._air_prev = np.zeros(ncell, dtype=np.int64)
        self._air_label = np.full(ncell, -1, dtype=np.int64)
        self._air_parent = np.zeros(3 * (ncell // 2 + self.ncy + 2) + 2, dtype=np.int64)
        self._pext = np.zeros(self.state.shape[1])
        self._near = np.zeros(ncell, dtype=np.int8)  # the cells near a pocket (the tensile-instability control's)
        self._set_pockets(np.zeros(0, np.int64), np.zeros(0, np.int64), [], np.zeros((0, A.NODE_SUB ** 2)))
        self.timers["air"] = 0.0

    def _set_pockets(self, node_cell, node_slot, pockets, share) -> None:
        """The nodes of the live pockets (cells, each one's slot), the pockets by slot and the
        nodes' liquid shares."""
        self._node_cell, self._node_slot, self._slot_pockets = node_cell, node_slot, pockets
        self._slot_v_atm = np.array([p.v_atm for p in pockets], dtype=float)
        self._slot_pressure = np.array([p.pressure for p in pockets], dtype=float)
        self._share = share

    def _pocket_state(self, fresh: bool) -> None:
        """Each live pocket's volume from the particles as they are now, its adiabatic gauge
        pressure, and the fluid particles it acts on (sph/air.py); ``fresh``: the nodes' shares
        are already those of this state (the labelling's)."""
        st = self.state
        ox, oy = self.grid_origin
        if not fresh:
            A.node_shares(self._node_cell, self._open_area, st[X], st[Y], self.kind, st[MASS], self.rho, self.start,
                          ox, oy, self.cell_size, self.ncx, self.ncy, self.h, self._share)
        vol = A.pocket_volumes(self._node_cell, self._node_slot, self._share, self._open_area, len(self._slot_pockets))
        tr = self.air
        p = tr.p_atm * ((self._slot_v_atm / np.maximum(vol, 1e-300)) ** tr.gamma - 1.0)
        self._slot_pressure = p
        for k, pocket in enumerate(self._slot_pockets):
            pocket.volume, pocket.pressure = float(vol[k]), float(p[k])
            pocket.max_pressure = max(pocket.max_pressure, pocket.pressure)
            pocket.min_volume_seen = min(pocket.min_volume_seen, pocket.volume)
        A.near_pressure(self._node_cell, self._node_slot, p, self._share, st[X], st[Y], self.kind, self.start, ox, oy,
                        self.cell_size, self.ncx, self.ncy, self.h, self._pext)
        self._tic[self._pext != 0.0] = 0  # a particle a pocket acts on is not inside the liquid

    def _update_air(self) -> None:
        """Label the void on the neighbour grid, measure each region's volume (sph/air.py), update
        the pockets (wallimpact.air), keep the live ones' nodes, and flag the particles inside the
        liquid for the tensile-instability control."""
        tracker = self.air
        st = self.state
        slots = sorted(tracker.live)
        slot_of = np.full(tracker.next_id + 1, -1, dtype=np.int64)
        for k, pid in enumerate(slots):
            slot_of[pid] = k
        n_cells, from_atm, overlap = A.label_void(self.start, self._closed, self.ncx, self.ncy, self._air_prev,
                                                  slot_of, len(slots), self._air_parent, self._air_label)
        n = len(n_cells)
        if n > 1 or slots:
            keep = np.ones(n, dtype=np.bool_)
            keep[0] = False  # the atmosphere
            cells, regions = A.pocket_nodes(self._air_label, keep, self._open_frac, self.ncx, self.ncy, A.RINGS)
            ox, oy = self.grid_origin
            share = np.zeros((cells.size, A.NODE_SUB ** 2))
            A.node_shares(cells, self._open_area, st[X], st[Y], self.kind, st[MASS], self.rho, self.start, ox, oy,
                          self.cell_size, self.ncx, self.ncy, self.h, share)
            vol = A.pocket_volumes(cells, regions, share, self._open_area, n)
            area = self.cell_size ** 2
            vol[0] = n_cells[0] * area
            # the shares that were atmosphere or a pocket, in the colour's measure of each region
            scale = vol / np.maximum(n_cells * area, 1e-300)
            atmosphere = np.zeros(n, dtype=np.bool_)
            atmosphere[0] = True
            ids, _ = tracker.update(self.time, vol, atmosphere, from_atm * area * scale,
                                    overlap[:, :len(slots)] * area * scale[:, None], slots)
            live = [int(r) for r in np.nonzero(ids > 0)[0]]
            slot_of_region = np.full(n, -1, dtype=np.int64)
            for k, r in enumerate(live):
                slot_of_region[r] = k
            sel = slot_of_region[regions] >= 0
            self._set_pockets(cells[sel], slot_of_region[regions[sel]], [tracker.live[int(ids[r])] for r in live],
                              share[sel])
        else:
            ids = np.zeros(n, dtype=np.int64)
            self._set_pockets(np.zeros(0, np.int64), np.zeros(0, np.int64), [], np.zeros((0, A.NODE_SUB ** 2)))
        A.cell_map(self._air_label, ids, self._air_prev, self._pcell, self._node_cell, self._node_slot,
                   self._slot_pressure)
        if self._node_cell.size:
            A.near_cells(self._node_cell, self.ncx, self.ncy, A.TIC_RINGS, self._near)
            A.tension_flags(st[X], st[Y], st[MASS], self.rho, self.kind, self.nbr, self.count, self.h, self._near,
                            self.grid_origin[0], self.grid_origin[1], self.cell_size, self.ncx, self._tic)
        else:
            self._tic[:] = 0
