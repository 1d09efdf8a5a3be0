"""Numba kernels of the VOF solver: arrays in, arrays out, no Python objects.

Grid conventions (shared with :mod:`wallimpact.vof.solver`):

* cells ``(i, j)``, ``0 <= i < nx`` along x, ``0 <= j < ny`` along y, square of side ``dx``;
  the lower-left corner of cell (i, j) is ``(x0 + i dx, y0 + j dx)``;
* staggered (MAC) velocities: ``u[i, j]`` (shape ``(nx+1, ny)``) on the vertical face between
  cells (i-1, j) and (i, j); ``v[i, j]`` (shape ``(nx, ny+1)``) on the horizontal face between
  (i, j-1) and (i, j).  Faces ``i = 0, nx`` / ``j = 0, ny`` are the domain edges;
* geometry as fractions (FAVOR, Hirt & Sicilian 1985): ``vol[i, j]`` the open (not solid)
  fraction of a cell's area, ``au``/``av`` the open fraction of a face's length;
* ``M`` the liquid mass of a cell (kg per metre of width), the conserved variable; ``F`` the
  liquid volume fraction of a cell's capacity ``vol_c``, derived from M
  (:func:`volume_fraction`).  Full cells (F = 1) carry the acoustic pressure; the others are
  at the void's p = 0.

Each kernel cites its source in its docstring.

What the per-step kernels' speed depends on (Numba 0.68, measured on the paper scene at
dx = 0.01 m, t = 0.06 s; results bit-identical before and after each change):

* a helper that takes arrays and branches is not free: Numba keeps reference counting of its
  array arguments on every call (60-80 ns a call, against 8 ns for the same arithmetic written
  in the loop), so the hot loops read the arrays themselves and call helpers of scalars
  (:func:`strip_area`, :func:`_normal_from`, :func:`_upwind2`);
* a signed index is wrapped around when negative (a compare and a select per read): where an
  index is known to be inside the array, reads use uint64 indices (every operand uint64:
  uint64 mixed with int64 types as float);
* unpredictable branches (signs in noisy liquid) cost more than the arithmetic they skip:
  :func:`_minmod` is two selects;
* a ``prange`` whose bound is a conditional expression is silently a plain ``range``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

_SER = dict(cache=True)  # helpers (scalar ones are inlined into the kernels) and the set-up geometry
_PAR = dict(parallel=True, cache=True)  # the per-step kernels: prange over blocks of rows i


# --- exact geometry: polygon clipping ----------------------------------------------------------
@njit(**_SER)
def _clip_half(xs, ys, n, axis, value, keep_below, ox, oy):
    """Sutherland-Hodgman: clip the polygon (xs, ys)[:n] by the half plane
    ``coord <= value`` (keep_below) or ``coord >= value``; the result goes to (ox, oy)."""
    m = 0
    for k in range(n):
        ax, ay = xs[k], ys[k]
        bx, by = xs[(k + 1) % n], ys[(k + 1) % n]
        ca = ax if axis == 0 else ay
        cb = bx if axis == 0 else by
        ina = ca <= value if keep_below else ca >= value
        inb = cb <= value if keep_below else cb >= value
        if ina:
            ox[m] = ax
            oy[m] = ay
            m += 1
        if ina != inb:
            t = (value - ca) / (cb - ca)
            if axis == 0:
                ox[m] = value
                oy[m] = ay + t * (by - ay)
            else:
                ox[m] = ax + t * (bx - ax)
                oy[m] = value
            m += 1
    return m


@njit(**_SER)
def polygon_rect_area(px, py, xa, ya, xb, yb):
    """Exact area of the intersection of a simple polygon (px, py) (any orientation, convex or
    not) with the rectangle [xa, xb] x [ya, yb]: Sutherland-Hodgman clipping of the polygon by
    the rectangle's four half planes (valid for a non-convex subject and a convex clip region;
    the degenerate edges it may leave have no area), then the shoelace formula."""
    n = px.shape[0]
    cap = 2 * n + 8
    ax = np.empty(cap)
    ay = np.empty(cap)
    bx = np.empty(cap)
    by = np.empty(cap)
    for k in range(n):
        ax[k] = px[k]
        ay[k] = py[k]
    m = _clip_half(ax, ay, n, 0, xa, False, bx, by)
    m = _clip_half(bx, by, m, 0, xb, True, ax, ay)
    m = _clip_half(ax, ay, m, 1, ya, False, bx, by)
    m = _clip_half(bx, by, m, 1, yb, True, ax, ay)
    area = 0.0
    for k in range(m):
        k1 = (k + 1) % m
        area += ax[k] * ay[k1] - ax[k1] * ay[k]
    return abs(0.5 * area)


@njit(**_SER)
def point_in_polygon(px, py, x, y):
    """Crossing-number test (a point exactly on an edge may go either way)."""
    n = px.shape[0]
    inside = False
    for k in range(n):
        x1, y1 = px[k], py[k]
        x2, y2 = px[(k + 1) % n], py[(k + 1) % n]
        if (y1 > y) != (y2 > y):
            xc = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            if x < xc:
                inside = not inside
    return inside


@njit(**_SER)
def segment_inside_length(px, py, ax, ay, bx, by):
    """Length of the part of the segment a-b inside the polygon: the segment is cut at every
    crossing with a polygon edge and each piece is tested at its midpoint."""
    n = px.shape[0]
    ts = np.empty(n + 2)
    ts[0] = 0.0
    ts[1] = 1.0
    m = 2
    dx, dy = bx - ax, by - ay
    for k in range(n):
        x1, y1 = px[k], py[k]
        ex, ey = px[(k + 1) % n] - x1, py[(k + 1) % n] - y1
        den = dx * ey - dy * ex
        if den == 0.0:
            continue  # parallel (or collinear: the midpoint test decides)
        t = ((x1 - ax) * ey - (y1 - ay) * ex) / den
        s = ((x1 - ax) * dy - (y1 - ay) * dx) / den
        if 0.0 < t < 1.0 and -1e-14 <= s <= 1.0 + 1e-14:
            ts[m] = t
            m += 1
    ts = np.sort(ts[:m])
    inside = 0.0
    for k in range(m - 1):
        if ts[k + 1] - ts[k] <= 0.0:
            continue
        tm = 0.5 * (ts[k] + ts[k + 1])
        if point_in_polygon(px, py, ax + tm * dx, ay + tm * dy):
            inside += ts[k + 1] - ts[k]
    return inside * math.hypot(dx, dy)


@njit(**_SER)
def solid_fractions(px, py, x0, y0, dx, nx, ny, cell_solid, u_solid, v_solid):
    """Add one solid polygon's share to the cells' solid area fractions ``cell_solid``
    [nx, ny] and the faces' solid length fractions ``u_solid`` [nx+1, ny], ``v_solid`` [nx, ny+1];
    only cells and faces in the polygon's bounding box are clipped."""
    pxmin, pxmax = px.min(), px.max()
    pymin, pymax = py.min(), py.max()
    i0 = max(0, int(math.floor((pxmin - x0) / dx)) - 1)
    i1 = min(nx, int(math.ceil((pxmax - x0) / dx)) + 1)
    j0 = max(0, int(math.floor((pymin - y0) / dx)) - 1)
    j1 = min(ny, int(math.ceil((pymax - y0) / dx)) + 1)
    area = dx * dx
    for i in range(i0, i1):
        xa = x0 + i * dx
        xb = xa + dx
        for j in range(j0, j1):
            ya = y0 + j * dx
            yb = ya + dx
            cell_solid[i, j] += polygon_rect_area(px, py, xa, ya, xb, yb) / area
    for i in range(i0, min(i1 + 1, nx + 1)):
        x = x0 + i * dx
        for j in range(j0, j1):
            ya = y0 + j * dx
            u_solid[i, j] += segment_inside_length(px, py, x, ya, x, ya + dx) / dx
    for i in range(i0, i1):
        xa = x0 + i * dx
        for j in range(j0, min(j1 + 1, ny + 1)):
            y = y0 + j * dx
            v_solid[i, j] += segment_inside_length(px, py, xa, y, xa + dx, y) / dx


