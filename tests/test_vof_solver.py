"""Verification of the finite-volume VOF solver: exact cut-cell geometry, physical facts on
coarse grids (a few seconds each after compilation), and the run-loop integration."""

import math

import h5py
import numba
import numpy as np
import pytest

from wallimpact import config as C
from wallimpact import solvers
from wallimpact.probes import build_probes
from wallimpact.runner import make_simulation, run_case
from wallimpact.scene import build
from wallimpact.vof import kernels as K
from wallimpact.vof.grid import open_fractions
from wallimpact.vof.solver import VOFSolver

from .scenes import hammer, tank
from .simulate import simulate


# --- cut-cell geometry ------------------------------------------------------------------------
def _below_line_area(m, b, xa, xb, ya, yb):
    """Exact area of {xa<x<xb, ya<y<yb, y < m x + b}: the integrand clip(m x + b - ya, 0, h) is
    piecewise linear, so the trapezoidal rule between its breakpoints is exact."""
    h = yb - ya
    xs = [xa, xb]
    if m != 0.0:
        xs += [x for x in ((ya - b) / m, (yb - b) / m) if xa < x < xb]
    xs = sorted(xs)
    f = [min(max(m * x + b - ya, 0.0), h) for x in xs]
    return sum(0.5 * (f[k] + f[k + 1]) * (xs[k + 1] - xs[k]) for k in range(len(xs) - 1))


def _below_line_length_h(m, b, xa, xb, y):
    """Length of {xa < x < xb: y < m x + b} on a horizontal segment."""
    if m == 0.0:
        return (xb - xa) if y < b else 0.0
    xc = (y - b) / m
    if m > 0:
        return max(0.0, xb - max(xa, xc)) if xc < xb else 0.0
    return max(0.0, min(xb, xc) - xa) if xc > xa else 0.0


@pytest.mark.parametrize("angle_deg", [0.0, 5.0, 17.0, 30.0, 45.0, 60.0, 84.0, -20.0, -45.0])
def test_cut_cell_fractions_are_exact_for_a_straight_wall(angle_deg):
    """The solid above the line y = tan(a) x + b (a polygon much larger than the grid): every
    cell's open area fraction and every face's open length fraction equal the analytic values
    to 1e-12 (independent formulas: exact piecewise-linear integration)."""
    m, b = math.tan(math.radians(angle_deg)), 0.0123
    big = 50.0
    poly = np.array([[-big, m * -big + b], [big, m * big + b], [big, big * 3], [-big, big * 3]])
    dx, x0, y0, nx, ny = 0.1, -0.75, -0.8, 15, 16
    vol, au, av = open_fractions([poly], x0, y0, dx, nx, ny)
    for i in range(nx):
        for j in range(ny):
            xa, ya = x0 + i * dx, y0 + j * dx
            exact = _below_line_area(m, b, xa, xa + dx, ya, ya + dx) / (dx * dx)
            assert abs(vol[i, j] - exact) < 1e-12, (i, j, vol[i, j], exact)
    for i in range(nx + 1):
        for j in range(ny):
            x, ya = x0 + i * dx, y0 + j * dx
            exact = min(max(m * x + b - ya, 0.0), dx) / dx
            assert abs(au[i, j] - exact) < 1e-12
    for i in range(nx):
        for j in range(ny + 1):
            xa, y = x0 + i * dx, y0 + j * dx
            exact = _below_line_length_h(m, b, xa, xa + dx, y) / dx
            assert abs(av[i, j] - exact) < 1e-12
    # Some cells are really cut.
    assert np.sum((vol > 0) & (vol < 1)) >= nx - 1


def test_cut_cell_volumes_of_a_bent_wall_band_add_up():
    """The paper scene's solid (a floor and an inclined wall as one non-convex mitred band):
    the solid areas of all cells add up to the polygon's area (Sutherland-Hodgman clipping of a
    non-convex polygon by convex cells is exact for areas), and a 5 degree change of the wall
    changes the open volume smoothly (no staircase: the change is spread over many cut cells)."""
    def solid(angle):
        cfg = C.resolve({"solver": "vof", "scene": {"angle_deg": angle, "v0": 2.0}, "vof": {"dx": 0.05}})
        sc = build(cfg)
        poly = sc.walls[0].solid_polygon()
        x0, y0 = -7.0, -1.0
        nx, ny = int(8.0 / 0.05), int(3.0 / 0.05)
        vol, _, _ = open_fractions([poly], x0, y0, 0.05, nx, ny)
        return poly, 1.0 - vol

    for angle in (-30.0, 0.0, 25.0):
        poly, s = solid(angle)
        x, y = poly[:, 0], poly[:, 1]
        area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        assert abs(s.sum() * 0.05 ** 2 - area) < 1e-10 * area
    _, s20 = solid(20.0)
    _, s25 = solid(25.0)
    changed = np.abs(s25 - s20) > 1e-9
    assert changed.sum() > 20
    assert np.any((np.abs(s25 - s20) > 1e-3) & (np.abs(s25 - s20) < 0.5))


