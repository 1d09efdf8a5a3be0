"""Numba kernels of the WCSPH solver: arrays in, arrays out, no Python objects.

Particle kinds: FLUID moves; WALL is a fixed boundary (dummy) particle whose pressure
and velocity are extrapolated from the fluid (Adami, Hu & Adams 2012, JCP 231, eqs.
22-28); ESCAPED is a fluid particle that left the domain: frozen, outside every cell.

Conventions (PySPH-like): ``i`` is the destination, ``j`` the source, ``dx = x_i - x_j``,
``r = |dx|``, ``grad_i W_ij = F(r) * dx`` with ``F = W'(r)/r``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..jit import PARALLEL, PARALLEL_SUMS, SERIAL

FLUID = np.int8(0)
WALL = np.int8(1)
ESCAPED = np.int8(2)



# --- Wendland C2 kernel in 2D, compact support 2h (Dehnen & Aly 2012, MNRAS 425) ---------------
@njit(**SERIAL)
def wendland_w(r, h):
    """W(r) = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1), q = r/h <= 2."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return 7.0 / (4.0 * math.pi * h * h) * t * t * t * t * (2.0 * q + 1.0)


@njit(**SERIAL)
def wendland_wf(r, h):
    """(W(r), F(r) = W'(r)/r) together, so that grad W = F * dx; F = -5 * 7/(4 pi h^4) (1 - q/2)^3.

    The force kernel uses this one function, so the tests of W and F test what it computes."""
    t = max(1.0 - 0.5 * r / h, 0.0)
    c = 7.0 / (4.0 * math.pi * h * h)
    t3 = t * t * t
    return c * t3 * t * (5.0 - 4.0 * t), -5.0 * c / (h * h) * t3


@njit(**PARALLEL)
def kernel_values(r, h):
    """W and F = W'/r for an array of distances (used by the tests)."""
    w = np.empty_like(r)
    f = np.empty_like(r)
    for k in prange(r.shape[0]):
        w[k], f[k] = wendland_wf(r[k], h)
    return w, f


# --- Cell-linked list and neighbour list -----------------------------------------------------
@njit(**PARALLEL)
def assign_cells(x, y, kind, xmin, ymin, cell_size, ncx, ncy):
    """Cell index of every particle; escaped particles go to the sentinel cell ncx*ncy."""
    n = x.shape[0]
    cell = np.empty(n, dtype=np.int64)
    sentinel = ncx * ncy
    for i in prange(n):
        if kind[i] == ESCAPED:
            cell[i] = sentinel
            continue
        ix = int((x[i] - xmin) / cell_size)
        iy = int((y[i] - ymin) / cell_size)
        ix = min(max(ix, 0), ncx - 1)
        iy = min(max(iy, 0), ncy - 1)
        cell[i] = iy * ncx + ix
    return cell


