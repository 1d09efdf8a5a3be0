"""Unit tests of the SPH building blocks: kernel, neighbour search, particle generation."""

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from wallimpact.sph import kernels as K


def test_wendland_normalised_and_gradient_consistent():
    h = 0.013
    # Radial quadrature of 2 pi r W(r): must integrate to 1 (error of the midpoint rule ~1e-8).
    r = np.linspace(0, 2 * h, 200001)
    rm = 0.5 * (r[1:] + r[:-1])
    w, f = K.kernel_values(rm, h)
    assert abs(np.sum(2 * math.pi * rm * w) * (r[1] - r[0]) - 1.0) < 1e-6
    # F = W'/r against a central difference of W.
    rr = np.linspace(0.05 * h, 1.95 * h, 50)
    eps = 1e-7 * h
    wp, _ = K.kernel_values(rr + eps, h)
    wm, _ = K.kernel_values(rr - eps, h)
    _, f = K.kernel_values(rr, h)
    np.testing.assert_allclose(f * rr, (wp - wm) / (2 * eps), rtol=1e-5)
    # Compact support.
    w2, f2 = K.kernel_values(np.array([2 * h, 2.5 * h]), h)
    assert np.all(w2 == 0) and np.all(f2 == 0)


def test_lattice_sum_and_gradient_moment():
    """On a square lattice with h = 1.3 d0: sum_j V_j W_ij = 1 within 1.5% (it is 1.0105 for
    Wendland C2 at h = 1.3 d0), sum V_j grad W = 0, and sum_j V_j (x_j - x_i) grad W = I (the
    gradient consistency) within 3% (it is 0.974 at h = 1.3 d0)."""
    d0, h = 0.01, 0.013
    g = (np.arange(-5, 6) * d0)
    xx, yy = np.meshgrid(g, g)
    dx, dy = -xx.ravel(), -yy.ravel()  # x_i - x_j with i at the origin
    r = np.hypot(dx, dy)
    w, f = K.kernel_values(r, h)
    vol = d0 * d0
    assert abs(np.sum(vol * w) - 1) < 0.015
    assert abs(np.sum(vol * f * dx)) < 1e-12
    m_xx = np.sum(vol * (-dx) * f * dx)
    m_xy = np.sum(vol * (-dx) * f * dy)
    assert abs(m_xx - 1) < 0.03 and abs(m_xy) < 1e-12


def test_neighbour_list_matches_brute_force():
    rng = np.random.default_rng(3)
    n = 3000
    x, y = rng.uniform(0, 1, n), rng.uniform(0, 0.5, n)
    kind = np.zeros(n, dtype=np.int8)
    kind[rng.uniform(size=n) < 0.2] = K.WALL
    kind[rng.uniform(size=n) < 0.05] = K.ESCAPED
    support = 0.04
    ncx, ncy = int(1 / support) + 1, int(0.5 / support) + 1
    cell = K.assign_cells(x, y, kind, 0.0, 0.0, support, ncx, ncy)
    order, start = K.counting_sort(cell, ncx * ncy + 1)
    assert np.all(np.diff(cell[order]) >= 0)
    x, y, kind = x[order], y[order], kind[order]
    nbr = np.zeros((n, 64), dtype=np.int32)
    count = np.zeros(n, dtype=np.int64)
    mx = K.build_neighbours(x, y, kind, start, 0.0, 0.0, support, ncx, ncy, support, nbr, count)
    assert mx <= 64
    tree = cKDTree(np.column_stack([x, y]))
    for i in range(n):
        if kind[i] == K.ESCAPED:
            assert count[i] == 0
            continue
        expect = {j for j in tree.query_ball_point([x[i], y[i]], support) if j != i and kind[j] != K.ESCAPED
                  and np.hypot(x[i] - x[j], y[i] - y[j]) < support}
        if kind[i] == K.WALL:
            expect = {j for j in expect if kind[j] == K.FLUID}
        assert set(nbr[i, :count[i]]) == expect