def test_plic_strip_geometry_matches_the_line():
    """The PLIC line of a cell holds exactly its F, and a strip's liquid area is between 0 and
    the strip's area and adds up over complementary strips."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        nx_, ny_ = rng.random(2)
        nx_, ny_ = nx_ / (nx_ + ny_), ny_ / (nx_ + ny_)
        f = rng.random()
        alpha = K.plic_alpha(nx_, ny_, f)
        assert abs(K.rect_area_below(nx_, ny_, alpha, 1.0, 1.0) - f) < 1e-12
        s = rng.random() * 0.5
        a = K.rect_area_below(nx_, ny_, alpha, s, 1.0)
        assert -1e-15 <= a <= s + 1e-15


# --- physics ------------------------------------------------------------------------------------
def _run(cfg, spacing=None, every=None):
    return simulate(cfg, spacing=spacing or cfg.vof.dx, every=every)


def _liquid_speed(solver):
    """Max |u| over open faces next to a cell holding liquid (F >= 1/2)."""
    F = solver.F
    wet = F >= 0.5
    wu = np.zeros(solver.u.shape, bool)
    wu[:-1] |= wet
    wu[1:] |= wet
    wv = np.zeros(solver.v.shape, bool)
    wv[:, :-1] |= wet
    wv[:, 1:] |= wet
    return max(np.abs(solver.u[wu & (solver.grid.au > 0)]).max(), np.abs(solver.v[wv & (solver.grid.av > 0)]).max())


@pytest.mark.parametrize("depth", [0.5, 0.515])
def test_tank_at_rest_is_hydrostatic_without_spurious_currents(depth):
    """A tank at rest (H = 0.5 m on a cell face, or 0.515 m: the top cell 3/4 full; c0 = 30 m/s,
    dx = 0.02 m, 1 s = 1500 steps): the floor pressure is rho0 g H within 1% and the liquid
    does not move faster than 1 mm/s.  The initial hydrostatic state is a discrete
    equilibrium (the pressure gradient over rho0 balances gravity face by face, and the
    free-surface face places p = 0 at the reconstructed surface height), so both hold to
    round-off; the bounds are the issue's."""
    cfg = C.resolve(tank(solver="vof", c0=30.0, t_end=1.0, depth=depth), {"vof.dx": 0.02})
    solver, rec, speeds = _run(cfg, every=_liquid_speed)
    res = rec.result(0.005)["series"]
    floor = res["pressure_mean"].mean(axis=1)
    expected = 1000.0 * 9.81 * depth
    assert np.all(np.abs(floor / expected - 1) < 0.01)
    assert max(speeds) < 1e-3
    d = solver.diagnostics()
    assert d["escaped_mass_fraction"] == 0 and d["n_in_walls"] == 0


def _slope_tank(slope_deg=45.0, depth=0.5, dx=0.02, c0=30.0, t_end=0.5):
    """A tank whose right wall is a slope of slope_deg through the cells (a beach): the liquid
    box reaches into the (thick) wall and fills the open part below y = depth.  Probes on the
    floor and along the slope."""
    t = math.tan(math.radians(slope_deg))
    foot = 0.61  # not on a grid line: the slope cuts cells
    top = 0.9
    return {
        "name": "slope_tank", "solver": "vof",
        "scene": {"kind": "custom", "gravity": 9.81, "wall_thickness": 0.5,
                  "fluid": [{"box": [0.0, 0.0, foot + depth / t + 0.1, depth], "velocity": [0.0, 0.0]}],
                  "walls": [[[0.0, top], [0.0, 0.0], [foot, 0.0], [foot + top / t, top]]],
                  "probes": [[[0.1, 0.0], [0.5, 0.0]], [[foot, 0.0], [foot + 0.8 * depth / t, 0.8 * depth]]]},
        "fluid": {"c0": c0}, "vof": {"dx": dx},
        "run": {"t_end": t_end, "sample_dt": 0.001},
    }