# --- PLIC in a unit square (Scardovelli & Zaleski 2000, JCP 164) -----------------------------
@njit(**_SER)
def rect_area_below(nx, ny, alpha, w, h):
    """Area of {0 <= x <= w, 0 <= y <= h, nx x + ny y <= alpha} for nx, ny >= 0, nx + ny = 1."""
    if alpha <= 0.0 or w <= 0.0 or h <= 0.0:
        return 0.0
    if nx < 1e-7:
        return w * min(max(alpha / ny, 0.0), h)
    if ny < 1e-7:
        return h * min(max(alpha / nx, 0.0), w)
    a = alpha * alpha
    t = alpha - nx * w
    if t > 0.0:
        a -= t * t
    t = alpha - ny * h
    if t > 0.0:
        a -= t * t
    t = alpha - nx * w - ny * h
    if t > 0.0:
        a += t * t
    return min(max(a / (2.0 * nx * ny), 0.0), w * h)


@njit(**_SER)
def plic_alpha(nx, ny, f):
    """The line constant alpha with rect_area_below(nx, ny, alpha, 1, 1) = f: the analytic inverse
    of Scardovelli & Zaleski (2000) for nx, ny >= 0, nx + ny = 1."""
    m1 = min(nx, ny)
    m2 = max(nx, ny)
    if m1 < 1e-7:
        return f * m2
    v1 = 0.5 * m1 / m2
    if f <= v1:
        return math.sqrt(2.0 * m1 * m2 * f)
    if f <= 1.0 - v1:
        return f * m2 + 0.5 * m1
    return 1.0 - math.sqrt(max(2.0 * m1 * m2 * (1.0 - f), 0.0))


@njit(**_SER)
def _f_or(F, vol, i, j, fc):
    """F of a neighbour for the normal estimate; a solid or outside neighbour mirrors the cell."""
    nx, ny = F.shape
    if i < 0 or j < 0 or i >= nx or j >= ny or vol[i, j] <= 0.0:
        return fc
    return F[i, j]


@njit(**_SER)
def open_neighbours(vol):
    """int8 [nx, ny]: 1 where all eight neighbours of the cell lie in the grid and are open
    (vol > 0), the cells whose Youngs normal needs no mirroring (:func:`_normal_open`)."""
    nx, ny = vol.shape
    out = np.zeros((nx, ny), dtype=np.int8)
    for i in range(1, nx - 1):
        for j in range(1, ny - 1):
            ok = 1
            for a in range(i - 1, i + 2):
                for b in range(j - 1, j + 2):
                    if (a != i or b != j) and vol[a, b] <= 0.0:
                        ok = 0
            out[i, j] = ok
    return out


@njit(**_SER)
def _normal_from(f00, f01, f02, f10, f12, f20, f21, f22):
    """Youngs (1982) normal -grad F of a 3 x 3 block of F (the centre is not needed), pointing
    out of the liquid, normalised so that |nx| + |ny| = 1; (0, 0) for a uniform block."""
    gx = (f22 + 2.0 * f21 + f20) - (f02 + 2.0 * f01 + f00)
    gy = (f22 + 2.0 * f12 + f02) - (f20 + 2.0 * f10 + f00)
    s = abs(gx) + abs(gy)
    if s < 1e-12:
        return 0.0, 0.0
    return -gx / s, -gy / s


@njit(**_SER)
def _normal_open(F, i, j):
    """Youngs' normal of a cell whose eight neighbours are all open and in the grid (``nbr``):
    direct reads with unsigned indices (Numba wraps a negative signed index around, a compare
    and a select per index that LLVM cannot drop here; mixing uint64 with int64 types as
    float, hence every operand uint64)."""
    one = np.uint64(1)
    a = np.uint64(i)
    b = np.uint64(j)
    am = a - one
    ap = a + one
    bm = b - one
    bp = b + one
    return _normal_from(F[am, bm], F[am, b], F[am, bp], F[a, bm], F[a, bp], F[ap, bm], F[ap, b], F[ap, bp])