def test_neighbour_list_reports_overflow():
    x = np.zeros(10) + 0.5
    y = np.linspace(0.5, 0.5001, 10)
    kind = np.zeros(10, dtype=np.int8)
    cell = K.assign_cells(x, y, kind, 0.0, 0.0, 0.1, 10, 10)
    order, start = K.counting_sort(cell, 101)
    nbr = np.zeros((10, 4), dtype=np.int32)
    count = np.zeros(10, dtype=np.int64)
    mx = K.build_neighbours(x[order], y[order], kind, start, 0.0, 0.0, 0.1, 10, 10, 0.1, nbr, count)
    assert mx == 9  # the caller grows the list when mx > width


@pytest.mark.parametrize("angle", [-45.0, 0.0, 30.0, 45.0])
def test_particles_fill_block_and_walls_without_overlap(angle):
    from wallimpact import config as C
    from wallimpact import scene as S
    from wallimpact.sph.solver import fluid_particles, wall_particles

    cfg = C.resolve({"scene": {"angle_deg": angle, "length": 1.0}, "sph": {"d0": 0.02}, "run": {"t_end": 0.1}})
    sc = S.build(cfg)
    x, y, u, v, logr, mass = fluid_particles(sc, 0.02, 1000.0, 1400.0, 7.0)
    assert len(x) == 50 * 25 and np.all(u == cfg.scene.v0)
    # Hydrostatic initial pressure: p = B expm1(gamma l) = rho0 g (h0 - y).
    b = 1400.0 ** 2 * 1000.0 / 7.0
    np.testing.assert_allclose(b * np.expm1(7 * logr), 1000 * 9.81 * (0.5 - y), rtol=1e-9, atol=1e-9)
    w, _ = wall_particles(sc.walls, 0.02, 3)
    assert not sc.in_solid(np.column_stack([x, y])).any()
    band = S.Wall(sc.walls[0].points, max(sc.walls[0].thickness, 3 * 0.02)).solid_polygon()
    assert S.points_in_polygon(band, w, radius=-1e-9).all()
    # No two wall particles closer than 0.6 d0; the band is three layers deep everywhere along the walls.
    d, _ = cKDTree(w).query(w, k=2)
    assert d[:, 1].min() >= 0.6 * 0.02 - 1e-12


def test_parallel_counting_sort_is_the_stable_sort_and_step_limits_are_exact():
    """The chunked counting sort against numpy's stable argsort on 50,000 particles in 9,000
    cells (several chunks), identical on 1 and 2 threads; the chunked step limits against the
    brute-force maxima over the fluid particles."""
    import numba

    rng = np.random.default_rng(5)
    n, ncells = 50_000, 9_000
    cell = rng.integers(0, ncells, n)
    ref = np.argsort(cell, kind="stable")
    threads = numba.get_num_threads()
    try:
        for t in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
            numba.set_num_threads(t)
            order, start = K.counting_sort(cell, ncells, t)
            assert np.array_equal(order, ref)
            assert np.array_equal(start, np.concatenate([[0], np.cumsum(np.bincount(cell, minlength=ncells))]))
    finally:
        numba.set_num_threads(threads)
    kind = np.where(rng.uniform(size=n) < 0.1, K.WALL, K.FLUID).astype(np.int8)
    u, v, ax, ay, dl = (rng.normal(size=n) for _ in range(5))
    logr = rng.normal(scale=0.01, size=n)
    f = kind == K.FLUID
    got = K.step_limits(kind, u, v, ax, ay, logr, dl, 2)
    want = (np.hypot(u, v)[f].max(), np.hypot(ax, ay)[f].max(), np.abs(np.expm1(logr[f])).max(), np.abs(dl[f]).max())
    assert np.allclose(got, want, rtol=1e-14, atol=0)