@pytest.mark.parametrize("slope_deg", [45.0, 30.0, 63.0])
def test_tank_with_a_cut_cell_slope_is_hydrostatic(slope_deg):
    """Beside a 45 (30, 63) degree wall that cuts the cells (FAVOR fractions): the wall pressure along
    the slope and on the floor is rho0 g (H - y) within 1% of rho0 g H, and no spurious
    currents (< 1 mm/s) over 0.5 s.  The probe samples the liquid cells 0.5 dx along the
    normal and carries their pressure hydrostatically to the wall point, which is exact for a
    hydrostatic field."""
    cfg = C.resolve(_slope_tank(slope_deg))
    solver, rec, speeds = _run(cfg, every=_liquid_speed)
    res = rec.result(0.005)["series"]
    y = solver.probes.xy[:, 1]
    expected = 1000.0 * 9.81 * (0.5 - y)
    scale = 1000.0 * 9.81 * 0.5
    p = res["pressure_mean"]
    assert np.abs(p - expected[None, :]).max() / scale < 0.01
    assert max(speeds) < 1e-3


def test_water_hammer_gives_rho0_c0_v():
    """A column touching an end wall at v = 0.2 m/s (c0 = 20 m/s, no gravity): the wall pressure
    averaged over the plateau (0.01 - 0.085 s < 2L/c0 = 0.1 s) is rho0 c0 v = 4000 Pa within 2%
    (the linear acoustic equation of state makes Joukowsky exact; what is left is the ringing
    of the discrete front)."""
    cfg = C.resolve(hammer(solver="vof", t_end=0.09), {"vof.dx": 0.01})
    solver, rec, _ = _run(cfg)
    res = rec.result(0.005)["series"]
    t = res["time"]
    plateau = res["pressure_mean"][(t > 0.01) & (t < 0.085)].mean()
    assert abs(plateau / 4000.0 - 1) < 0.02
    assert solver.diagnostics()["mass"] == pytest.approx(100.0, rel=1e-12)


@pytest.mark.parametrize("pressure,mass_tol", [("explicit", 1e-6), ("split", 1e-12)])
@pytest.mark.parametrize("angle", [45.0, -45.0])
def test_paper_scene_extremes_conserve_mass(angle, pressure, mass_tol):
    """alpha = +-45 deg, v0 = 6 m/s, coarse (dx = 0.04 m, a 1 m block, c0 = 20 v0 = 120 m/s,
    0.1 s), the explicit and the split-explicit step: liquid mass conserved to 1e-6 relative (it
    is the sum of one flux array's differences: round-off; the split step's fluxes are one value
    per face for both its cells: 1e-12), F in [0, 1], nothing non-finite, positive finite wall
    peak: both steps are stable at the extremes.

    At +45 deg the wall leans over the block and traps a void between the block, the floor and
    the wall; with no air modelled it implodes at p = 0 at about 0.054 s, and the closing jets
    (~50 m/s, Mach 0.4 at this reduced c0) compress single cells by up to ~30%: the density
    guard is raised to 0.5 for that case only (-45 deg stays below 0.01)."""
    guard = 0.5 if angle > 0 else 0.2
    cfg = C.resolve({"solver": "vof", "scene": {"angle_deg": angle, "v0": 6.0, "length": 1.0},
                     "fluid": {"c0": 120.0}, "vof": {"dx": 0.04, "pressure": pressure},
                     "run": {"t_end": 0.1, "sample_dt": 0.001, "max_density_error": guard}})
    ranges = []

    def check(s):
        ranges.append((float(s.F.min()), float(s.F.max()), bool(np.isfinite(s.M).all()),
                       bool(np.isfinite(s.u).all() and np.isfinite(s.v).all())))

    solver, rec, _ = _run(cfg, spacing=0.005, every=check)
    fmin = min(r[0] for r in ranges)
    fmax = max(r[1] for r in ranges)
    assert fmin >= 0.0 and fmax <= 1.0
    assert all(r[2] and r[3] for r in ranges)
    d = solver.diagnostics()
    assert abs(d["mass"] - solver.mass0) / solver.mass0 < mass_tol
    peak = rec.result(0.005)["summary"]["peak_pressure_pa"]
    assert np.isfinite(peak) and peak > 0