@njit(**_SER)
def _normal_mirrored(F, vol, i, j):
    """Youngs' normal with each solid or outside neighbour mirroring the cell (:func:`_f_or`)."""
    fc = F[i, j]
    return _normal_from(_f_or(F, vol, i - 1, j - 1, fc), _f_or(F, vol, i - 1, j, fc),
                        _f_or(F, vol, i - 1, j + 1, fc), _f_or(F, vol, i, j - 1, fc),
                        _f_or(F, vol, i, j + 1, fc), _f_or(F, vol, i + 1, j - 1, fc),
                        _f_or(F, vol, i + 1, j, fc), _f_or(F, vol, i + 1, j + 1, fc))


@njit(**_SER)
def strip_area(mx, my, f, s, axis, high):
    """Liquid area (in units of dx^2) of a cell of volume fraction f, 0 < f < 1, with the PLIC
    line of normal (mx, my), in the strip of width s (in dx) along its face on the high
    (``high``) or low side of ``axis`` (0: x, 1: y).  Scalars only: a helper that takes
    arrays and branches keeps Numba's reference counting of them on every call (measured:
    60-80 ns a call against 8 for the same arithmetic inline), so the hot loop of
    :func:`_face_fluxes` reads the arrays itself and calls this."""
    if mx == 0.0 and my == 0.0:
        return f * s
    if axis == 1:  # swap roles: the strip is along y
        mx, my = my, mx
    # Reflect so that both components are >= 0 (liquid in the corner at the origin).
    flip = mx < 0.0
    ax, ay = abs(mx), abs(my)
    alpha = plic_alpha(ax, ay, f)
    # Strip on the high side [1-s, 1] becomes [0, s] after a flip, and vice versa.
    if high != flip:
        return max(f - rect_area_below(ax, ay, alpha, 1.0 - s, 1.0), 0.0)
    return rect_area_below(ax, ay, alpha, s, 1.0)


# --- the active region: one range of j per row i ----------------------------------------------
# Every per-step kernel visits, in each row i of cells, only the cells rows[i, 0] <= j < rows[i, 1]
# (rows: int64 [nx, 2]; an empty row has rows[i, 0] >= rows[i, 1]) and their faces: the u faces
# of row i are those of cells i - 1 and i (:func:`_u_range`), the v faces j = rows[i, 0] ..
# rows[i, 1] (:func:`_v_range`).  The solver keeps two such regions: the liquid region (the
# cells holding liquid grown by two cells in i and j, from :func:`volume_fraction`) and the
# velocity region (grown by more, :func:`velocity_rows`); see VOFSolver.advance for the
# invariant that makes the values outside them correct without visiting them.
@njit(**_SER)
def _union(a0, a1, b0, b1):
    """The smallest range holding the ranges [a0, a1) and [b0, b1) (either may be empty)."""
    if a1 <= a0:
        return b0, b1
    if b1 <= b0:
        return a0, a1
    return min(a0, b0), max(a1, b1)


@njit(**_SER)
def _u_range(rows, i):
    """The range of j of the u faces visited in face row i (0 <= i <= nx): those of the cells
    i - 1 and i."""
    nx = rows.shape[0]
    a0, a1 = (rows[i - 1, 0], rows[i - 1, 1]) if i > 0 else (0, 0)
    b0, b1 = (rows[i, 0], rows[i, 1]) if i < nx else (0, 0)
    return _union(a0, a1, b0, b1)


@njit(**_SER)
def _v_range(rows, i):
    """The range of j of the v faces visited in row i: the faces of its cells."""
    if rows[i, 1] <= rows[i, 0]:
        return 0, 0
    return rows[i, 0], rows[i, 1] + 1


@njit(**_SER)
def _grown(ext, grow, i, ny):
    """Row i of the region of the cells within ``grow`` cells (in i and in j) of those of
    ``ext`` (int64 [nx, 2]: each row's first and last such j, inclusive; last < 0 for none)."""
    nx = ext.shape[0]
    lo, hi = ny, -1
    for k in range(max(i - grow, 0), min(i + grow + 1, nx)):
        if ext[k, 1] >= 0:
            lo = min(lo, ext[k, 0])
            hi = max(hi, ext[k, 1])
    if hi < 0:
        return 0, 0
    return max(lo - grow, 0), min(hi + grow + 1, ny)


@njit(**_SER)
def velocity_rows(ext, grow, ny, prev, out):
    """The velocity region of a step: ``out`` row i = the union of the cells within ``grow`` of
    the liquid (``ext``, from :func:`volume_fraction`) and ``prev`` row i (the region of the
    previous step), which then receives the new grown region.  Serial (a few microseconds).
    Returns the number of cells in ``out``."""
    nx = ext.shape[0]
    n = 0
    for i in range(nx):
        lo, hi = _grown(ext, grow, i, ny)
        a0, a1 = _union(lo, hi, prev[i, 0], prev[i, 1])
        out[i, 0] = a0
        out[i, 1] = a1
        prev[i, 0] = lo
        prev[i, 1] = hi
        n += max(a1 - a0, 0)
    return n


@njit(**_SER)
def balanced_split(rows, out):
    """Split the rows 0 .. nx - 1 of a region (``rows`` [nx, 2], as above) into
    k = out.size - 1 contiguous blocks of about equal work (a row's cells plus 4 for its
    overhead): block c is rows out[c] <= i < out[c + 1], out[0] = 0, out[k] = nx.  The per-step
    kernels run one block per thread (``prange`` over the blocks), so a thread's share follows
    the liquid, not the row count: at t = 0.06 s in the paper scene the interface rows lie
    near the wall and an equal split of the rows gave one thread 55% of the cells and 63% of
    the PLIC work.  Any split gives the same results (each row is computed on its own)."""
    nx = rows.shape[0]
    k = out.shape[0] - 1
    total = 0
    for i in range(nx):
        total += max(rows[i, 1] - rows[i, 0], 0) + 4
    out[0] = 0
    c = 1
    acc = 0
    for i in range(nx):
        if c >= k:
            break
        acc += max(rows[i, 1] - rows[i, 0], 0) + 4
        while c < k and acc * k >= c * total:
            out[c] = i + 1
            c += 1
    while c < k:
        out[c] = nx
        c += 1
    out[k] = nx


