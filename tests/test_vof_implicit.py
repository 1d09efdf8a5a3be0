"""The semi-implicit (theta-scheme) acoustic pressure of the VOF solver: the linear solver
against a direct solve, the water hammer, the tank at rest, the explicit limit, and the paper
scene at its extremes (wallimpact/vof/pressure.py)."""

import numba
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from wallimpact import config as C
from wallimpact.vof import pressure as P

from .scenes import hammer, tank
from .test_vof_solver import _liquid_speed, _run


def _helmholtz(nx=30, ny=20, diag_weight=0.05, seed=1):
    """A Helmholtz matrix in the solver's WIDTH-per-row layout on a masked grid with random
    face openings (as assemble builds it): rows, indices, data, diag."""
    rng = np.random.default_rng(seed)
    inside = rng.random((nx, ny)) > 0.15
    idx = -np.ones((nx, ny), dtype=np.int64)
    idx[inside] = np.arange(inside.sum())
    n = int(inside.sum())
    indices = np.repeat(np.arange(n), P.WIDTH)
    data = np.zeros(P.WIDTH * n)
    wu = 0.2 + 0.8 * rng.random((nx + 1, ny))  # face openings, one per face: a symmetric matrix
    wv = 0.2 + 0.8 * rng.random((nx, ny + 1))
    for i in range(nx):
        for j in range(ny):
            k = idx[i, j]
            if k < 0:
                continue
            d = diag_weight * (0.5 + rng.random())
            faces = (((i - 1, j), wu[i, j]), ((i + 1, j), wu[i + 1, j]), ((i, j - 1), wv[i, j]),
                     ((i, j + 1), wv[i, j + 1]))
            for e, ((a, b), w) in enumerate(faces):
                if not (0 <= a < nx and 0 <= b < ny):
                    continue  # a wall
                if idx[a, b] >= 0:
                    indices[P.WIDTH * k + 1 + e] = idx[a, b]
                    data[P.WIDTH * k + 1 + e] = -w
                    d += w
                else:
                    d += w / 0.7  # a free-surface neighbour: P = 0 at 0.7 dx
            data[P.WIDTH * k] = d
    diag = data[::P.WIDTH].copy()
    return n, indices, data, diag


def test_pcg_matches_a_direct_solve_and_does_not_depend_on_the_threads():
    """Jacobi-PCG on a 500-cell masked Helmholtz system (the acoustic Courant number ~4: a
    diagonal weight 1/16) against scipy's sparse LU: equal to 1e-9 relative (the CG tolerance
    is 1e-12 on the residual; the condition number is ~10^3), and the same bits on 1 and on 2
    threads (the dot products are summed block by block in a fixed order)."""
    n, indices, data, diag = _helmholtz(diag_weight=1 / 16)
    A = sp.csr_matrix((data, indices, np.arange(0, P.WIDTH * n + 1, P.WIDTH)), shape=(n, n))
    assert abs(A - A.T).max() < 1e-15
    b = np.random.default_rng(2).normal(size=n)
    ref = spla.spsolve(A.tocsc(), b)
    results = []
    threads = numba.get_num_threads()
    try:
        for t in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
            numba.set_num_threads(t)
            x = np.zeros(n)
            it = P.pcg(indices, data, diag, b, x, 1e-12, 5000)
            assert 0 < it < 5000
            results.append(x)
    finally:
        numba.set_num_threads(threads)
    assert np.linalg.norm(results[0] - ref) / np.linalg.norm(ref) < 1e-9
    assert all(np.array_equal(results[0], x) for x in results[1:])


def _hammer_plateau(over):
    cfg = C.resolve(hammer(solver="vof", t_end=0.09), {"vof.dx": 0.01, **over})
    solver, rec, _ = _run(cfg)
    res = rec.result(0.005)["series"]
    t = res["time"]
    return solver, res["pressure_mean"][(t > 0.01) & (t < 0.085)].mean()


@pytest.mark.parametrize("theta,acfl,tol", [(0.5, 1.0, 0.001), (0.5, 4.0, 0.003), (1.0, 1.0, 0.002)])
def test_implicit_water_hammer_keeps_the_explicit_plateau(theta, acfl, tol):
    """The 1D column of test_vof_solver (rho0 c0 v = 4000 Pa; the explicit step's plateau is
    4009.5 Pa, within 0.24% of it) with the semi-implicit pressure: the plateau mean is the
    explicit one within 0.1% with Crank-Nicolson at c0 dt / dx = 1 (measured: equal to 1e-5),
    0.3% at 4 (+0.2%: it keeps the plateau, ringing by +-14% about it) and 0.2% with backward
    Euler at 1 (-0.11%: its first-order smearing of the front, ~c0 dt, enters the mean), in
    1/(2 acoustic_cfl) of the explicit step count; the mass is conserved to round-off."""
    explicit, ref = _hammer_plateau({})
    solver, plateau = _hammer_plateau({"vof.pressure": "implicit", "vof.theta": theta, "vof.acoustic_cfl": acfl})
    assert abs(plateau / ref - 1) < tol
    assert abs(ref / 4000.0 - 1) < 0.005
    assert solver.n_steps <= explicit.n_steps / (2 * acfl) * 1.05
    assert solver.diagnostics()["mass"] == pytest.approx(100.0, rel=1e-12)


def test_implicit_tank_at_rest_is_hydrostatic():
    """The tank of test_vof_solver (top cell 3/4 full) with Crank-Nicolson at c0 dt / dx = 4:
    the floor pressure is rho0 g H within 1% and the liquid moves slower than 1 mm/s (measured
    1.5e-5 and 7e-6 m/s: the CG tolerance, 1e-6 on the residual, is what is left of the
    explicit step's round-off equilibrium)."""
    cfg = C.resolve(tank(solver="vof", c0=30.0, t_end=1.0, depth=0.515),
                    {"vof.dx": 0.02, "vof.pressure": "implicit", "vof.acoustic_cfl": 4.0})
    solver, rec, speeds = _run(cfg, every=_liquid_speed)
    floor = rec.result(0.005)["series"]["pressure_mean"].mean(axis=1)
    assert np.all(np.abs(floor / (1000.0 * 9.81 * 0.515) - 1) < 0.01)
    assert max(speeds) < 1e-3


@pytest.mark.parametrize("angle", [45.0, -45.0])
def test_implicit_paper_scene_extremes_conserve_mass(angle):
    """The paper scene at +-45 deg, v0 = 6 m/s, dx = 0.04 m, c0 = 120 m/s, 0.2 s, Crank-Nicolson
    at c0 dt / dx = 2: no NaN, F in [0, 1], the liquid mass (in the domain plus what left it)
    conserved to 1e-12, density bounded by the guard."""
    tree = {"solver": "vof", "scene": {"angle_deg": angle, "v0": 6.0}, "fluid": {"c0": 120.0},
            "vof": {"dx": 0.04, "pressure": "implicit", "acoustic_cfl": 2.0},
            "run": {"t_end": 0.2, "max_density_error": 0.9}}
    cfg = C.resolve(tree)
    solver, _, _ = _run(cfg, spacing=0.02)
    assert np.all(np.isfinite(solver.M)) and np.all(np.isfinite(solver.u)) and np.all(np.isfinite(solver.v))
    assert solver.F.min() >= 0.0 and solver.F.max() <= 1.0
    d = solver.diagnostics()
    assert abs(d["mass"] / solver.mass0 - 1) < 1e-12
    assert solver._implicit.solves >= solver.n_steps
