"""The SPH air model's kernels (wallimpact/sph/air.py) against brute-force references.

The kernels visit only the 5 x 5 neighbour-grid cells around a node (the kernel's support, 2h,
is two cells of side h) and each node's block once for all its sub-cells; the references below
loop over every particle and every pair, so a particle missed by the block, a sub-cell mixed up
with another or a node set that is not the one specified would show.
"""

import numpy as np
import pytest

from wallimpact.sph import air as A
from wallimpact.sph import kernels as K


def _particles(rng, n, ncx, ncy, cs):
    """n particles of volume about (cs / 1.3)^2 (h = 1.3 d0) over the left 60% of the grid: the
    right part is void, so that the nodes see a liquid, a surface and a void."""
    x = rng.uniform(0.0, 0.6 * ncx * cs, n)
    y = rng.uniform(0.0, ncy * cs, n)
    kind = np.where(rng.random(n) < 0.3, K.WALL, K.FLUID).astype(np.int8)
    kind[rng.random(n) < 0.05] = K.ESCAPED
    mass = rng.uniform(0.8, 1.2, n) * (cs / 1.3) ** 2 * 1000.0
    rho = rng.uniform(990.0, 1010.0, n)
    cell = K.assign_cells(x, y, kind, 0.0, 0.0, cs, ncx, ncy)
    order, start = K.counting_sort(cell, ncx * ncy + 1, 1)
    return x[order], y[order], kind[order], mass[order], rho[order], start


def _sample_centres(c, ncx, cs):
    ix, iy = c % ncx, c // ncx
    out = []
    for q in range(A.NODE_SUB ** 2):
        a, b = q % A.NODE_SUB, q // A.NODE_SUB
        out.append(((ix + (a + 0.5) / A.NODE_SUB) * cs, (iy + (b + 0.5) / A.NODE_SUB) * cs))
    return out