def test_translation_of_a_square_keeps_its_shape():
    """A 0.2 m square of liquid carried at (1, 0.5) m/s with no gravity for 0.2 s (20 x 10 cells at
    dx = 0.01): its mass is conserved to round-off and the L1 shape error
    sum |F - F_exact| dx^2 / area stays below 3% (measured 1.1%: the PLIC fluxes keep the
    corners within a cell; an algebraic first-order upwind scheme smears it by tens of %)."""
    tree = {"name": "square", "solver": "vof",
            "scene": {"kind": "custom", "gravity": 0.0,
                      "fluid": [{"box": [0.1, 0.1, 0.3, 0.3], "velocity": [1.0, 0.5]}],
                      "walls": [[[0.0, -0.05], [0.7, -0.05]]],
                      "probes": [[[0.0, -0.05], [0.7, -0.05]]]},
            "fluid": {"c0": 20.0, "nu": 0.0}, "vof": {"dx": 0.01},
            "run": {"t_end": 0.2, "sample_dt": 0.01}}
    cfg = C.resolve(tree)
    solver, _, _ = _run(cfg)
    g = solver.grid
    exact = np.zeros(g.shape)
    x0e, y0e = 0.1 + 1.0 * solver.time, 0.1 + 0.5 * solver.time
    xa = g.x0 + np.arange(g.nx) * g.dx
    ya = g.y0 + np.arange(g.ny) * g.dx
    wx = np.clip(np.minimum(xa + g.dx, x0e + 0.2) - np.maximum(xa, x0e), 0, None)
    wy = np.clip(np.minimum(ya + g.dx, y0e + 0.2) - np.maximum(ya, y0e), 0, None)
    exact = np.outer(wx, wy) / g.dx ** 2
    err = np.abs(solver.F - exact).sum() * g.dx ** 2 / 0.04
    print(f"square translation L1 shape error {err:.4f}")
    assert err < 0.03
    assert abs(solver.diagnostics()["mass"] / solver.mass0 - 1) < 1e-12


def test_paper_scene_peak_is_of_the_order_of_the_sph_solver():
    """alpha = 0, v0 = 4 m/s, a 1 m block, c0 = 80 m/s, 0.03 s, dx = d0 = 0.02 m: the VOF and the
    SPH peak wall pressure and peak force agree within a factor of 3, and the VOF peak is the
    water-hammer value rho0 c0 v0 = 320 kPa within 25% (a vertical face meeting a vertical
    wall; measured 345 kPa, SPH 650 kPa: its kernel-smoothed impact overshoots)."""
    peaks = {}
    for solver, res in (("vof", {"vof": {"dx": 0.02}}), ("sph", {"sph": {"d0": 0.02}})):
        tree = {"solver": solver, "scene": {"angle_deg": 0.0, "v0": 4.0, "length": 1.0},
                "fluid": {"c0": 80.0}, "run": {"t_end": 0.03, "sample_dt": 0.001}, **res}
        s = run_case(C.resolve(tree), out_dir=None, progress=False)
        peaks[solver] = (s["peak_pressure_pa"], s["peak_force_n_per_m"])
    ratio_p = peaks["vof"][0] / peaks["sph"][0]
    ratio_f = peaks["vof"][1] / peaks["sph"][1]
    assert 1 / 3 < ratio_p < 3 and 1 / 3 < ratio_f < 3
    assert abs(peaks["vof"][0] / 320e3 - 1) < 0.25


def test_no_wall_pressure_before_the_liquid_arrives():
    """Single phase: nothing is squeezed out of the gap, so until the block's front (0.02 m
    away at 4 m/s) reaches the wall at t = 5 ms the wall reads 0, or at most the hydrostatic
    pressure rho0 g h0 of the liquid entering the wall's cells (they are dx = 0.02 m wide, so
    the front reaches their centres at 2.5 ms); then the water hammer.  (In the two-phase peer run the
    largest pressure came before contact, from air squeezed out of the gap.)"""
    cfg = C.resolve({"solver": "vof", "scene": {"angle_deg": 0.0, "v0": 4.0, "length": 1.0},
                     "fluid": {"c0": 80.0}, "vof": {"dx": 0.02},
                     "run": {"t_end": 0.012, "sample_dt": 0.0005}})
    solver, rec, _ = _run(cfg, spacing=0.01)
    res = rec.result(0.005)["series"]
    t, p = res["time"], res["pressure"]
    assert np.all(p[t + 0.0005 <= 0.002] == 0.0)
    assert p[t + 0.0005 <= 0.0045].max() <= 1000.0 * 9.81 * 0.5
    assert p[t > 0.006].max() > 0.5 * 1000.0 * 80.0 * 4.0


