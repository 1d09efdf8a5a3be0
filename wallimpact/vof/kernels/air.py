"""Trapped air: the void of the grid labelled into connected regions, and the pockets' pressure
written back (the bookkeeping of the pockets is :mod:`wallimpact.air`).

A void cell is an open cell less than half full (F < 1/2); two void cells are connected through an
open face, so a region is sealed once cells at least half full join the walls around it (the
interface cells at a contact line do not leak it). A region's volume is the void of its cells plus
that of the interface cells beside it (not held full, F >= 1/2), each counted once; the pocket's
pressure acts in both. The labelling visits a box of rows and columns (the solver gives every
column, from the floor up to the first row above the liquid and the last pockets from which all
open cells above reach the domain's edge, :func:`open_air_rows`: a pocket under an overhanging wall
reaches beyond the liquid's bounding box); every open cell outside the box belongs to the open
atmosphere, as does every void cell on the domain's edge.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ...jit import SERIAL
from ...union_find import find as _find
from ...union_find import join as _join

# The label of a dry cavity's cell (kernels.dry_cavities; the air model gets its vol_c as -1): not
# void and not wall, a void of no pocket that never joins one (p = 0, outside every band), as the
# whole grid's labelling left the small ones: a region of its own that holds no air.
DRY = -2


@njit(**SERIAL)
def label_voids(held, open_c, open_u, open_v, vol_c, F, dx, i0, i1, j0, j1, prev, slot_of, n_slots, pbox, parent,
                label):
    """Label the void cells of the box [i0, i1) x [j0, j1) into connected regions.

    By runs: the void cells of each column i form runs of consecutive j (joined through open
    faces); a run is joined to the runs of column i - 1 it touches through an open face, and to the
    atmosphere where it reaches the domain's or the box's edge.  The union-find works on runs, a
    few per column, not on cells.

    ``open_c`` [nx, ny], ``open_u`` [nx + 1, ny], ``open_v`` [nx, ny + 1] are the grid's open cells
    and faces as int8 (:func:`open_masks`: the labelling reads them at every cell, a byte instead of
    the float64 capacities); ``vol_c`` the cells' open fractions, read only for the void a region
    sums.  ``prev`` [nx, ny] (int32) is the last labelling's map (>0 a pocket id, 0 atmosphere, -1 neither);
    ``slot_of`` maps a pocket id to its column of the overlap table (-1: not live); ``pbox``
    [i0, i1, j0, j1] the box holding every cell that was a pocket's (apply_pockets); ``parent``
    (int64, size >= 3 (i1 - i0) (j1 - j0) / 2 + 2 (i1 - i0) + 2) is work space; ``label`` [nx, ny]
    (int32) receives the region of every void cell of the box and of the interface cells beside a region
    (0 .. n - 1; DRY for a dry cavity's cells, open_c < 0; -1 for the other cells).  Returns
    (volume [n]: void volume = sum (1 - F) capacity; atmosphere [n]; from_atm [n]: the volume of
    cells that were atmosphere; overlap [n, n_slots]: the volume of cells that were each live
    pocket).  The atmosphere (region 0)
    gets only its overlap, from the cells within ``pbox``: its volume and from_atm stay 0 (what
    the pockets' bookkeeping needs of it is which pocket's air it took; summing the open air's
    void would be most of the work on a tall domain)."""
    nx, ny = held.shape
    width = i1 - i0
    cap = (parent.shape[0] - 2) // 3  # the room for runs: parent, start and end share the array
    start = parent[cap:2 * cap]
    end = parent[2 * cap:3 * cap]
    col_first = np.empty(width + 1, dtype=np.int64)  # the first run of each column
    n_runs = 0
    for i in range(i0, i1):
        col_first[i - i0] = n_runs
        j = j0
        while j < j1:
            if not (F[i, j] < 0.5 and open_c[i, j] > 0):  # (written out: a helper taking arrays costs a call)
                j += 1
                continue
            a = j
            j += 1
            while j < j1 and (F[i, j] < 0.5 and open_c[i, j] > 0) and open_v[i, j] > 0:
                j += 1
            start[n_runs] = a
            end[n_runs] = j
            n_runs += 1
    col_first[width] = n_runs
    atm = n_runs
    for k in range(n_runs + 1):
        parent[k] = k
    for i in range(i0, i1):
        c0, c1 = col_first[i - i0], col_first[i - i0 + 1]
        for k in range(c0, c1):
            a, b = start[k], end[k]
            if i == 0 or i == nx - 1 or a == 0 or b == ny or i == i0 or i == i1 - 1:
                # the domain's edge, or the box's: the open air (through an open face)
                if i == 0 or i == nx - 1 or a == 0 or b == ny:
                    _join(parent, k, atm)
                else:
                    for j in range(a, b):
                        if (i == i0 and open_u[i, j] > 0) or (i == i1 - 1 and open_u[i + 1, j] > 0):
                            _join(parent, k, atm)
                            break
            if (a == j0 and a > 0 and open_v[i, a] > 0) or (b == j1 and b < ny and open_v[i, b] > 0):
                _join(parent, k, atm)
        if i == i0:
            continue
        # join with the runs of column i - 1 through open faces (two pointers over both columns)
        p0, p1 = col_first[i - i0 - 1], col_first[i - i0]
        q = p0
        for k in range(c0, c1):
            while q < p1 and end[q] <= start[k]:
                q += 1
            r = q
            while r < p1 and start[r] < end[k]:
                lo = max(start[r], start[k])
                hi = min(end[r], end[k])
                for j in range(lo, hi):
                    if open_u[i, j] > 0:
                        _join(parent, k, r)
                        break
                r += 1
    # compact region numbers: the atmosphere is region 0
    root_region = np.full(n_runs + 1, -1, dtype=np.int64)
    root_region[_find(parent, atm)] = 0
    n = 1
    for i in range(i0, i1):
        for k in range(col_first[i - i0], col_first[i - i0 + 1]):
            r = _find(parent, k)
            if root_region[r] < 0:
                root_region[r] = n
                n += 1
            for j in range(start[k], end[k]):
                label[i, j] = root_region[r]
    # One pass over the box: a cell that is neither void nor an interface cell is -1; an interface
    # cell (not held, F >= 1/2) joins the first void region beside it (through an open face), so
    # that its void and its pressure are the region's (it reads only void cells' labels, all set
    # above); and every labelled cell adds its void to its region, in the order of the box, as a
    # separate pass over the final labels would.
    volume = np.zeros(n)
    from_atm = np.zeros(n)
    overlap = np.zeros((n, max(n_slots, 1)))
    area = dx * dx
    for i in range(i0, i1):
        in_pbox_i = pbox[0] <= i < pbox[1]
        for j in range(j0, j1):
            if not (F[i, j] < 0.5 and open_c[i, j] > 0):  # not void: labelled here
                if held[i, j] == 1 or open_c[i, j] <= 0:
                    label[i, j] = DRY if open_c[i, j] < 0 else -1
                    continue
                c = -1
                if i > i0 and F[i - 1, j] < 0.5 and open_c[i - 1, j] > 0 and open_u[i, j] > 0:
                    c = label[i - 1, j]
                elif i + 1 < i1 and F[i + 1, j] < 0.5 and open_c[i + 1, j] > 0 and open_u[i + 1, j] > 0:
                    c = label[i + 1, j]
                elif j > j0 and F[i, j - 1] < 0.5 and open_c[i, j - 1] > 0 and open_v[i, j] > 0:
                    c = label[i, j - 1]
                elif j + 1 < j1 and F[i, j + 1] < 0.5 and open_c[i, j + 1] > 0 and open_v[i, j + 1] > 0:
                    c = label[i, j + 1]
                label[i, j] = c
                if c < 0:
                    continue
            c = label[i, j]
            if c == 0:  # the atmosphere: only where a pocket was
                if in_pbox_i and pbox[2] <= j < pbox[3]:
                    q = prev[i, j]
                    if q > 0 and q < slot_of.shape[0] and slot_of[q] >= 0:
                        overlap[0, slot_of[q]] += (1.0 - min(max(F[i, j], 0.0), 1.0)) * vol_c[i, j] * area
                continue
            v = (1.0 - min(max(F[i, j], 0.0), 1.0)) * vol_c[i, j] * area
            volume[c] += v
            q = prev[i, j]
            if q == 0:
                from_atm[c] += v
            elif q > 0 and q < slot_of.shape[0] and slot_of[q] >= 0:
                overlap[c, slot_of[q]] += v
    atmosphere = np.zeros(n, dtype=np.bool_)
    atmosphere[0] = True
    return volume, atmosphere, from_atm, overlap


@njit(**SERIAL)
def open_masks(vol_c, au, av):
    """The air model's view of the grid as int8 (static): ``open_c`` 1 for an open cell (vol_c > 0),
    -1 for a dry cavity's (vol_c < 0, :func:`dry_cavities`), 0 for a wall; ``open_u``, ``open_v``
    1 for an open face (au, av > 0).  label_voids and apply_pockets test these at every cell of
    their box: a byte each instead of a float64 keeps the passes' memory traffic to that of F."""
    nx, ny = vol_c.shape
    open_c = np.zeros((nx, ny), dtype=np.int8)
    open_u = np.zeros((nx + 1, ny), dtype=np.int8)
    open_v = np.zeros((nx, ny + 1), dtype=np.int8)
    for i in range(nx):
        for j in range(ny):
            open_c[i, j] = 1 if vol_c[i, j] > 0.0 else (-1 if vol_c[i, j] < 0.0 else 0)
    for i in range(nx + 1):
        for j in range(ny):
            open_u[i, j] = 1 if au[i, j] > 0.0 else 0
    for i in range(nx):
        for j in range(ny + 1):
            open_v[i, j] = 1 if av[i, j] > 0.0 else 0
    return open_c, open_u, open_v


@njit(**SERIAL)
def _label_at(label, open_c, i, j, i0, i1, j0, j1):
    """A cell's label as the whole grid's labelling gives it: inside the box its own; outside it
    (no liquid there: label_voids' box is chosen so) 0, the atmosphere, for an open cell, DRY for a
    dry cavity's and -1 for a wall."""
    if i0 <= i < i1 and j0 <= j < j1:
        return label[i, j]
    v = open_c[i, j]
    return 0 if v > 0 else (DRY if v < 0 else -1)


@njit(**SERIAL)
def apply_pockets(label, region_id, region_pressure, i0, i1, j0, j1, held, open_c, pv, p, prev, band, in_band,
                  pbox):
    """Write the regions' pocket ids into ``prev`` (the next labelling's map: a pocket id, 0 for the
    atmosphere, which is every open cell outside the box, -1 for a cell that is not void), and their
    gauge pressure into ``pv`` and into ``p`` of every void cell (0 in the void of no pocket).
    The liquid cells within ``band`` cells of a pocket's are marked in ``in_band`` and get the
    pocket's pressure in ``pv`` as well (it is the void pressure a full cell holds against in the
    equation of state, so that a cell that comes to the pocket's surface before the next labelling
    meets the pocket at its pressure); the void cells of other regions keep their own region's
    pressure, so that a thin sheet of liquid between a pocket and another void feels the pocket on
    one side only.  Every cell ends as the labelling of the whole grid leaves it (outside the box:
    :func:`_label_at`).

    ``pbox`` [5]: in, ``pbox[4]`` the row below which the last call wrote (the rows from there up
    hold what this call would write: the open air's prev 0, a wall's -1, pv 0, in_band 0, p 0,
    untouched since, for no other kernel writes beyond the liquid's rows); out, [i0, i1, j0, j1]
    the box of the cells given a pocket's id (empty: i1 = i0 = 0), for the next labelling, and
    ``pbox[4]`` the row below which this call wrote (the box and the band spread above it)."""
    nx, ny = pv.shape
    jw = min(max(pbox[4], j1), ny)  # the rows this call visits: [0, jw)
    # pv and in_band are nonzero only in the last call's pockets and their band (no other kernel
    # writes them): clear that box, not every cell.  Then a pass over every cell once: its map
    # entry, a pocket cell's void pressure, and the list of the pockets' edge cells (a 4-neighbour
    # outside the pocket).  Last, each edge cell, in scan order, spreads its pocket's band.  (Every
    # value lands as with the band spread during the scan: a cell of a pocket gets its own pressure
    # from both writes, a band write never reaches another region's void, and the band writes to a
    # liquid cell come in the same order, so the last is the same.)
    if pbox[1] > pbox[0]:
        for i in range(max(pbox[0] - band, 0), min(pbox[1] + band, nx)):
            for j in range(max(pbox[2] - band, 0), min(pbox[3] + band, ny)):
                pv[i, j] = 0.0
                in_band[i, j] = 0
    edge = np.empty(nx * jw, dtype=np.int64)
    n_edge = 0
    bi0, bi1, bj0, bj1 = nx, 0, ny, 0
    for i in range(nx):
        in_i = i0 <= i < i1
        for j in range(jw):
            if not (in_i and j0 <= j < j1):  # the open air, a dry cavity or a wall
                if open_c[i, j] != 0:
                    prev[i, j] = 0 if open_c[i, j] > 0 else -1
                    if held[i, j] == 0:
                        p[i, j] = 0.0
                else:
                    prev[i, j] = -1
                continue
            c = label[i, j]
            if c < 0:
                prev[i, j] = -1
                if c == DRY and held[i, j] == 0:
                    p[i, j] = 0.0  # a void of no pocket
                continue
            rid = region_id[c]
            prev[i, j] = rid
            if rid <= 0:
                # a void cell of no pocket is at p = 0, also where a pocket was until now: the equation
                # of state visits only the liquid's rows, and a void cell beyond them that kept a vented
                # pocket's pressure would go on pushing the liquid beside it
                if held[i, j] == 0:
                    p[i, j] = 0.0
                continue
            pr = region_pressure[c]
            if held[i, j] == 0:
                p[i, j] = pr
            pv[i, j] = pr
            bi0, bi1, bj0, bj1 = min(bi0, i), max(bi1, i + 1), min(bj0, j), max(bj1, j + 1)
            # only a cell on the pocket's edge spreads the band: the band of an inner cell lies in the
            # edge cells' bands or in the pocket itself
            if i0 < i < i1 - 1 and j0 < j < j1 - 1:  # (the common case: all four inside the box)
                on_edge = (label[i - 1, j] != c or label[i + 1, j] != c or label[i, j - 1] != c or
                           label[i, j + 1] != c)
            else:
                on_edge = ((i > 0 and _label_at(label, open_c, i - 1, j, i0, i1, j0, j1) != c) or
                           (i < nx - 1 and _label_at(label, open_c, i + 1, j, i0, i1, j0, j1) != c) or
                           (j > 0 and _label_at(label, open_c, i, j - 1, i0, i1, j0, j1) != c) or
                           (j < ny - 1 and _label_at(label, open_c, i, j + 1, i0, i1, j0, j1) != c))
            if on_edge:
                edge[n_edge] = i * ny + j
                n_edge += 1
    if bi1 > bi0:
        pbox[0], pbox[1], pbox[2], pbox[3] = bi0, bi1, bj0, bj1
    else:
        pbox[0], pbox[1], pbox[2], pbox[3] = 0, 0, 0, 0
    top = j1
    for e in range(n_edge):
        i = edge[e] // ny
        j = edge[e] - i * ny
        c = label[i, j]
        pr = region_pressure[c]
        a0, a1 = max(i - band, 0), min(i + band + 1, nx)
        b0, b1 = max(j - band, 0), min(j + band + 1, ny)
        inside = i0 <= a0 and a1 <= i1 and j0 <= b0 and b1 <= j1
        for a in range(a0, a1):
            for b in range(b0, b1):
                la = label[a, b] if inside else _label_at(label, open_c, a, b, i0, i1, j0, j1)
                if la == -1 or la == c:  # the liquid around the pocket, not another region's void
                    pv[a, b] = pr
                    in_band[a, b] = 1
        if not inside:  # the band may reach above the box
            top = max(top, b1)
    pbox[4] = top


@njit(**SERIAL)
def dry_cavities(vol_c, au, av, M):
    """The open cells no path of open faces joins to the domain's edge and whose component holds
    no liquid (M = 0 in all of it): the slivers of cut cells the walls close off, and any cavity
    inside a wall.  No liquid can ever reach them, so they are neither atmosphere nor pocket: the
    air model gets them with vol_c = -1 and labels them DRY, a void of no pocket (a cavity of more
    than the smallest pocket's volume would otherwise be sealed as a pocket at the first
    labelling).  A closed container that holds liquid (the piston of the tests) is not one."""
    nx, ny = vol_c.shape
    atm = nx * ny
    parent = np.arange(nx * ny + 1)
    for i in range(nx):
        for j in range(ny):
            if not vol_c[i, j] > 0.0:
                continue
            k = i * ny + j
            if i > 0 and au[i, j] > 0.0 and vol_c[i - 1, j] > 0.0:
                _join(parent, k, k - ny)
            if j > 0 and av[i, j] > 0.0 and vol_c[i, j - 1] > 0.0:
                _join(parent, k, k - 1)
            if i == 0 or i == nx - 1 or j == 0 or j == ny - 1:
                _join(parent, k, atm)
    wet = np.zeros(nx * ny + 1, dtype=np.bool_)
    for i in range(nx):
        for j in range(ny):
            if vol_c[i, j] > 0.0 and M[i, j] != 0.0:
                wet[_find(parent, i * ny + j)] = True
    dry = np.zeros((nx, ny), dtype=np.bool_)
    root_atm = _find(parent, atm)
    for i in range(nx):
        for j in range(ny):
            if vol_c[i, j] > 0.0:
                r = _find(parent, i * ny + j)
                dry[i, j] = r != root_atm and not wet[r]
    return dry


@njit(**SERIAL)
def open_air_rows(vol_c, au, av):
    """ok[r] for r = 0 .. ny: whether every open cell of the rows j >= r reaches the open
    atmosphere (the domain's edge, as in label_voids) through open faces between cells of those
    rows alone.  Static (the walls).  Where no liquid lies at j >= r and ok[r], the labelling may
    stop at row r: all of the void above is the atmosphere's, whatever the liquid does below."""
    nx, ny = vol_c.shape
    atm = nx * ny
    parent = np.arange(nx * ny + 1)
    ok = np.zeros(ny + 1, dtype=np.bool_)
    ok[ny] = True
    n_closed = 0  # the components of the rows added so far that do not reach the atmosphere
    nbrs = np.empty(3, dtype=np.int64)
    for j in range(ny - 1, -1, -1):
        for i in range(nx):
            if not vol_c[i, j] > 0.0:
                continue
            k = i * ny + j
            n_closed += 1  # a component of its own, until joined
            m = 0
            if i > 0 and au[i, j] > 0.0 and vol_c[i - 1, j] > 0.0:
                nbrs[m] = k - ny
                m += 1
            if j < ny - 1 and av[i, j + 1] > 0.0 and vol_c[i, j + 1] > 0.0:
                nbrs[m] = k + 1
                m += 1
            if i == 0 or i == nx - 1 or j == 0 or j == ny - 1:
                nbrs[m] = atm
                m += 1
            for q in range(m):
                ra = _find(parent, k)
                rb = _find(parent, nbrs[q])
                if ra != rb:
                    _join(parent, ra, rb)
                    n_closed -= 1  # two components become one, or one joins the atmosphere
        ok[j] = n_closed == 0
    return ok