def _w(r, h):
    return np.array([K.wendland_w(float(v), h) for v in np.atleast_1d(r)])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_node_shares_and_the_pocket_pressure_reach_are_the_brute_force_ones(seed):
    """share = c_f / max(1 - c_w, 1/4) at every sub-cell centre with an open part (1 where it has
    none), c = sum V_j W over all fluid (wall) particles; pext_j = the pressure of the pocket with
    a void-side sub-cell centre (share < 1/2) within 2h of fluid particle j.  To 1e-12 (the
    summation order differs from the reference's)."""
    rng = np.random.default_rng(seed)
    ncx, ncy, h = 14, 11, 0.013
    cs = h
    x, y, kind, mass, rho, start = _particles(rng, 200, ncx, ncy, cs)
    nodes = np.sort(rng.choice(ncx * ncy, 60, replace=False)).astype(np.int64)
    slot = rng.integers(0, 3, nodes.size).astype(np.int64)
    area = rng.uniform(0.0, cs * cs / 4, (ncx * ncy, A.NODE_SUB ** 2))
    area[rng.random(area.shape) < 0.2] = 0.0
    share = np.zeros((nodes.size, A.NODE_SUB ** 2))
    A.node_shares(nodes, area, x, y, kind, mass, rho, start, 0.0, 0.0, cs, ncx, ncy, h, share)
    vol = mass / rho
    ref = np.ones_like(share)
    for k, c in enumerate(nodes):
        for q, (qx, qy) in enumerate(_sample_centres(c, ncx, cs)):
            if area[c, q] <= 0.0:
                continue
            r = np.hypot(qx - x, qy - y)
            w = np.zeros(r.size)
            inside = r < 2 * h
            w[inside] = vol[inside] * _w(r[inside], h)
            ref[k, q] = w[kind == K.FLUID].sum() / max(1.0 - w[kind == K.WALL].sum(), 0.25)
    assert np.abs(share - ref).max() < 1e-12
    assert 0.0 < (ref < A.VOID_SIDE).mean() < 1.0  # both sides of a surface are exercised

    pressure = np.array([-3.0e3, 5.0e4, 0.0])
    pext = np.zeros(x.size)
    A.near_pressure(nodes, slot, pressure, share, x, y, kind, start, 0.0, 0.0, cs, ncx, ncy, h, pext)
    expect = np.zeros(x.size)
    for k, c in enumerate(nodes):
        P = pressure[slot[k]]
        for q, (qx, qy) in enumerate(_sample_centres(c, ncx, cs)):
            if P == 0.0 or share[k, q] >= A.VOID_SIDE:
                continue
            near = (kind == K.FLUID) & ((x - qx) ** 2 + (y - qy) ** 2 < 4 * h * h) & (np.abs(P) > np.abs(expect))
            expect[near] = P
    assert np.array_equal(pext, expect)
    assert (pext != 0).any() and (pext == 0).any()


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_pocket_nodes_are_each_kept_regions_void_and_open_cells_within_the_rings(seed):
    """The node set as specified: for each kept region r, its void cells and every cell within
    RINGS cells (in x and y) of one that has an open part and is no other region's void; sorted
    by region, then cell (a set comprehension over all pairs as the reference)."""
    rng = np.random.default_rng(seed)
    ncx, ncy, rings = 23, 17, A.RINGS
    n_reg = 6
    label = rng.integers(-1, n_reg, ncx * ncy).astype(np.int64)
    keep = rng.random(n_reg) < 0.7
    keep[0] = False  # the atmosphere
    keep[1] = True
    open_frac = np.where(rng.random(ncx * ncy) < 0.15, 0.0, rng.uniform(0.1, 1.0, ncx * ncy))
    cells, regions = A.pocket_nodes(label, keep, open_frac, ncx, ncy, rings)
    pairs = set()
    for c in range(ncx * ncy):
        r = label[c]
        if r < 0 or not keep[r]:
            continue
        for d in range(ncx * ncy):
            near = abs(d % ncx - c % ncx) <= rings and abs(d // ncx - c // ncx) <= rings
            if near and open_frac[d] > 0.0 and (label[d] < 0 or label[d] == r):
                pairs.add((r, d))
    expect = sorted(pairs)
    assert list(zip(regions.tolist(), cells.tolist())) == expect
    assert len({r for r, _ in expect}) > 1  # several regions, so the order between them is tested


def test_each_steps_pocket_state_is_that_of_its_particles_and_holds_through_the_half_step():
    """The solver measures each pocket's shares, volume and pressure and the particles it acts on
    once a step, at its start (sph/solver.py), on a labelling step from the labelling's own shares.
    At every step's start, labelling or not, they are exactly what the kernels give for the
    particles as they are then; and the predictor's half step acts with those of the step's start
    (its ghost force is the kernel's with the start's pext), not with a remeasured state.  A liquid
    piston driving into a sealed pocket (tests/test_air.py's), 0.01 m, 6 m/s, 40 steps."""
    from wallimpact import config as C
    from wallimpact.runner import build_case
    from wallimpact.sph import solver as S

    L, l, H = 0.3, 0.2, 0.1
    tree = {"name": "air", "solver": "sph",
            "scene": {"kind": "custom", "gravity": 0.0, "fluid": [{"box": [0.0, 0.0, L, H], "velocity": [6.0, 0.0]}],
                      "walls": [[[-0.6, 0.0], [L + l, 0.0], [L + l, H], [-0.6, H]]],
                      "probes": [[[L + l, 0.0], [L + l, H]]]},
            "fluid": {"c0": 100.0}, "sph": {"d0": 0.01, "wall_slip": "free_slip"},
            "air": {"model": "adiabatic"}, "run": {"t_end": 0.01}}
    _, _, s = build_case(C.resolve(tree))
    ox, oy = s.grid_origin
    kinds = set()
    for _ in range(40):
        st = s.state
        assert s._node_cell.size > 0
        share = np.zeros_like(s._share)
        A.node_shares(s._node_cell, s._open_area, st[S.X], st[S.Y], s.kind, st[S.MASS], s.rho, s.start, ox, oy,
                      s.cell_size, s.ncx, s.ncy, s.h, share)
        assert np.array_equal(share, s._share)
        vol = A.pocket_volumes(s._node_cell, s._node_slot, share, s._open_area, len(s._slot_pockets))
        assert [pk.volume for pk in s._slot_pockets] == vol.tolist()
        pext = np.zeros(st.shape[1])
        A.near_pressure(s._node_cell, s._node_slot, s._slot_pressure, share, st[S.X], st[S.Y], s.kind, s.start, ox, oy,
                        s.cell_size, s.ncx, s.ncy, s.h, pext)
        assert np.array_equal(pext, s._pext)
        kinds.add(s.n_steps % S.AIR_EVERY == 0)
        # the half step: the rates at the predicted state, with the start's pocket pressure and pext
        # (a pocket remeasured there would have another pressure, and its particles another pext)
        held, held_p = s._pext.copy(), [pk.pressure for pk in s._slot_pockets]
        dt = s.stable_dt()
        saved, rates = st[:5].copy(), (s.ax.copy(), s.ay.copy(), s.dl.copy())
        K.predict(s.kind, dt, saved[0], saved[1], saved[2], saved[3], saved[4], s.ax, s.ay, s.dl,
                  st[S.X], st[S.Y], st[S.U], st[S.V], st[S.LOGR])
        s._rates(False)
        assert np.array_equal(s._pext, held) and [pk.pressure for pk in s._slot_pockets] == held_p
        st[:5] = saved  # back to the step's start and its rates, then the solver's own step
        for mine, start in zip((s.ax, s.ay, s.dl), rates):
            mine[:] = start
        s.advance(dt)
    assert kinds == {True, False} and np.any(s._pext > 0.0)  # the pocket is compressed by then