def test_liquid_leaving_the_domain_is_accounted_for():
    """A block sliding at 3 m/s off the open end of a floor: it leaves through the domain edge
    (beyond it is void, nothing comes back), ``escaped_mass_fraction`` is the mass fraction that left, and
    the mass in the domain plus what left is the initial mass to round-off."""
    tree = {"name": "out", "solver": "vof",
            "scene": {"kind": "custom", "gravity": 9.81,
                      "fluid": [{"box": [0.2, 0.0, 0.7, 0.2], "velocity": [-3.0, 0.0]}],
                      "walls": [[[0.0, 0.0], [1.0, 0.0], [1.0, 0.3]]], "probes": [[[1.0, 0.0], [1.0, 0.3]]]},
            "fluid": {"c0": 30.0}, "vof": {"dx": 0.02}, "run": {"t_end": 0.4, "sample_dt": 0.01}}
    solver, _, _ = _run(C.resolve(tree))
    d = solver.diagnostics()
    assert d["escaped_mass_fraction"] > 0.9
    assert d["mass_in_domain"] / solver.mass0 == pytest.approx(1 - d["escaped_mass_fraction"], abs=1e-12)
    assert abs(d["mass"] / solver.mass0 - 1) < 1e-12


# --- run loop integration -----------------------------------------------------------------------
def test_runner_writes_a_vof_case(tmp_path):
    """`run_case` with the VOF solver: the same summary keys as SPH with n_cells, an HDF5 file
    with the wall series, float32 cell snapshots (x, y 1D; fields as [ny, nx] images) and the
    wall outline as points."""
    assert solvers.get("vof").solver_class() is VOFSolver
    cfg = C.resolve({"solver": "vof", "scene": {"angle_deg": -30.0, "v0": 4.0, "length": 1.0},
                     "fluid": {"c0": 80.0}, "vof": {"dx": 0.05},
                     "run": {"t_end": 0.02, "sample_dt": 0.001, "snapshot_dt": 0.01}})
    s = run_case(cfg, out_dir=tmp_path)
    assert s["n_cells"] > 0 and s["n_steps"] > 0
    assert s["mass_relative_change"] == pytest.approx(0.0, abs=1e-12)
    assert s["peak_pressure_pa"] > 0
    with h5py.File(s["output"], "r") as f:
        assert f.attrs["solver"] == "vof" and f.attrs["status"] == "complete"
        snap = f["snapshots/00001"]
        nx, ny = snap["x"].shape[0], snap["y"].shape[0]
        for key in ("p", "u", "v", "F", "open_volume"):
            assert snap[key].shape == (ny, nx) and snap[key].dtype == np.float32
        assert np.all((snap["F"][:] >= 0) & (snap["F"][:] <= 1))
        assert f["wall/pressure"].shape[1] == f["wall/s"].shape[0]
        assert f["geometry/x"].shape == f["geometry/y"].shape and f["geometry/x"].shape[0] > 10


def test_blow_up_raises_a_simulation_error():
    """Three times the stable step makes the explicit acoustic step unstable: the run loop's
    blow-up check stops the run with a SimulationError naming the time, the step and the cause,
    long before anything is written as a result."""
    from wallimpact.errors import SimulationError

    class Reckless(VOFSolver):
        def stable_dt(self):
            return 3.0 * super().stable_dt()

    cfg = C.resolve(hammer(solver="vof", t_end=0.09), {"vof.dx": 0.01, "vof.cfl": 0.6})
    scene = build(cfg)
    probes = build_probes(scene, 0.01)
    solver = Reckless(scene, cfg.fluid, cfg.vof, probes)
    sim = make_simulation(cfg, solver)
    failure = r"numerical failure at t = .* \(step \d+\): (max \|rho/rho0 - 1\||\d+ cells)"
    with pytest.raises(SimulationError, match=failure):
        sim.run()
    assert solver.time < cfg.run.t_end


