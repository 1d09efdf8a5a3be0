"""Trapped air in the SPH solver: the void found on the neighbour grid, each pocket's volume from
the liquid's colour, and its pressure on the particles of its free surface (the bookkeeping of
the pockets — sealing, splitting, merging, venting — is :mod:`wallimpact.air`, shared with the
VOF solver).

* **The void and its regions** (:func:`label_void`): a cell of the neighbour grid (side h) that
  holds no particle, fluid or wall, and that is mostly open (at least half of it outside every
  wall's solid), is void: a cell of side h = 1.3 d0 always holds a particle of the liquid's
  lattice, so an empty one is at least ~d0 away from the liquid.  Void cells are joined through
  their four faces by runs along x (a union-find over runs); the grid's edge is the open air.
  A region that is not the atmosphere is a pocket candidate for the tracker.  The grid is the
  neighbour search's own: the cell sort that builds the neighbour lists gives the empty cells for
  free, and a cell of h resolves the narrowest gap the kernel itself resolves.
* **A pocket's volume** (:func:`pocket_volumes`) is measured at the centres of its nodes (its void
  cells and the open cells within two cells of them) from the colours of the liquid, c_f(x) =
  sum_fluid V_j W(x - x_j), and of the wall particles, c_w: V = sum a_n max(1 - c_f / (1 - c_w),
  0), a_n the node's open area.  Far from a wall c_w = 0, and across a free surface
  c(s) + c(-s) = 1 makes the integral of 1 - c_f the void's geometric extent; by a wall the
  kernel's open part is 1 - c_w, so that c_f / (1 - c_w) is the liquid's share of it: 0 in a dry
  cell by a wall (its whole open area is void) and 1 in a wetted one.  (The colour of fluid and
  wall particles together, 1 - c_f - c_w, loses the wall colour's overhang into the void: a band
  of ~0.4 d0 along every wall, 12% of the air tests' pocket at d0 = 0.01 m.)  The volume is a
  smooth function of the particles' positions, measured anew at the start of every step (and held
  through the predictor's half step).
* **The pressure on the liquid** (:func:`ghost_forces`): a fluid particle within a support of a
  node on the void side (c_f / (1 - c_w) < 1/2) of a pocket of gauge pressure P gets
  a_i += (2 P / rho_i) sum_j V_j grad_i W_ij, the force of the missing part of its kernel as
  ghost particles at p = P would exert in the symmetric momentum equation: zero where the kernel
  is full, the pocket's pressure on the free surface where it is not (a surface of length L
  gets P L in the continuum limit).  A kernel-sum filter on it (only particles with
  sum_j V_j W_ij < 0.95) lost a third of the force in the two-pocket swing and lengthened its
  period by a third.
* **Tensile-instability control** (:func:`tension_flags`): where a pocket's pressure is below the
  atmosphere's, the liquid around it is in tension, which SPH's symmetric pressure term turns
  into clumping and gaps (Swegle et al. 1995).  A fluid particle inside the liquid (its
  fluid-only kernel sum at least TIC_GAMMA) within TIC_RINGS cells of a live pocket's nodes, but
  not one the pocket acts on, takes (p_j - p_i) in place of (p_i + p_j) while p_i < 0 (Sun,
  Colagrossi, Marrone & Zhang 2018, the delta+-SPH).  The kernel sum counts fluid neighbours
  only: with the wall particles in it, the surface particles beside a wall passed for interior
  ones and a column's rear corners blew up; applied to the whole liquid, it blew up the corner
  flow where a column leaves the end of a wall (the venting test), far from any pocket.

The open air's free surface is the solver's own, unchanged; with no live pocket only the
labelling runs.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..jit import PARALLEL, SERIAL
from ..union_find import find as _find
from ..union_find import join as _join
from .kernels import FLUID, WALL, wendland_w, wendland_wf

RINGS = 2  # open cells within this many cells of a pocket's void cells are its nodes too
VOID_SIDE = 0.5  # a node whose liquid share is below this is on the pocket's side of its surface
TIC_GAMMA = 0.97  # a fluid-only kernel sum at least this full: inside the liquid
TIC_RINGS = 4  # the tensile-instability control acts within this many cells of a pocket's nodes
NODE_SUB = 2  # sub-cells per cell side, at whose centres a node's colour is measured (its quadrature)
CUT_SAMPLES = 16  # points per sub-cell side that measure the open area of a sub-cell a wall cuts


def open_cells(in_solid, origin, cell_size: float, ncx: int, ncy: int):
    """The open area (outside every wall's solid; ``in_solid`` the scene's test) of each of each
    neighbour-grid cell's NODE_SUB^2 sub-cells ([ncx ncy, NODE_SUB^2]), and each cell's open fraction.

    A sub-cell whose corners and centre agree is open or solid as a whole; one that a wall cuts
    is measured on CUT_SAMPLES^2 points.  (Its centre's test alone would count a wall's cut cells
    to within a third of a sub-cell: along the air tests' 0.5 m of channel wall, +-1% of the pocket.)"""
    S = NODE_SUB
    ds = cell_size / S
    nx, ny = ncx * S, ncy * S  # the sub-cells' grid
    cx = origin[0] + (np.arange(nx + 1)) * ds
    cy = origin[1] + (np.arange(ny + 1)) * ds
    gx, gy = np.meshgrid(cx, cy, indexing="xy")
    corner = ~in_solid(np.column_stack([gx.ravel(), gy.ravel()])).reshape(ny + 1, nx + 1)
    mx, my = np.meshgrid(cx[:-1] + 0.5 * ds, cy[:-1] + 0.5 * ds, indexing="xy")
    mid = ~in_solid(np.column_stack([mx.ravel(), my.ravel()])).reshape(ny, nx)
    votes = corner[:-1, :-1].astype(int) + corner[1:, :-1] + corner[:-1, 1:] + corner[1:, 1:] + mid
    frac = (votes == 5).astype(float)
    cut = np.argwhere((votes > 0) & (votes < 5))
    if len(cut):
        f = (np.arange(CUT_SAMPLES) + 0.5) / CUT_SAMPLES
        fx, fy = np.meshgrid(f, f, indexing="xy")
        px = cx[cut[:, 1]][:, None] + fx.ravel()[None, :] * ds
        py = cy[cut[:, 0]][:, None] + fy.ravel()[None, :] * ds
        inside = in_solid(np.column_stack([px.ravel(), py.ravel()])).reshape(px.shape)
        frac[cut[:, 0], cut[:, 1]] = 1.0 - inside.mean(axis=1)
    # [ny, nx] sub-cells -> [cell, sub-cell q = b S + a]
    area = frac.reshape(ncy, S, ncx, S).transpose(0, 2, 1, 3).reshape(ncx * ncy, S * S) * ds * ds
    return area, area.sum(axis=1) / (cell_size * cell_size)


@njit(**SERIAL)
def label_void(start, closed, ncx, ncy, prev, slot_of, n_slots, parent, label):
    """Label the void cells of the neighbour grid (cell c = iy ncx + ix; ``start`` from the cell
    sort, every particle counted; ``closed`` [ncx ncy] int8: less than half the cell is open) into
    regions, by runs along x.  ``label`` [ncx ncy] receives the region of each void cell (0 the
    atmosphere, -1 not void); ``prev`` is the last labelling's map (> 0 a pocket id, 0 atmosphere,
    -1 neither), ``slot_of`` maps a pocket id to its column of the overlap table (-1: not live);
    ``parent`` (int64, size >= 3 (ncx ncy / 2 + ncy + 2) + 2) is work space.  Returns (n_cells
    [n]: void cells of each region; from_atm [n]: those that were atmosphere; overlap [n,
    n_slots]: those that were each live pocket)."""
    ncell = ncx * ncy
    cap = (parent.shape[0] - 2) // 3
    rs = parent[cap:2 * cap]
    re = parent[2 * cap:3 * cap]
    row_first = np.empty(ncy + 1, dtype=np.int64)
    n_runs = 0
    for iy in range(ncy):
        row_first[iy] = n_runs
        ix = 0
        base = iy * ncx
        while ix < ncx:
            c = base + ix
            if start[c + 1] > start[c] or closed[c] == 1:
                ix += 1
                continue
            a = ix
            ix += 1
            while ix < ncx and start[base + ix + 1] == start[base + ix] and closed[base + ix] == 0:
                ix += 1
            rs[n_runs] = a
            re[n_runs] = ix
            n_runs += 1
    row_first[ncy] = n_runs
    atm = n_runs
    for k in range(n_runs + 1):
        parent[k] = k
    for iy in range(ncy):
        r0, r1 = row_first[iy], row_first[iy + 1]
        for k in range(r0, r1):
            if iy == 0 or iy == ncy - 1 or rs[k] == 0 or re[k] == ncx:
                _join(parent, k, atm)
        if iy == 0:
            continue
        q = row_first[iy - 1]
        q1 = row_first[iy]
        for k in range(r0, r1):  # join with the runs of row iy - 1 that share a face (two pointers)
            while q < q1 and re[q] <= rs[k]:
                q += 1
            r = q
            while r < q1 and rs[r] < re[k]:
                _join(parent, k, r)
                r += 1
    region_of_root = np.full(n_runs + 1, -1, dtype=np.int64)
    region_of_root[_find(parent, atm)] = 0
    n = 1
    for c in range(ncell):
        label[c] = -1
    for iy in range(ncy):
        for k in range(row_first[iy], row_first[iy + 1]):
            root = _find(parent, k)
            if region_of_root[root] < 0:
                region_of_root[root] = n
                n += 1
            for ix in range(rs[k], re[k]):
                label[iy * ncx + ix] = region_of_root[root]
    n_cells = np.zeros(n)
    from_atm = np.zeros(n)
    overlap = np.zeros((n, max(n_slots, 1)))
    for c in range(ncell):
        r = label[c]
        if r < 0:
            continue
        n_cells[r] += 1.0
        q = prev[c]
        if q == 0:
            from_atm[r] += 1.0
        elif q > 0 and q < slot_of.shape[0] and slot_of[q] >= 0:
            overlap[r, slot_of[q]] += 1.0
    return n_cells, from_atm, overlap


@njit(**SERIAL)
def pocket_nodes(label, keep, open_frac, ncx, ncy, rings):
    """The nodes of the regions with ``keep[r]``: their void cells, and every other cell within
    ``rings`` cells of one in x and y that has an open part and is not another region's void:
    (cell [m], region [m]), sorted by region and cell.  A cell near two kept regions is a node of
    each.  (The kept regions' cells in cell order by a counting sort, then each region's nodes
    stamped once and sorted.)"""
    ncell = ncx * ncy
    n_reg = keep.shape[0]
    off = np.zeros(n_reg + 1, dtype=np.int64)
    for c in range(ncell):
        r = label[c]
        if r >= 0 and keep[r]:
            off[r + 1] += 1
    for r in range(n_reg):
        off[r + 1] += off[r]
    cells_of = np.empty(off[n_reg], dtype=np.int64)
    fill = off[:n_reg].copy()
    for c in range(ncell):
        r = label[c]
        if r >= 0 and keep[r]:
            cells_of[fill[r]] = c
            fill[r] += 1
    side = 2 * rings + 1
    cells = np.empty(off[n_reg] * side * side, dtype=np.int64)
    regions = np.empty(cells.shape[0], dtype=np.int64)
    stamp = np.full(ncell, -1, dtype=np.int64)
    n = 0
    for r in range(n_reg):
        if not keep[r]:
            continue
        first = n
        for m in range(off[r], off[r + 1]):
            c = cells_of[m]
            ix = c % ncx
            iy = c // ncx
            for jy in range(max(iy - rings, 0), min(iy + rings + 1, ncy)):
                for jx in range(max(ix - rings, 0), min(ix + rings + 1, ncx)):
                    d = jy * ncx + jx
                    if open_frac[d] <= 0.0 or (label[d] >= 0 and label[d] != r) or stamp[d] == r:
                        continue
                    stamp[d] = r
                    cells[n] = d
                    n += 1
        cells[first:n] = np.sort(cells[first:n])
        regions[first:n] = r
    return cells[:n].copy(), regions[:n].copy()


@njit(**SERIAL)
def _sample_xy(c, k, ncx, xmin, ymin, cs):
    a = k % NODE_SUB
    b = k // NODE_SUB
    return xmin + (c % ncx + (a + 0.5) / NODE_SUB) * cs, ymin + (c // ncx + (b + 0.5) / NODE_SUB) * cs


@njit(**PARALLEL)
def node_shares(node_cell, area, x, y, kind, mass, rho, start, xmin, ymin, cs, ncx, ncy, h, share):
    """The liquid share of the kernel's open part, c_f / (1 - c_w), at the centres of each node's
    sub-cells with an open part (``share`` [m, NODE_SUB^2]; 1 where ``area`` is 0: no void there),
    from the particles of the 5 x 5 cells around the node (visited once for all its sub-cells)."""
    s2 = 4.0 * h * h
    ns = NODE_SUB * NODE_SUB
    # a particle farther than this from a cell's centre is out of every sub-cell centre's support
    # (they lie within 0.354 cs of it; the margin is far above round-off)
    far2 = (2.0 * h + 0.375 * cs) ** 2
    for k in prange(node_cell.shape[0]):
        c = node_cell[k]
        ix = c % ncx
        iy = c // ncx
        qx = np.empty(ns)
        qy = np.empty(ns)
        cf = np.zeros(ns)
        cw = np.zeros(ns)
        live = 0
        for q in range(ns):
            sx, sy = _sample_xy(c, q, ncx, xmin, ymin, cs)
            qx[q] = sx
            qy[q] = sy
            if area[c, q] > 0.0:
                live += 1
        cx = xmin + (ix + 0.5) * cs
        cy = ymin + (iy + 0.5) * cs
        if live > 0:
            for jy in range(max(iy - 2, 0), min(iy + 3, ncy)):
                for jx in range(max(ix - 2, 0), min(ix + 3, ncx)):
                    d = jy * ncx + jx
                    for j in range(start[d], start[d + 1]):
                        kj = kind[j]
                        if kj != FLUID and kj != WALL:
                            continue
                        xj = x[j]
                        yj = y[j]
                        if (xj - cx) ** 2 + (yj - cy) ** 2 >= far2:
                            continue
                        vj = mass[j] / rho[j]
                        for q in range(ns):
                            if area[c, q] <= 0.0:
                                continue
                            dx = qx[q] - xj
                            dy = qy[q] - yj
                            r2 = dx * dx + dy * dy
                            if r2 < s2:
                                w = vj * wendland_w(math.sqrt(r2), h)
                                if kj == FLUID:
                                    cf[q] += w
                                else:
                                    cw[q] += w
        for q in range(ns):
            share[k, q] = cf[q] / max(1.0 - cw[q], 0.25) if area[c, q] > 0.0 else 1.0
    return share


@njit(**SERIAL)
def pocket_volumes(node_cell, node_slot, share, area, n_slots):
    """Each slot's volume: the sum over its nodes' sub-cells of their open area times max(1 - share, 0)."""
    vol = np.zeros(n_slots)
    for k in range(node_cell.shape[0]):
        c = node_cell[k]
        v = 0.0
        for q in range(share.shape[1]):
            v += area[c, q] * max(1.0 - share[k, q], 0.0)
        vol[node_slot[k]] += v
    return vol


@njit(**SERIAL)
def near_pressure(node_cell, node_slot, pressure, share, x, y, kind, start, xmin, ymin, cs, ncx, ncy, h, pext):
    """pext[j] = the gauge pressure of the pocket with a sub-cell centre on its void side within a
    support of fluid particle j (the largest in magnitude, should two be near), else 0."""
    pext[:] = 0.0
    s2 = 4.0 * h * h
    ns = share.shape[1]
    qx = np.empty(ns)
    qy = np.empty(ns)
    for k in range(node_cell.shape[0]):
        P = pressure[node_slot[k]]
        if P == 0.0:
            continue
        c = node_cell[k]
        nq = 0
        for q in range(ns):
            if share[k, q] < VOID_SIDE:
                sx, sy = _sample_xy(c, q, ncx, xmin, ymin, cs)
                qx[nq] = sx
                qy[nq] = sy
                nq += 1
        if nq == 0:
            continue
        ix = c % ncx
        iy = c // ncx
        for jy in range(max(iy - 2, 0), min(iy + 3, ncy)):
            for jx in range(max(ix - 2, 0), min(ix + 3, ncx)):
                d = jy * ncx + jx
                for j in range(start[d], start[d + 1]):
                    if kind[j] != FLUID or abs(P) <= abs(pext[j]):
                        continue
                    for q in range(nq):
                        dx = x[j] - qx[q]
                        dy = y[j] - qy[q]
                        if dx * dx + dy * dy < s2:
                            pext[j] = P
                            break
    return pext


@njit(**PARALLEL)
def ghost_forces(x, y, mass, rho, kind, nbr, count, h, pext, ax, ay):
    """a_i += (2 P_i / rho_i) sum_j V_j grad_i W_ij for the fluid particles near a pocket
    (pext_i = P_i != 0): the pocket's pressure on the missing part of particle i's kernel."""
    for i in prange(x.shape[0]):
        P = pext[i]
        if P == 0.0 or kind[i] != FLUID:
            continue
        sx = 0.0
        sy = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            dx = x[i] - x[j]
            dy = y[i] - y[j]
            _, f = wendland_wf(math.sqrt(dx * dx + dy * dy), h)
            vj = mass[j] / rho[j]
            sx += vj * f * dx
            sy += vj * f * dy
        q = 2.0 * P / rho[i]
        ax[i] += q * sx
        ay[i] += q * sy


@njit(**PARALLEL)
def tension_flags(x, y, mass, rho, kind, nbr, count, h, near, xmin, ymin, cs, ncx, tic):
    """tic[i] = 1 for the fluid particles inside the liquid (fluid-only kernel sum, i itself
    included, at least TIC_GAMMA) in a cell near a pocket (``near`` [ncx ncy] != 0), else 0 (the
    solver clears it where a pocket acts)."""
    w0 = wendland_w(0.0, h)
    for i in prange(x.shape[0]):
        tic[i] = 0
        if kind[i] != FLUID:
            continue
        c = int((y[i] - ymin) / cs) * ncx + int((x[i] - xmin) / cs)
        if c < 0 or c >= near.shape[0] or near[c] == 0:
            continue
        gam = mass[i] / rho[i] * w0
        for k in range(count[i]):
            j = nbr[i, k]
            if kind[j] != FLUID:
                continue
            dx = x[i] - x[j]
            dy = y[i] - y[j]
            gam += mass[j] / rho[j] * wendland_w(math.sqrt(dx * dx + dy * dy), h)
        if gam >= TIC_GAMMA:
            tic[i] = 1
    return tic


@njit(**SERIAL)
def near_cells(node_cell, ncx, ncy, rings, near):
    """near[c] = 1 for the cells within ``rings`` cells (in x and y) of a node, else 0."""
    near[:] = 0
    for k in range(node_cell.shape[0]):
        c = node_cell[k]
        ix = c % ncx
        iy = c // ncx
        for jy in range(max(iy - rings, 0), min(iy + rings + 1, ncy)):
            for jx in range(max(ix - rings, 0), min(ix + rings + 1, ncx)):
                near[jy * ncx + jx] = 1
    return near


@njit(**SERIAL)
def cell_map(label, region_id, prev, pcell, node_cell, node_slot, slot_pressure):
    """The next labelling's map (pocket id of each void cell, 0 atmosphere, -1 not void) and each
    cell's pocket pressure for the wall probes (a pocket's nodes; 0 elsewhere)."""
    for c in range(label.shape[0]):
        r = label[c]
        prev[c] = region_id[r] if r >= 0 else -1
        pcell[c] = 0.0
    for k in range(node_cell.shape[0]):
        pcell[node_cell[k]] = slot_pressure[node_slot[k]]