@njit(**_SER)
def _limited(fluxm, ratio, i, j, axis):
    """The flux of face (i, j) scaled by its donor's ratio (see :func:`sweep`)."""
    f = fluxm[i, j]
    if f > 0.0:
        r = ratio[i - 1, j] if axis == 0 else ratio[i, j - 1]
    elif f < 0.0:
        r = ratio[i, j]
    else:
        return f
    return f * r if r != 1.0 else f


# --- one direction of the split liquid-mass transport ----------------------------------------
@njit(**_SER)
def _face_fluxes(F, M, vol_c, vel, aper, vol, nbr, dt, dx, axis, fluxm, rows, i, nmax):
    """The unlimited mass fluxes of the faces of row i (see :func:`sweep`) into ``fluxm``."""
    if axis == 0:
        j0, j1 = _u_range(rows, i)
    else:
        j0, j1 = _v_range(rows, i)
    for j in range(j0, j1):
        un = vel[i, j]
        a = aper[i, j]
        fluxm[i, j] = 0.0
        if un == 0.0 or a <= 0.0:
            continue
        k = j if axis == 1 else i
        di = i
        dj = j
        if un > 0.0:
            if k == 0:
                continue  # nothing comes in from outside the domain
            di = i - 1 + axis
            dj = j - axis
        elif k == nmax:
            continue
        cap = F[di, dj] * vol_c[di, dj]
        if cap <= 0.0 or M[di, dj] <= 0.0:
            continue
        s = min(abs(un) * dt / dx, 1.0)
        f = F[di, dj]
        # The donor's PLIC strip: the array reads here, the geometry in strip_area (scalars).
        # A solid or outside neighbour mirrors the donor in its Youngs normal; nbr marks the
        # donors with none, which read their neighbours directly (the same arithmetic).
        if f >= 1.0:
            liq = s * a  # full donor: the whole strip
        elif f < 1e-6 or f > 1.0 - 1e-6:
            liq = f * s * a  # a trace of liquid (or of void): no geometry to reconstruct
        else:
            if nbr[di, dj]:
                mx, my = _normal_open(F, di, dj)
            else:
                mx, my = _normal_mirrored(F, vol, di, dj)
            liq = strip_area(mx, my, f, s, axis, un > 0.0) * a
        sgn = 1.0 if un > 0.0 else -1.0
        fluxm[i, j] = sgn * liq * M[di, dj] / cap


@njit(**_PAR)
def sweep(F, M, vol_c, vel, aper, vol, nbr, dt, dx, axis, fluxm, rows, ratio, split):
    """One direction-split sweep of the liquid mass M, with geometric (PLIC) fluxes.

    The volume crossing a face in dt is the PLIC liquid area of the donor cell's strip swept by
    the face velocity (Youngs normal, F of the donor) times the face's open fraction; the mass
    flux is that volume times the donor's liquid density M / (F V).  Each donor's total outflow
    is limited to what it holds, so M >= 0, and M is conserved to round-off: the fluxes are
    differences of one face array.  Afterwards F = min(1, M / (rho0 V)) is updated by
    :func:`volume_fraction`.  In full cells the flux is the first-order upwind mass flux
    rho u A dt, i.e. the continuity equation of the acoustic liquid; at the free surface it is
    the geometric VOF flux of the liquid at p = 0 (rho = rho0).

    Only the cells of the liquid region ``rows`` (the liquid grown by two cells: see
    :func:`volume_fraction`; a sweep moves liquid by at most one cell) and their faces are
    visited.  Parallel over i in three passes, each writing only its own face or cell: the
    unlimited face fluxes (into ``fluxm`` [nx+1, ny+1], work space; a face with a flux has a
    donor holding liquid, so it is visited); each donor's limiting ratio
    r = min(1, M / outflow) (into ``ratio`` [nx, ny], work space); then M from the limited
    fluxes, a face's flux scaled by its donor's ratio (:func:`_limited`).  This is the same
    arithmetic as limiting the fluxes in place cell after cell: a face is scaled only by its
    donor, once, and a donor's ratio depends only on its own outflow faces, which no other
    cell scales.

    Returns the mass that left through the domain edges (kg/m)."""
    nx, ny = F.shape
    nmax = nx if axis == 0 else ny
    ax = 1 if axis == 1 else 0
    # (A prange bound given as a conditional expression is silently not parallelised, and the
    # unsigned loop index mixed with signed integers types as float: hence the int64 index.)
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx + 1 - ax
        for i in range(split[ck], i_hi):
            _face_fluxes(F, M, vol_c, vel, aper, vol, nbr, dt, dx, ax, fluxm, rows, np.int64(i), nmax)
    # Limit each donor's total outflow to its content: the ratio its outflow faces take.
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            for j in range(rows[i, 0], rows[i, 1]):
                lo = fluxm[i, j]
                hi = fluxm[i + 1, j] if axis == 0 else fluxm[i, j + 1]
                out = max(-lo, 0.0) + max(hi, 0.0)
                have = M[i, j]
                r = 1.0
                if out > have and out > 0.0:
                    r = max(have, 0.0) / out
                ratio[i, j] = r
    # What leaves through the domain edges (serial: the sum in the order of the faces).
    lost = 0.0
    if axis == 0:
        a0, a1 = _u_range(rows, 0)
        b0, b1 = _u_range(rows, nx)
        c0, c1 = _union(a0, a1, b0, b1)
        for j in range(c0, c1):
            if a0 <= j < a1:
                lost += max(-_limited(fluxm, ratio, 0, j, axis), 0.0)
            if b0 <= j < b1:
                lost += max(_limited(fluxm, ratio, nx, j, axis), 0.0)
    else:
        for i in range(nx):
            j0, j1 = _v_range(rows, i)
            if j1 > j0 and j0 == 0:
                lost += max(-_limited(fluxm, ratio, i, 0, axis), 0.0)
            if j1 > j0 and j1 == ny + 1:
                lost += max(_limited(fluxm, ratio, i, ny, axis), 0.0)
    # The update, _limited written out (a helper taking arrays costs Numba's reference counting
    # on every call, see strip_area): a face's flux is scaled by its donor's ratio; r = 1 leaves
    # it unchanged, so the product is taken always.
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            for j in range(rows[i, 0], rows[i, 1]):
                rc = ratio[i, j]
                if axis == 0:
                    lo = fluxm[i, j]
                    hi = fluxm[i + 1, j]
                    if lo > 0.0:
                        lo *= ratio[i - 1, j]
                    elif lo < 0.0:
                        lo *= rc
                    if hi > 0.0:
                        hi *= rc
                    elif hi < 0.0:
                        hi *= ratio[i + 1, j]
                else:
                    lo = fluxm[i, j]
                    hi = fluxm[i, j + 1]
                    if lo > 0.0:
                        lo *= ratio[i, j - 1]
                    elif lo < 0.0:
                        lo *= rc
                    if hi > 0.0:
                        hi *= rc
                    elif hi < 0.0:
                        hi *= ratio[i, j + 1]
                m = M[i, j] + (lo - hi)
                M[i, j] = 0.0 if m < 0.0 else m  # round-off of the limiter (a NaN stays, to be reported)
    return lost


