"""Momentum on the staggered faces (pressure gradient with a ghost-fluid free surface,
gravity, limited upwind advection, viscosity) and the velocity extension into dry faces."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ...jit import PARALLEL, SERIAL
from .region import _u_range, _v_range


@njit(**SERIAL)
def _grad_p(pa, pb, fa, fb, dx, full, theta_min):
    """dp/dn between cell a (low side) and b (high side).  Between two full cells the plain
    difference; from a full cell to a partly void one (F < 1, at the void's pressure: 0, or a
    trapped pocket's) the free surface, where p is the void's, is placed (F_l - 1/2 + F_v) dx from
    the full cell's centre (ghost fluid, at least theta_min dx; exact for a level surface at any
    height); between two partly void cells 0.  Written as selects: which of two neighbours in a
    cavitated bulk is full is unpredictable, and branches cost the split step's face update a
    third of its time (the values are those of the branches, bit for bit: 1.0 dx is dx, and the
    division's result is dropped where neither cell is full)."""
    la = fa >= full
    lb = fb >= full
    t1 = max(fa - 0.5 + fb, theta_min)
    t2 = max(fb - 0.5 + fa, theta_min)
    th = 1.0 if (la and lb) else (t1 if la else t2)
    gp = (pb - pa) / (th * dx)
    return gp if (la or lb) else 0.0


@njit(**SERIAL)
def _minmod(a, b):
    # Written as two selects, not branches: the signs in noisy liquid are unpredictable and
    # the branches cost the momentum update 40% of its time (2.35 -> 1.44 ms a step of the
    # paper scene at t = 0.06 s, one thread; the same values, NaN included).
    m = a if abs(a) < abs(b) else b
    return 0.0 if a * b <= 0.0 else m


@njit(**SERIAL)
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


@njit(**PARALLEL)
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


@njit(**PARALLEL)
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