@njit(**PARALLEL)
def counting_sort(cell, ncells, threads=1):
    """Stable counting sort by cell: returns (order, start) with particles of cell c at
    order[start[c]:start[c+1]]; ``ncells`` includes the sentinel cell.

    Parallel in chunks of particles: a histogram per chunk, the offsets of every (cell, chunk)
    pair (cell-major, so each cell's particles stay in their original order), then each chunk
    scatters its own particles.  A stable sort's result is unique, so it does not depend on the
    number of chunks or threads (``threads``: the number of chunks to aim at, from the caller:
    a kernel that asked numba for it could not be cached)."""
    n = cell.shape[0]
    nch = max(1, min(threads, n // 4096))
    size = (n + nch - 1) // nch
    counts = np.zeros((nch, ncells), dtype=np.int64)
    for k in prange(nch):
        for i in range(k * size, min((k + 1) * size, n)):
            counts[k, cell[i]] += 1
    # Offsets: cell-major, chunk-minor; the cells split into nch blocks scanned in parallel.
    bsize = (ncells + nch - 1) // nch
    btot = np.zeros(nch + 1, dtype=np.int64)
    for b in prange(nch):
        t = 0
        for c in range(b * bsize, min((b + 1) * bsize, ncells)):
            for k in range(nch):
                t += counts[k, c]
        btot[b + 1] = t
    for b in range(nch):
        btot[b + 1] += btot[b]
    start = np.empty(ncells + 1, dtype=np.int64)
    for b in prange(nch):
        run = btot[b]
        for c in range(b * bsize, min((b + 1) * bsize, ncells)):
            start[c] = run
            for k in range(nch):
                m = counts[k, c]
                counts[k, c] = run
                run += m
    start[ncells] = n
    order = np.empty(n, dtype=np.int64)
    for k in prange(nch):
        for i in range(k * size, min((k + 1) * size, n)):
            c = cell[i]
            order[counts[k, c]] = i
            counts[k, c] += 1
    return order, start


@njit(**PARALLEL)
def permute_rows(state, order, out):
    """out[:, k] = state[:, order[k]] for a [fields, n] array."""
    nf = state.shape[0]
    for k in prange(order.shape[0]):
        j = order[k]
        for f in range(nf):
            out[f, k] = state[f, j]
    return out


@njit(**PARALLEL)
def permute_int(a, order):
    out = np.empty_like(a)
    for k in prange(order.shape[0]):
        out[k] = a[order[k]]
    return out


@njit(**PARALLEL)
def build_neighbours(x, y, kind, start, xmin, ymin, cell_size, ncx, ncy, support, nbr, count):
    """Fixed-width neighbour list of particles sorted by cell.

    Fluid particles list every fluid and wall particle within ``support``; wall particles
    list only fluid ones (all the wall extrapolation needs).  ``count[i]`` may exceed
    ``nbr.shape[1]``: the caller then grows the list and calls again.  Returns max count.

    Measured alternatives (80,000 particles, one core): a half list, each fluid pair once
    with the rates scattered to both, made the rate evaluation slower (16.3 against 11.8 ms:
    the scattered writes keep the rate loop from vectorising); a branch-free compaction of
    the candidates made this search slower (12.6 against 10.5 ms); cells of h rather than
    2h (a 5 x 5 search, 30% fewer candidates) made it faster (10.5 against 14.6 ms).
    """
    n = x.shape[0]
    width = nbr.shape[1]
    s2 = support * support
    reach = int(math.ceil(support / cell_size - 1e-9))  # cells to search on each side
    for i in prange(n):
        if kind[i] == ESCAPED:
            count[i] = 0
            continue
        ix = min(max(int((x[i] - xmin) / cell_size), 0), ncx - 1)
        iy = min(max(int((y[i] - ymin) / cell_size), 0), ncy - 1)
        wall_i = kind[i] == WALL
        xi = x[i]
        yi = y[i]
        c_n = 0
        jx0 = max(ix - reach, 0)
        jx1 = min(ix + reach, ncx - 1)
        for jy in range(max(iy - reach, 0), min(iy + reach + 1, ncy)):
            row = jy * ncx
            # the cells of a row are one contiguous range of the sorted particles
            for j in range(start[row + jx0], start[row + jx1 + 1]):
                kj = kind[j]
                if kj == ESCAPED:
                    continue
                if j == i or (wall_i and kj != FLUID):
                    continue
                ddx = xi - x[j]
                ddy = yi - y[j]
                if ddx * ddx + ddy * ddy < s2:
                    if c_n < width:
                        nbr[i, c_n] = j
                    c_n += 1
        count[i] = c_n
    mx = 0
    for i in range(n):
        mx = max(mx, count[i])
    return mx


# --- Equation of state (Tait, paper eq. 6) in terms of l = log(rho/rho0) ------------------------
# Columns of the packed particle array the rate kernel reads: one 64-byte row per particle.
PX, PY, PU, PV, PRHO, PP, PM, PIR = range(8)


@njit(**PARALLEL)
def equation_of_state(x, y, u, v, mass, logr, kind, rho0, b_tait, gamma, rho, p, pk):
    """rho = rho0 exp(l);  p = B ((rho/rho0)^gamma - 1) = B expm1(gamma l),  B = c0^2 rho0 / gamma.

    Also fills the fluid rows of the packed array pk[i] = (x, y, u, v, rho, p, m, 1/rho)."""
    for i in prange(logr.shape[0]):
        if kind[i] == FLUID:
            r = rho0 * math.exp(logr[i])
            pr = b_tait * math.expm1(gamma * logr[i])
            rho[i] = r
            p[i] = pr
            pk[i, PX] = x[i]
            pk[i, PY] = y[i]
            pk[i, PU] = u[i]
            pk[i, PV] = v[i]
            pk[i, PRHO] = r
            pk[i, PP] = pr
            pk[i, PM] = mass[i]
            pk[i, PIR] = 1.0 / r
    return rho, p


@njit(**PARALLEL)
def wall_extrapolation(x, y, u, v, mass, kind, nbr, count, rho, p, h, gx, gy, rho0, b_tait, gamma, nx, ny, slip, pk):
    """Adami et al. (2012) wall state for each wall particle w from its fluid neighbours f:

    p_w = [sum_f p_f W_wf + (g - a_w) . sum_f rho_f (x_w - x_f) W_wf] / sum_f W_wf   (a_w = 0)
    rho_w from the inverse Tait equation;  u~ = sum u_f W / sum W and, for a fixed wall,
    u_w = 2 u_wall - u~ = -u~ (no slip), or u_w = u~ - 2 (u~ . n) n with ``slip`` (free slip: the
    fluid's tangential velocity mirrored across the wall, n = (nx, ny) the wall particle's surface
    normal; the normal part is the no-slip one, so that an approach to the wall is resisted alike).
    Wall particles with no fluid neighbour keep p = 0, rho = rho0.  The wall rows of the
    packed array get (x, y, u_w, v_w, rho_w, p_w, m, 1/rho_w): that velocity is what the viscous
    and artificial-viscosity terms of their fluid neighbours use.
    """
    n = x.shape[0]
    for i in prange(n):
        if kind[i] != WALL:
            continue
        sw = 0.0
        sp = 0.0
        su = 0.0
        sv = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            ddx = x[i] - x[j]
            ddy = y[i] - y[j]
            w = wendland_w(math.sqrt(ddx * ddx + ddy * ddy), h)
            sw += w
            sp += (p[j] + rho[j] * (gx * ddx + gy * ddy)) * w
            su += u[j] * w
            sv += v[j] * w
        pw = 0.0
        rw = rho0
        uw = 0.0
        vw = 0.0
        if sw > 1e-12:
            pw = sp / sw
            if pw < -0.9 * b_tait:
                pw = -0.9 * b_tait
            rw = rho0 * math.exp(math.log1p(pw / b_tait) / gamma)
            uw = -su / sw
            vw = -sv / sw
            if slip:
                un = -(uw * nx[i] + vw * ny[i])  # u~ . n
                uw = -uw - 2.0 * un * nx[i]
                vw = -vw - 2.0 * un * ny[i]
        p[i] = pw
        rho[i] = rw
        pk[i, PX] = x[i]
        pk[i, PY] = y[i]
        pk[i, PU] = uw
        pk[i, PV] = vw
        pk[i, PRHO] = rw
        pk[i, PP] = pw
        pk[i, PM] = mass[i]
        pk[i, PIR] = 1.0 / rw
    return p, rho


# The rate loop is a sum over neighbours: letting LLVM reassociate it (and contract a*b + c
# into FMAs) lets it vectorise the loop with gathers (jit.PARALLEL_SUMS).
@njit(**PARALLEL_SUMS)
def fluid_rates(pk, kind, nbr, count, h, c0, rho0, delta, nu, alpha, gx, gy, fill_lo, tic, ax, ay, dlogr):
    """Right-hand sides for fluid particles (paper eqs. 3-4), gathered over neighbours.

    d l_i/dt  = sum_j V_j u_ij . grad_i W_ij                           (continuity, l = log rho/rho0)
              + (delta h c0 / rho_i) sum_j V_j psi_ij . grad_i W_ij     (delta-SPH, fluid pairs only)
      psi_ij  = 2 (rho_j - rho_i - drho^H_ij) (x_j - x_i) / r^2, drho^H_ij = rho0 g.(x_j - x_i)/c0^2
                (Molteni & Colagrossi 2009; hydrostatic part removed as Fourtakas et al. 2019)
    du_i/dt   = - sum_j m_j (p_i + p_j)/(rho_i rho_j) grad_i W_ij
              + sum_j 4 nu m_j (x_ij . grad_i W_ij) u_ij / ((rho_i + rho_j)(r^2 + 0.01 h^2))
                (laminar viscosity, Lo & Shao 2002; Morris et al. 1997)
              - sum_j m_j Pi_ij grad_i W_ij  (Monaghan artificial viscosity, only if alpha > 0,
                Pi_ij = -alpha c0 h u_ij.x_ij / ((r^2 + 0.01 h^2) (rho_i + rho_j)/2) if u_ij.x_ij < 0)
              + g
    Walls: the continuity term uses the wall's own (zero) velocity, the viscous term the
    extrapolated no-slip velocity, the pressure term the extrapolated p_w, rho_w (all read
    from the packed array ``pk``, see equation_of_state and wall_extrapolation).  The loop
    body has no branch on the neighbour's kind (it is a 0/1 factor), so that it vectorises.

    Wall contact (``fill_lo`` > 0): for a fixed wall the continuity term of the wall
    neighbours is exactly d/dt of the wall part of the kernel sum, Gamma_w = sum_w V_w W_iw.
    A free-surface particle (kernel sum Gamma ~ 0.5) that approaches a wall would thus be
    compressed by the growth of Gamma_w although the wall only fills the empty part of its
    support: in a 1D water hammer starting with a gap this left the first layer at +35% above
    rho0 c0 v (and the wall force of the paper scene at alpha = 0 at +54% above rho0 c0 v0 h0).
    The wall term is therefore multiplied by chi = clip((Gamma - fill_lo)/(1 - fill_lo), 0, 1),
    Gamma = sum over all neighbours and i itself of V_j W_ij: 1 (the ordinary term) in a full
    kernel (Gamma = 1.01 on a lattice), 0 while the kernel is still filling.  Measured: the 1D
    gap hammer's plateau goes from 5381 to 4120 Pa (rho0 c0 v = 4000, Tait +2%), the column
    touching the wall is unchanged (3880 Pa), the alpha = 0 wall force from 369 to 232 kN/m
    (rho0 c0 v0 h0 = 240 kN/m, the VOF solver 241).  An in-house correction, not from the
    literature; compare Ferrand et al. 2013's kernel-completeness (gamma) treatment of walls.

    Tensile-instability control (``tic[i]`` = 1, set by the trapped-air model for the particles
    inside the liquid and away from any pocket, sph/air.py; all 0 without it): while p_i < 0 the
    pressure term takes (p_j - p_i) in place of (p_i + p_j) (Sun et al. 2018, the delta+-SPH).
    """
    n = pk.shape[0]
    eta2 = 0.01 * h * h
    dhc = delta * h * c0
    hyd = rho0 / (c0 * c0)
    hgx = hyd * gx
    hgy = hyd * gy
    inv_h = 1.0 / h
    cw = 7.0 / (4.0 * math.pi * h * h)  # W(0)
    cf = -5.0 * cw / (h * h)
    four_nu = 4.0 * nu
    two_ach = 2.0 * alpha * c0 * h
    for i in prange(n):
        if kind[i] != FLUID:
            ax[i] = 0.0
            ay[i] = 0.0
            dlogr[i] = 0.0
            continue
        xi = pk[i, PX]
        yi = pk[i, PY]
        ui = pk[i, PU]
        vi = pk[i, PV]
        rhoi = pk[i, PRHO]
        pi_ = pk[i, PP]
        if tic[i] == 1 and pi_ < 0.0:
            pi_ = -pi_  # tensile-instability control: (p_j - p_i) in place of (p_i + p_j)
        iri = pk[i, PIR]
        acc_x = 0.0
        acc_y = 0.0
        div = 0.0
        div_w = 0.0
        diff = 0.0
        gam = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            ddx = xi - pk[j, PX]
            ddy = yi - pk[j, PY]
            r2 = ddx * ddx + ddy * ddy
            # Wendland C2 (W and F = W'/r), as wendland_wf
            t = max(1.0 - 0.5 * math.sqrt(r2) * inv_h, 0.0)
            t3 = t * t * t
            w = cw * t3 * t * (5.0 - 4.0 * t)
            f = cf * t3
            rhoj = pk[j, PRHO]
            mj = pk[j, PM]
            vf = mj * pk[j, PIR] * f  # V_j F
            isf = 1.0 if kind[j] == FLUID else 0.0
            dux = ui - pk[j, PU]
            duy = vi - pk[j, PV]
            uv = dux * ddx + duy * ddy
            d = 1.0 / ((rhoi + rhoj) * (r2 + eta2))
            cp = -(pi_ + pk[j, PP]) * iri * pk[j, PIR] * f + two_ach * min(uv, 0.0) * d * f
            cv = four_nu * f * r2 * d
            acc_x += mj * (cp * ddx + cv * dux)
            acc_y += mj * (cp * ddy + cv * duy)
            gam += mj * pk[j, PIR] * w
            div += isf * vf * uv
            diff += isf * vf * (rhoj - rhoi + hgx * ddx + hgy * ddy)
            div_w += (1.0 - isf) * vf * (ui * ddx + vi * ddy)
        # Wall contact: while the kernel of i is not yet full (a free surface meeting a wall),
        # the wall particles entering it fill void rather than compress liquid.
        if fill_lo > 0.0:
            gam += pk[i, PM] * iri * cw
            chi = (gam - fill_lo) / (1.0 - fill_lo)
            chi = min(1.0, max(0.0, chi))
            div_w *= chi
        ax[i] = acc_x + gx
        ay[i] = acc_y + gy
        dlogr[i] = div + div_w - 2.0 * dhc * diff * iri
    return ax, ay, dlogr


# --- Time integration: second-order predictor-corrector (midpoint) ---------------------------
@njit(**PARALLEL)
def predict(kind, dt, x0, y0, u0, v0, l0, ax, ay, dl, x, y, u, v, logr):
    """Half step with the rates at t^n:  q^{n+1/2} = q^n + dt/2 dq/dt(t^n)."""
    half = 0.5 * dt
    for i in prange(x.shape[0]):
        if kind[i] != FLUID:
            continue
        x[i] = x0[i] + half * u0[i]
        y[i] = y0[i] + half * v0[i]
        u[i] = u0[i] + half * ax[i]
        v[i] = v0[i] + half * ay[i]
        logr[i] = l0[i] + half * dl[i]


@njit(**PARALLEL)
def correct(kind, dt, x0, y0, u0, v0, l0, ax, ay, dl, x, y, u, v, logr, xmin, ymin, xmax, ymax):
    """Full step with the midpoint rates:  u^{n+1} = u^n + dt a^{n+1/2},
    x^{n+1} = x^n + dt (u^n + u^{n+1})/2,  l^{n+1} = l^n + dt dl^{n+1/2}.
    Fluid particles that leave the domain box become ESCAPED (frozen).  Returns the
    number of non-finite values found (the caller stops the run if it is not zero)."""
    bad = 0
    for i in prange(x.shape[0]):
        if kind[i] != FLUID:
            continue
        un = u0[i] + dt * ax[i]
        vn = v0[i] + dt * ay[i]
        xn = x0[i] + 0.5 * dt * (u0[i] + un)
        yn = y0[i] + 0.5 * dt * (v0[i] + vn)
        ln = l0[i] + dt * dl[i]
        u[i] = un
        v[i] = vn
        x[i] = xn
        y[i] = yn
        logr[i] = ln
        if not (math.isfinite(xn) and math.isfinite(yn) and math.isfinite(un) and math.isfinite(vn)
                and math.isfinite(ln)):
            bad += 1
        elif xn < xmin or xn > xmax or yn < ymin or yn > ymax:
            kind[i] = ESCAPED
            u[i] = 0.0
            v[i] = 0.0
    return bad


@njit(**PARALLEL)
def step_limits(kind, u, v, ax, ay, logr, dlogr, threads=1):
    """(max |u|, max |a|, max |rho/rho0 - 1|, max |d log(rho)/dt|) over fluid particles.
    Parallel in chunks; the maxima are exact in any order.  |rho/rho0 - 1| = |expm1(log rho)|
    is monotone in log rho on each side of 0, so expm1 is taken of the extremes only.
    ``threads``: the number of chunks to aim at (see :func:`counting_sort`)."""
    n = u.shape[0]
    nch = max(1, min(threads, n // 4096))
    size = (n + nch - 1) // nch
    part = np.zeros((nch, 5))
    for k in prange(nch):
        vmax2 = 0.0
        amax2 = 0.0
        lmax = 0.0
        lmin = 0.0
        dmax = 0.0
        for i in range(k * size, min((k + 1) * size, n)):
            if kind[i] != FLUID:
                continue
            vmax2 = max(vmax2, u[i] * u[i] + v[i] * v[i])
            amax2 = max(amax2, ax[i] * ax[i] + ay[i] * ay[i])
            lmax = max(lmax, logr[i])
            lmin = min(lmin, logr[i])
            dmax = max(dmax, abs(dlogr[i]))
        part[k, 0] = vmax2
        part[k, 1] = amax2
        part[k, 2] = lmax
        part[k, 3] = lmin
        part[k, 4] = dmax
    vmax2 = part[:, 0].max()
    amax2 = part[:, 1].max()
    emax = max(math.expm1(part[:, 2].max()), -math.expm1(part[:, 3].min()))
    dmax = part[:, 4].max()
    return math.sqrt(vmax2), math.sqrt(amax2), emax, dmax


# --- Wall probes ------------------------------------------------------------------------------
@njit(**PARALLEL)
def probe_pressure(px, py, x, y, kind, mass, logr, start, xmin, ymin, cell_size, ncx, ncy,
                   h, gx, gy, rho0, b_tait, gamma, dry_fraction, pcell, out):
    """Pressure at wall-surface points from the fluid particles around them.

    p(x_p) = sum_f V_f W_pf [p_f + rho_f g.(x_p - x_f)] / sum_f V_f W_pf   (Shepard-normalised,
    with the hydrostatic/acceleration extrapolation of Adami et al. 2012 for a fixed wall).
    A point whose kernel-weighted liquid volume sum_f V_f W_pf is below ``dry_fraction``
    times its value for a wetted flat wall (1/2) is dry: it reads the void's pressure, that of a
    trapped pocket with a node cell (``pcell`` per neighbour-grid cell: the pocket's gauge
    pressure, 0 elsewhere; sph/air.py) within a support of it (the largest in magnitude), else 0.
    """
    support = 2.0 * h
    s2 = support * support
    reach = int(math.ceil(support / cell_size - 1e-9))
    for k in prange(px.shape[0]):
        ix = int((px[k] - xmin) / cell_size)
        iy = int((py[k] - ymin) / cell_size)
        sw = 0.0
        sp = 0.0
        for jy in range(max(iy - reach, 0), min(iy + reach + 1, ncy)):
            for jx in range(max(ix - reach, 0), min(ix + reach + 1, ncx)):
                c = jy * ncx + jx
                for j in range(start[c], start[c + 1]):
                    if kind[j] != FLUID:
                        continue
                    ddx = px[k] - x[j]
                    ddy = py[k] - y[j]
                    r2 = ddx * ddx + ddy * ddy
                    if r2 >= s2:
                        continue
                    rhoj = rho0 * math.exp(logr[j])
                    pj = b_tait * math.expm1(gamma * logr[j])
                    w = wendland_w(math.sqrt(r2), h) * mass[j] / rhoj
                    sw += w
                    sp += w * (pj + rhoj * (gx * ddx + gy * ddy))
        if sw > 0.5 * dry_fraction:
            out[k] = sp / sw
        else:
            pv = 0.0
            for jy in range(max(iy - reach, 0), min(iy + reach + 1, ncy)):
                for jx in range(max(ix - reach, 0), min(ix + reach + 1, ncx)):
                    q = pcell[jy * ncx + jx]
                    if abs(q) > abs(pv):
                        pv = q
            out[k] = pv
    return out