@njit(**_PAR)
def volume_fraction(M, vol_c, dx, rho0, rho_min, held, F, rows, ext, split):
    """F from the liquid mass.  Liquid at p = 0 has the density rho0, so a cell holding less than
    rho0 V is partly void, F = M / (rho0 V dx^2), and one holding more is full (F = 1) and
    compressed; a cell that holds its liquid under tension (``held``, see
    :func:`equation_of_state`) stays full down to rho_min.

    Only the cells of ``rows`` are visited: the caller's invariant is that outside them M = 0,
    held = 0 and F = 0 (the region of the previous call, which a sweep does not leave).
    ``ext`` [nx, 2] (int64) receives each row's first and last cell holding liquid (M != 0,
    which counts a non-finite M, or held; last = -1 for none) and ``rows`` the liquid region:
    those cells grown by two cells in i and j (:func:`_grown`), clipped to the grid.
    Parallel over i."""
    nx, ny = F.shape
    area = dx * dx
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            jlo, jhi = ny, -1
            for j in range(rows[i, 0], rows[i, 1]):
                cap = vol_c[i, j] * area
                if cap > 0.0:
                    r = M[i, j] / cap
                    if r >= rho0 or (held[i, j] == 1 and r >= rho_min):
                        F[i, j] = 1.0
                    else:
                        F[i, j] = r / rho0
                else:
                    F[i, j] = 0.0
                if M[i, j] != 0.0 or held[i, j] != 0:
                    jlo = min(jlo, j)
                    jhi = max(jhi, j)
            ext[i, 0] = jlo
            ext[i, 1] = jhi
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            lo, hi = _grown(ext, 2, i, ny)
            rows[i, 0] = lo
            rows[i, 1] = hi


@njit(**_SER)
def _interior(held, au, av, i, j):
    """True when every open face of cell (i, j) leads to a held (full) cell."""
    nx, ny = held.shape
    if au[i, j] > 0.0 and (i == 0 or held[i - 1, j] == 0):
        return False
    if au[i + 1, j] > 0.0 and (i == nx - 1 or held[i + 1, j] == 0):
        return False
    if av[i, j] > 0.0 and (j == 0 or held[i, j - 1] == 0):
        return False
    if av[i, j + 1] > 0.0 and (j == ny - 1 or held[i, j + 1] == 0):
        return False
    return True


# --- equation of state ------------------------------------------------------------------------
@njit(**_PAR)
def equation_of_state(F, M, vol_c, au, av, dx, rho0, c0, rho_min, held, rho, p, rows, held_new, colerr, colbad, split):
    """Acoustic equation of state with a void at p = 0 and cavitation.

    A full cell holds liquid at rho = M / (V dx^2) and p = c0^2 (rho - rho0).  A cell is full
    when rho >= rho0, or when it was full, all its open neighbours were full (it is inside the
    liquid, not at a free surface) and rho >= rho_min: the liquid holds a tension of at most
    c0^2 (rho0 - rho_min) (``vof.tension``) before it cavitates.  Any other cell is at the
    void's p = 0 with its liquid at rho0 and F = M / (rho0 V dx^2).  ``held`` is updated.

    Only the cells of the liquid region ``rows`` (from :func:`volume_fraction`: it holds every
    cell with liquid or held) are visited; outside it a cell is empty, not held, at p = 0 and
    rho0, as this kernel left it when the cell was last visited.  Parallel over i: the new held
    flags go to ``held_new`` (int8 work space) first, so that every cell's neighbour test reads
    the old flags; the reductions go through the per-row arrays ``colerr`` (float) and
    ``colbad`` (int64) [nx].

    Returns max |rho/rho0 - 1| over the full cells and the number of non-finite values."""
    nx, ny = F.shape
    area = dx * dx
    c2 = c0 * c0
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            for j in range(rows[i, 0], rows[i, 1]):
                cap = vol_c[i, j] * area
                new = 0
                if cap > 0.0:
                    r = M[i, j] / cap
                    if r >= rho0:
                        new = 1
                    elif held[i, j] == 1 and r >= rho_min and rho_min < rho0 and _interior(held, au, av, i, j):
                        new = 1
                held_new[i, j] = new
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            ce = 0.0
            cb = 0
            for j in range(rows[i, 0], rows[i, 1]):
                if not math.isfinite(M[i, j]):
                    cb += 1
                h = held_new[i, j]
                held[i, j] = h
                cap = vol_c[i, j] * area
                if h == 1:
                    r = M[i, j] / cap
                    F[i, j] = 1.0
                    rho[i, j] = r
                    p[i, j] = c2 * (r - rho0)
                    e = abs(r / rho0 - 1.0)
                    if not (e <= ce):
                        ce = e if math.isfinite(e) else np.inf
                else:
                    if cap > 0.0:
                        F[i, j] = min(M[i, j] / (rho0 * cap), 1.0)
                    rho[i, j] = rho0
                    p[i, j] = 0.0
            colerr[i] = ce
            colbad[i] = cb
    err = 0.0
    bad = 0
    for i in range(nx):
        bad += colbad[i]
        if not (colerr[i] <= err):
            err = colerr[i]
    return err, bad