def test_non_liquid_face_velocities_are_limited():
    """A ballistic face (code 1) next to liquid takes the liquid's velocity; one far from it,
    holding a runaway value, is cut to the fastest liquid face plus the free-fall speed."""
    from wallimpact.vof import kernels as VK

    w = np.zeros((8, 8))
    code = np.zeros((8, 8), dtype=np.int8)
    aper = np.ones((8, 8))
    gen = np.zeros((8, 8), dtype=np.int16)
    w[2, 2], code[2, 2] = 1.5, 2       # liquid
    w[6, 6], code[6, 6] = 1e10, 1      # ballistic spray, far from the liquid
    rows = np.zeros((7, 2), dtype=np.int64)  # w as the u faces of a 7 x 8 grid, all visited
    rows[:, 1] = 8
    vmax = VK.extrapolate(w, w, aper, code, 2, gen, 3.0, rows, 0, np.zeros(8), np.array([0, 7], dtype=np.int64))
    assert w[2, 2] == 1.5
    assert abs(w[6, 6]) <= 1.5 + 3.0 and vmax <= 4.5


@pytest.mark.parametrize("k", [1, 2, 3, 8])
def test_balanced_split_covers_the_rows_with_equal_work(k):
    """The blocks of rows the kernels give the threads are contiguous, cover every row once and
    differ in work by at most one row's work (a row's cells + 4) from an equal share."""
    from wallimpact.vof import kernels as VK

    rng = np.random.default_rng(k)
    nx = 200
    rows = np.zeros((nx, 2), dtype=np.int64)
    rows[:, 0] = rng.integers(0, 50, nx)
    rows[:, 1] = rows[:, 0] + rng.integers(-5, 120, nx)  # some rows empty
    rows[40:70, 1] = rows[40:70, 0] + 400                # a heavy band, as near the wall
    out = np.zeros(k + 1, dtype=np.int64)
    VK.balanced_split(rows, out)
    assert out[0] == 0 and out[-1] == nx and np.all(np.diff(out) >= 0)
    work = np.maximum(rows[:, 1] - rows[:, 0], 0) + 4
    shares = np.array([work[a:b].sum() for a, b in zip(out[:-1], out[1:])])
    assert shares.sum() == work.sum()
    assert np.all(np.abs(shares - work.sum() / k) <= work.max())


@pytest.mark.parametrize("pressure,n_steps", [("explicit", 400), ("split", 150)])
def test_results_do_not_depend_on_threads_or_row_blocks(monkeypatch, pressure, n_steps):
    """alpha = +45 deg, v0 = 6 m/s, dx = 0.04 m, through the impact (400 explicit steps, or 150
    split-explicit ones): one thread and one block of rows, two threads with two blocks, and two
    threads with five blocks give the same mass, velocities, pressure and escaped mass to the bit
    (each row is computed on its own; reductions go through per-row arrays; in the split step
    each face's flux is written by one cell)."""
    import wallimpact.vof.solver as S

    cfg = C.resolve({"solver": "vof", "scene": {"angle_deg": 45.0, "v0": 6.0, "length": 1.0},
                     "fluid": {"c0": 120.0}, "vof": {"dx": 0.04, "pressure": pressure},
                     "run": {"max_density_error": 0.5}})
    monkeypatch.setattr(S, "MIN_PARALLEL_CELLS", 0)  # every step parallel, small as the grid is
    scene = build(cfg)
    probes = build_probes(scene, 0.04)
    threads = numba.get_num_threads()
    results = []
    try:
        two = min(2, numba.config.NUMBA_NUM_THREADS)
        ask = numba.get_num_threads
        for n_threads, blocks in ((1, 1), (two, two), (two, 5)):
            numba.set_num_threads(n_threads)
            # more blocks than threads: the solver makes one block per thread it is told of
            monkeypatch.setattr(S.numba, "get_num_threads", ask if blocks == n_threads else (lambda b=blocks: b))
            solver = VOFSolver(scene, cfg.fluid, cfg.vof, probes)
            for _ in range(n_steps):
                solver.advance(solver.stable_dt())
            assert solver._split.shape[0] == blocks + 1
            results.append((solver.M.copy(), solver.u.copy(), solver.v.copy(), solver.p.copy(),
                            np.array(solver.escaped_mass)))
        monkeypatch.setattr(S.numba, "get_num_threads", ask)
    finally:
        numba.set_num_threads(threads)
    for other in results[1:]:
        assert all(np.array_equal(a, b) for a, b in zip(results[0], other))