@njit(**_PAR)
def damped_pressure(p, F, u, v, au, av, vol_c, dx, rho0, c0, alpha, full, pd, rows, split):
    """Pressure with acoustic damping for the momentum equation: in full cells
    pd = p - alpha rho0 c0 dx div(u) (a bulk viscosity alpha c0 dx, the dissipation an upwind
    acoustic Riemann flux would add; zero in uniform compression, so it leaves a Joukowsky
    plateau and hydrostatics untouched and only damps grid-scale acoustic noise).  Only the
    cells of ``rows`` are visited (they must include every full cell: pd is read only there,
    and is 0 elsewhere once visited)."""
    nx, ny = F.shape
    k = alpha * rho0 * c0
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            for j in range(rows[i, 0], rows[i, 1]):
                if F[i, j] >= full and vol_c[i, j] > 0.0:
                    div = (u[i + 1, j] * au[i + 1, j] - u[i, j] * au[i, j]
                           + v[i, j + 1] * av[i, j + 1] - v[i, j] * av[i, j]) / vol_c[i, j]
                    pd[i, j] = p[i, j] - k * div
                else:
                    pd[i, j] = 0.0


# --- momentum ---------------------------------------------------------------------------------
@njit(**_SER)
def _grad_p(pa, pb, fa, fb, dx, full, theta_min):
    """dp/dn between cell a (low side) and b (high side).  Between two full cells the plain
    difference; from a full cell to a partly void one (F < 1, p = 0) the free surface, where
    p = 0, is placed (F_l - 1/2 + F_v) dx from the full cell's centre (ghost fluid, at least
    theta_min dx; exact for a level surface at any height); between two partly void cells 0."""
    la = fa >= full
    lb = fb >= full
    if la and lb:
        return (pb - pa) / dx
    if la:
        th = max(fa - 0.5 + fb, theta_min)
        return (0.0 - pa) / (th * dx)
    if lb:
        th = max(fb - 0.5 + fa, theta_min)
        return (pb - 0.0) / (th * dx)
    return 0.0


@njit(**_SER)
def _minmod(a, b):
    # Written as two selects, not branches: the signs in noisy liquid are unpredictable and
    # the branches cost the momentum update 40% of its time (2.35 -> 1.44 ms a step of the
    # paper scene at t = 0.06 s, one thread; the same values, NaN included).
    m = a if abs(a) < abs(b) else b
    return 0.0 if a * b <= 0.0 else m


@njit(**_SER)
def _upwind2(m2, m1, c, p1, p2, vel):
    """Limited second-order upwind difference (times dx) of a velocity component along a line
    m2, m1, c, p1, p2 for the advecting velocity vel: the first-order upwind difference plus
    the smaller (minmod) of the second-order upwind and the central corrections; first order
    where they disagree (extrema, the edge of the liquid)."""
    if vel > 0.0:
        d = c - m1
        return d + _minmod(0.5 * (d - (m1 - m2)), 0.5 * ((p1 - c) - d))
    d = p1 - c
    return d + _minmod(0.5 * (d - (p2 - p1)), 0.5 * ((c - m1) - d))


@njit(**_PAR)
def momentum(u, v, p, F, au, av, dt, dx, rho0, g, nu, full, theta_min, feps, un, vn, code_u, code_v, rows, split):
    """New face velocities (un, vn) from (u, v): pressure gradient over rho0 (acoustic
    approximation; a face with no open area carries no velocity), gravity on v, limited
    second-order upwind advection (:func:`_upwind2`) and laminar viscosity (solid neighbours
    count as no-slip).

    Face codes: 2 next to a full cell or between two cells with F >= 1/2 (the momentum
    equation with the pressure gradient of :func:`_grad_p`, zero between two partly void
    cells), 1 wet otherwise (ballistic:
    gravity and advection only; a face next to a code-2 face is overwritten by
    :func:`extrapolate`), 0 dry or closed.  Domain edges let
    liquid out, never in.

    Only the faces of the velocity region ``rows`` are computed (un, vn, code_u, code_v
    elsewhere are left as they are): the caller passes a region that holds every face next to
    a cell with F > feps and every face where u or v is not 0.  Parallel over i (each face
    writes only itself)."""
    nx, ny = F.shape
    inv = 1.0 / dx
    nu_dx2 = nu / (dx * dx)
    # u faces.  Every array is read with unsigned indices (iu, ju; Numba wraps a negative
    # signed index around, a compare and a select per read), each read guarded by the test of
    # the signed index that keeps it inside the array, as before.
    one = np.uint64(1)
    two = np.uint64(2)
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx + 1
        for i in range(split[ck], i_hi):
            j0, j1 = _u_range(rows, i)
            iu = np.uint64(i)
            for j in range(j0, j1):
                ju = np.uint64(j)
                code_u[iu, ju] = 0
                un[iu, ju] = 0.0
                if au[iu, ju] <= 0.0:
                    continue
                fl = F[iu - one, ju] if i > 0 else 0.0
                fr = F[iu, ju] if i < nx else 0.0
                if fl <= feps and fr <= feps:
                    continue
                liquid = (fl >= 0.5 and fr >= 0.5) or fl >= full or fr >= full
                code_u[iu, ju] = 2 if liquid else 1
                if i == 0 or i == nx:
                    continue  # set below from the inner face
                uc = u[iu, ju]
                vb = 0.25 * (v[iu - one, ju] + v[iu, ju] + v[iu - one, ju + one] + v[iu, ju + one])
                ul = u[iu - one, ju]
                ur = u[iu + one, ju]
                ud = u[iu, ju - one] if j > 0 else uc
                uu = u[iu, ju + one] if j < ny - 1 else uc
                ull = u[iu - two, ju] if i > 1 else ul
                urr = u[iu + two, ju] if i < nx - 1 else ur
                udd = u[iu, ju - two] if j > 1 else ud
                uuu = u[iu, ju + two] if j < ny - 2 else uu
                dudx = _upwind2(ull, ul, uc, ur, urr, uc) * inv
                dudy = _upwind2(udd, ud, uc, uu, uuu, vb) * inv
                lap = (ul + ur + ud + uu - 4.0 * uc) * nu_dx2
                gp = _grad_p(p[iu - one, ju], p[iu, ju], fl, fr, dx, full, theta_min) if liquid else 0.0
                un[iu, ju] = uc + dt * (-gp / rho0 - uc * dudx - vb * dudy + lap)
    j0, j1 = _u_range(rows, 0)
    for j in range(j0, j1):
        if code_u[0, j] > 0:
            un[0, j] = min(un[1, j], 0.0) if nx > 1 else 0.0
    j0, j1 = _u_range(rows, nx)
    for j in range(j0, j1):
        if code_u[nx, j] > 0:
            un[nx, j] = max(un[nx - 1, j], 0.0) if nx > 1 else 0.0
    # v faces (unsigned reads, as above)
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            j0, j1 = _v_range(rows, i)
            iu = np.uint64(i)
            for j in range(j0, j1):
                ju = np.uint64(j)
                code_v[iu, ju] = 0
                vn[iu, ju] = 0.0
                if av[iu, ju] <= 0.0:
                    continue
                fb = F[iu, ju - one] if j > 0 else 0.0
                ft = F[iu, ju] if j < ny else 0.0
                if fb <= feps and ft <= feps:
                    continue
                liquid = (fb >= 0.5 and ft >= 0.5) or fb >= full or ft >= full
                code_v[iu, ju] = 2 if liquid else 1
                if j == 0 or j == ny:
                    continue
                vc = v[iu, ju]
                ub = 0.25 * (u[iu, ju - one] + u[iu + one, ju - one] + u[iu, ju] + u[iu + one, ju])
                vd = v[iu, ju - one]
                vu = v[iu, ju + one]
                vl = v[iu - one, ju] if i > 0 else vc
                vr = v[iu + one, ju] if i < nx - 1 else vc
                vdd = v[iu, ju - two] if j > 1 else vd
                vuu = v[iu, ju + two] if j < ny - 1 else vu
                vll = v[iu - two, ju] if i > 1 else vl
                vrr = v[iu + two, ju] if i < nx - 2 else vr
                dvdy = _upwind2(vdd, vd, vc, vu, vuu, vc) * inv
                dvdx = _upwind2(vll, vl, vc, vr, vrr, ub) * inv
                lap = (vl + vr + vd + vu - 4.0 * vc) * nu_dx2
                gp = _grad_p(p[iu, ju - one], p[iu, ju], fb, ft, dx, full, theta_min) if liquid else 0.0
                vn[iu, ju] = vc + dt * (-gp / rho0 - g - ub * dvdx - vc * dvdy + lap)
    for i in range(nx):
        j0, j1 = _v_range(rows, i)
        if j1 > j0 and j0 == 0 and code_v[i, 0] > 0:
            vn[i, 0] = min(vn[i, 1], 0.0) if ny > 1 else 0.0
        if j1 > j0 and j1 == ny + 1 and code_v[i, ny] > 0:
            vn[i, ny] = max(vn[i, ny - 1], 0.0) if ny > 1 else 0.0


@njit(**_PAR)
def extrapolate(wn, w, aper, code, n_pass, gen, v_extra, rows, axis, colmax, split):
    """Velocity extension from the liquid faces (code 2): in a first pass every open face next
    to a liquid face, ballistic or dry, takes the mean of its liquid neighbours (so that the
    free surface moves with the liquid beneath it, instead of falling freely); then
    ``n_pass`` passes fill dry open faces from any known neighbour, so that a face that becomes
    wet starts with the adjacent liquid's velocity.  Other dry faces get 0.  ``gen`` (int16,
    the shape of w) is work space: the pass in which a face became known.
    Faces that are not liquid (spray, ballistic or extended) are limited to the fastest liquid
    face plus ``v_extra`` (the free-fall speed over the domain height, sqrt(2 g H)): no
    ballistic motion can be faster, and in cells holding a vanishing amount of liquid the
    explicit update could otherwise grow without bound (seen: a void face at 1e10 m/s,
    growing 12% a step, at v0 = 6 m/s, t = 0.29 s).  Returns max |w| over the faces.

    The face values come from ``wn`` (the momentum update; it may be ``w`` itself) and go to
    ``w``.  Only the faces of the velocity region ``rows`` are visited (``axis`` 0: w holds u
    faces, 1: v faces): the caller's region holds every face with a code and the n_pass + 1
    faces beyond them; outside it code must be 0, w 0 and gen unknown (1000), as this kernel
    leaves every face it does not reach.

    Parallel over i.  Each pass is a Jacobi sweep, so the order of the faces does not matter:
    the first pass reads only liquid faces (code 2, values from wn), which it does not change,
    and writes the others; pass p reads faces of generation < 3 + p (their gen and w) and
    writes only faces of unknown generation, giving them 3 + p, so the generation test of a
    neighbour that the pass may be changing gives the same answer before and after.  The
    maxima go through the per-row array ``colmax`` [w.shape[0]] (max is exact in any order)."""
    n0, n1 = w.shape
    unknown = 1000
    # The liquid faces keep their values; the first pass extends them to their neighbours.
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else n0
        for i in range(split[ck], i_hi):
            m = 0.0
            j0, j1 = _u_range(rows, i) if axis == 0 else _v_range(rows, i)
            for j in range(j0, j1):
                c = code[i, j]
                if c == 2:
                    gen[i, j] = 0
                    x = wn[i, j]
                    w[i, j] = x
                    if aper[i, j] > 0.0 and abs(x) > m:
                        m = abs(x)
                    continue
                x = wn[i, j] if c == 1 else 0.0
                gg = 1 if c == 1 else unknown
                if aper[i, j] > 0.0:
                    # the mean of the liquid (code 2) neighbours, written out here: a helper taking
                    # arrays costs Numba's reference counting on every call (see strip_area)
                    s = 0.0
                    k = 0
                    if i > 0 and code[i - 1, j] == 2:
                        s += wn[i - 1, j]
                        k += 1
                    if i < n0 - 1 and code[i + 1, j] == 2:
                        s += wn[i + 1, j]
                        k += 1
                    if j > 0 and code[i, j - 1] == 2:
                        s += wn[i, j - 1]
                        k += 1
                    if j < n1 - 1 and code[i, j + 1] == 2:
                        s += wn[i, j + 1]
                        k += 1
                    if k > 0:
                        x = s / k
                        if c == 0:
                            gg = 2
                w[i, j] = x
                gen[i, j] = gg
            colmax[i] = m
    vliq = 0.0
    for i in range(n0):
        if colmax[i] > vliq:
            vliq = colmax[i]
    for p in range(n_pass):
        level = 3 + p
        for ck in prange(split.shape[0] - 1):
            i_hi = split[ck + 1] if ck < split.shape[0] - 2 else n0
            for i in range(split[ck], i_hi):
                j0, j1 = _u_range(rows, i) if axis == 0 else _v_range(rows, i)
                for j in range(j0, j1):
                    if gen[i, j] != unknown or aper[i, j] <= 0.0:
                        continue
                    s = 0.0  # the mean of the neighbours known before this pass
                    k = 0
                    if i > 0 and gen[i - 1, j] < level:
                        s += w[i - 1, j]
                        k += 1
                    if i < n0 - 1 and gen[i + 1, j] < level:
                        s += w[i + 1, j]
                        k += 1
                    if j > 0 and gen[i, j - 1] < level:
                        s += w[i, j - 1]
                        k += 1
                    if j < n1 - 1 and gen[i, j + 1] < level:
                        s += w[i, j + 1]
                        k += 1
                    if k > 0:
                        w[i, j] = s / k
                        gen[i, j] = level
    cap = vliq + v_extra
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else n0
        for i in range(split[ck], i_hi):
            m = 0.0
            j0, j1 = _u_range(rows, i) if axis == 0 else _v_range(rows, i)
            for j in range(j0, j1):
                if gen[i, j] == unknown or aper[i, j] <= 0.0:
                    w[i, j] = 0.0
                    continue
                if gen[i, j] != 0:
                    w[i, j] = min(max(w[i, j], -cap), cap)
                if abs(w[i, j]) > m:
                    m = abs(w[i, j])
            colmax[i] = m
    vmax = 0.0
    for i in range(n0):
        if colmax[i] > vmax:
            vmax = colmax[i]
    return vmax


# --- diagnostics -----------------------------------------------------------------------------
@njit(**_SER)
def region_sum(a, rows):
    """Sum of a [nx, ny] over the region ``rows`` (zero outside it), compensated (Neumaier
    1974): the error is about one rounding of the result whatever the number of terms, as
    math.fsum's nearly, at 50 microseconds for the paper scene's liquid region instead of
    fsum's 7 ms over the whole grid (called at every sample interval, 1,000 times in 0.1 s)."""
    s = 0.0
    c = 0.0
    for i in range(a.shape[0]):
        for j in range(rows[i, 0], rows[i, 1]):
            x = a[i, j]
            t = s + x
            if abs(s) >= abs(x):
                c += (s - t) + x
            else:
                c += (x - t) + s
            s = t
    return s + c


# --- wall pressure ----------------------------------------------------------------------------
@njit(**_SER)
def probe_pressure(px, py, nxs, nys, p, F, vol, x0, y0, dx, dist, rho0, g, dry_fraction, out):
    """Pressure at wall points (px, py) with normals (nxs, nys) into the liquid.

    The point q = probe + dist * normal is interpolated bilinearly from the 4 surrounding cell
    centres, using only open cells whose centre is not more than dx/2 behind the wall line;
    each liquid cell's (F >= 1/2) pressure is carried to the wall point hydrostatically,
    p + rho0 g (y_cell - y_probe).  A point reads 0 where the stencil's liquid weight is below
    1/2 or its F-weighted liquid fraction below ``dry_fraction``."""
    nx, ny = F.shape
    for k in range(px.shape[0]):
        qx = px[k] + dist * nxs[k]
        qy = py[k] + dist * nys[k]
        fi = (qx - x0) / dx - 0.5
        fj = (qy - y0) / dx - 0.5
        i0 = int(math.floor(fi))
        j0 = int(math.floor(fj))
        tx = fi - i0
        ty = fj - j0
        wsum = 0.0
        wliq = 0.0
        wf = 0.0
        psum = 0.0
        for a in range(2):
            for b in range(2):
                i = i0 + a
                j = j0 + b
                if i < 0 or j < 0 or i >= nx or j >= ny or vol[i, j] <= 0.0:
                    continue
                xc = x0 + (i + 0.5) * dx
                yc = y0 + (j + 0.5) * dx
                if (xc - px[k]) * nxs[k] + (yc - py[k]) * nys[k] < -0.5 * dx:
                    continue
                w = (tx if a == 1 else 1.0 - tx) * (ty if b == 1 else 1.0 - ty)
                w = max(w, 1e-12)
                wsum += w
                wf += w * min(max(F[i, j], 0.0), 1.0)
                if F[i, j] >= 0.5:
                    wliq += w
                    psum += w * (p[i, j] + rho0 * g * (yc - py[k]))
        if wsum <= 0.0 or wliq < 0.5 * wsum or wf < dry_fraction * wsum:
            out[k] = 0.0
        else:
            out[k] = psum / wliq


@njit(**_PAR)
def cell_velocity(u, v, uc, vc):
    """Cell-centred velocities (mean of the two faces)."""
    nx, ny = uc.shape
    for i in prange(nx):
        for j in range(ny):
            uc[i, j] = 0.5 * (u[i, j] + u[i + 1, j])
            vc[i, j] = 0.5 * (v[i, j] + v[i, j + 1])
