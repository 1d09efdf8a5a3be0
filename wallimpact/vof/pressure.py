"""The semi-implicit acoustic pressure of the VOF solver (``vof.pressure: implicit``).

The explicit step (kernels.momentum with the pressure of t^n, then the mass transport, then
the equation of state) is the symplectic Euler scheme of the acoustic system

    du/dt = -grad p / rho0,        dp/dt = -rho0 c0^2 div u,

stable for c0 dt / dx <= 0.6: at c0 = 1400 m/s and dx = 0.01 m that is ~280,000 steps per
simulated second, nearly all of them resolving sound waves.  The semi-implicit step is the
theta-scheme of the same system (``vof.theta`` = w: 1/2 Crank-Nicolson, 1 backward Euler):
kernels.momentum runs with the explicit part (1 - w) p^n of the pressure (u**), and the new
pressure P = p^{n+1} of every cell of the *pressure system* solves the linearised continuity
equation

    u^{n+1} = u** - w dt / rho0 grad P,
    (P - p_ref) / (c0^2 dt) = -rho0 div(w u^{n+1} + (1 - w) u^n),

p_ref = c0^2 (M / V - rho0) from the cell's mass at t^n (its pressure, for a full cell).  With
ub* = w u** + (1 - w) u^n, multiplied by the cell's open area and divided by w^2 dt / dx, this
is the Helmholtz problem

    [V (dx / (w c0 dt))^2] P_c + sum_f a_f (P_c - P_nb) / l_f
        = [V (dx / (w c0 dt))^2] p_ref - (rho0 dx / (w^2 dt)) sum_f s_f a_f ub*_f

(V: the cell's capacity in units of dx^2, a_f the face's open fraction, l_f = 1 between two
cells of the system and the ghost-fluid distance of kernels._grad_p, in dx, to a partly void
cell outside it, where P = 0; s_f = +1 on the high faces, -1 on the low ones).  Faces with no
open area are walls (no term); faces on the domain edges keep their outflow velocity
(right-hand side only).  The matrix is symmetric positive definite; :func:`pcg` solves it
(conjugate gradients, Jacobi preconditioner, warm start from the last step's pressure;
block-wise reductions in a fixed order, so the result does not depend on the number of
threads).  The mass is then transported with the continuity equation's velocity
w u^{n+1} + (1 - w) u^n (the solver does that), so the equation of state after the transport
gives back P to the linearisation error: the liquid mass stays conserved to round-off, and
the stored pressure is c0^2 (rho - rho0) of the transported mass; P only decides the
velocities.

Impact on a wall.  The pressure system holds the full cells *and the cells that the step
will fill*: a partly void cell whose mass, plus the first-order upwind inflow of ub*, exceeds
rho0 V (its p_ref is negative: the void it still has).  Without them a cell meeting the wall
fills at p = 0 during the step and is over-filled by up to |u| dt / dx, which the equation of
state turns into c0^2 rho0 |u| dt / dx (measured with backward Euler: 171 MPa at
c0 dt / dx = 4, v0 = 4 m/s, against rho0 c0 v0 = 5.6 MPa; 8 MPa with them).  The active set is
iterated (at most ``MAX_ROUNDS`` solves): a filling cell whose solved P is not positive does
not fill and leaves the system; a partly void cell outside it that the corrected velocities
would fill joins it.

Accuracy (docs/solvers/vof.md, "Explicit or semi-implicit pressure"): backward Euler damps sound waves,
and in this scene that changes the quasi-static load (its cavitating bulk rectifies the
acoustic ringing): -37% on the mean wall force of 10-50 ms already at c0 dt / dx = 1.
Crank-Nicolson keeps it within 6-14% up to c0 dt / dx = 2, but is not robust beyond (+60% at
4, blow-up at 8).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..jit import PARALLEL, SERIAL

WIDTH = 5  # matrix entries per row: the cell, then its x-low, x-high, y-low, y-high neighbours
BLOCK = 2048  # length of the blocks of the PCG dot products (fixed: thread-count independent sums)
MAX_ROUNDS = 6  # solves per step at most (filling cells that turn out not to fill leave the system)


FREE, OUT, IN = 0, 1, 2  # a partly void cell's state in the active-set iteration of a step


@njit(**SERIAL)
def _fills(M, vol_c, i, j, ql, qh, qb, qt, k, rho0_area):
    """True when cell (i, j) holds at least rho0 V after dt with the face volume fluxes
    (velocity times open fraction) ql, qh (x-low, x-high), qb, qt (y-low, y-high) and
    k = dt / dx: first-order upwind, each donor's mass per unit of open area times the area
    its face sweeps."""
    nx, ny = M.shape
    m = M[i, j]
    own = M[i, j] / vol_c[i, j]
    w = ql * k
    if w > 0.0:
        if i > 0 and vol_c[i - 1, j] > 0.0:
            m += w * M[i - 1, j] / vol_c[i - 1, j]
    else:
        m += w * own
    w = qh * k
    if w < 0.0:
        if i < nx - 1 and vol_c[i + 1, j] > 0.0:
            m -= w * M[i + 1, j] / vol_c[i + 1, j]
    else:
        m -= w * own
    w = qb * k
    if w > 0.0:
        if j > 0 and vol_c[i, j - 1] > 0.0:
            m += w * M[i, j - 1] / vol_c[i, j - 1]
    else:
        m += w * own
    w = qt * k
    if w < 0.0:
        if j < ny - 1 and vol_c[i, j + 1] > 0.0:
            m -= w * M[i, j + 1] / vol_c[i, j + 1]
    else:
        m -= w * own
    return m >= rho0_area * vol_c[i, j]


@njit(**PARALLEL)
def select_cells(F, M, vol_c, au, av, un, vn, dt, dx, rho0, full, rows, state, idx, counts):
    """Number the cells of the pressure system in the liquid region ``rows``, row after row:
    the full cells, and the partly void ones that the step fills (:func:`_fills` with the
    velocities (un, vn)), except where ``state`` (int8 [nx, ny]) says OUT, and those it says IN.
    ``idx`` [nx, ny] (int64) receives each one's unknown index and -1 for the other cells of the
    region (``counts`` [nx + 1], int64, work space).  Returns the number of unknowns."""
    nx, ny = F.shape
    area = dx * dx
    for i in prange(nx):
        for j in range(rows[i, 0], rows[i, 1]):
            idx[i, j] = -1
            if vol_c[i, j] <= 0.0:
                continue
            if F[i, j] >= full:
                idx[i, j] = 0
                continue
            st = state[i, j]
            if st == OUT:
                continue
            if st == IN or _fills(M, vol_c, i, j, un[i, j] * au[i, j], un[i + 1, j] * au[i + 1, j],
                                  vn[i, j] * av[i, j], vn[i, j + 1] * av[i, j + 1], dt / dx, rho0 * area):
                idx[i, j] = 0
    for i in prange(nx):
        n = 0
        for j in range(rows[i, 0], rows[i, 1]):
            if idx[i, j] >= 0:
                n += 1
        counts[i + 1] = n
    counts[0] = 0
    for i in range(nx):
        counts[i + 1] += counts[i]
    for i in prange(nx):
        k = counts[i]
        for j in range(rows[i, 0], rows[i, 1]):
            if idx[i, j] >= 0:
                idx[i, j] = k
                k += 1
    return counts[nx]


@njit(**SERIAL)
def _surface_distance(fb, theta_min):
    """Ghost-fluid distance (in dx) from the centre of a cell of the system (counted as full)
    to the free surface toward a partly void neighbour of volume fraction fb (kernels._grad_p
    with F = 1 on the system's side)."""
    return max(0.5 + fb, theta_min)


@njit(**SERIAL)
def _couple(a, kn, fn, theta_min, indices, data, slot):
    """One open face of a system cell: to a system neighbour kn, the entry -a in ``slot`` and a
    on the diagonal; to a partly void cell, P = 0 at the ghost-fluid distance: a / theta on the
    diagonal.  Returns the diagonal contribution."""
    if kn >= 0:
        indices[slot] = kn
        data[slot] = -a
        return a
    return a / _surface_distance(fn, theta_min)


@njit(**PARALLEL)
def assemble(F, M, vol_c, au, av, un, vn, idx, rows, dt, dx, rho0, c0, theta, theta_min, p_warm,
             indices, data, rhs, diag, x0):
    """The Helmholtz matrix (WIDTH entries per row: the cell first, then its x-low, x-high,
    y-low and y-high neighbours; an absent one is the cell itself with 0), its diagonal, the
    right-hand side (module docstring) and the warm start ``x0`` (``p_warm`` [nx, ny] of each
    cell).  Parallel over the rows i."""
    nx, ny = F.shape
    area = dx * dx
    kd = (dx / (c0 * theta * dt)) ** 2
    k_rhs = rho0 * dx / (theta * theta * dt)
    c2 = c0 * c0
    for i in prange(nx):
        for j in range(rows[i, 0], rows[i, 1]):
            k = idx[i, j]
            if k < 0:
                continue
            base = WIDTH * k
            for e in range(WIDTH):
                indices[base + e] = k
                data[base + e] = 0.0
            d0 = vol_c[i, j] * kd
            d = d0
            div = 0.0
            # x-low, x-high, y-low, y-high faces (a closed face is a wall: no term)
            a = au[i, j]
            if a > 0.0:
                div -= a * un[i, j]
                if i > 0:
                    d += _couple(a, idx[i - 1, j], F[i - 1, j], theta_min, indices, data, base + 1)
            a = au[i + 1, j]
            if a > 0.0:
                div += a * un[i + 1, j]
                if i < nx - 1:
                    d += _couple(a, idx[i + 1, j], F[i + 1, j], theta_min, indices, data, base + 2)
            a = av[i, j]
            if a > 0.0:
                div -= a * vn[i, j]
                if j > 0:
                    d += _couple(a, idx[i, j - 1], F[i, j - 1], theta_min, indices, data, base + 3)
            a = av[i, j + 1]
            if a > 0.0:
                div += a * vn[i, j + 1]
                if j < ny - 1:
                    d += _couple(a, idx[i, j + 1], F[i, j + 1], theta_min, indices, data, base + 4)
            data[base] = d
            diag[k] = d
            p_ref = c2 * (M[i, j] / (vol_c[i, j] * area) - rho0)
            rhs[k] = d0 * p_ref - k_rhs * div
            x0[k] = p_warm[i, j]


@njit(**PARALLEL)
def pcg(indices, data, diag, b, x, rtol, maxiter):
    """Jacobi-preconditioned conjugate gradients for the WIDTH-per-row matrix, from the start
    ``x`` (overwritten with the solution) until |r| <= rtol |b|.  Returns the number of
    iterations, or -1 when maxiter is reached first.  Three parallel loops per iteration, over
    blocks of BLOCK rows (matrix-vector product with p.q; x, r, z with r.r and r.z; p); the
    dot products are summed per block and then over the blocks in order, so the result does
    not depend on the number of threads."""
    n = b.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    r = np.empty(n)
    z = np.empty(n)
    p = np.empty(n)
    q = np.empty(n)
    s1 = np.empty(nb)
    s2 = np.empty(nb)
    s3 = np.empty(nb)
    for c in prange(nb):
        bb = 0.0
        rz = 0.0
        rr = 0.0
        for k in range(c * BLOCK, min((c + 1) * BLOCK, n)):
            rk = b[k] - _row(indices, data, x, k)
            zk = rk / diag[k]
            r[k] = rk
            z[k] = zk
            p[k] = zk
            bb += b[k] * b[k]
            rz += rk * zk
            rr += rk * rk
        s1[c] = bb
        s2[c] = rz
        s3[c] = rr
    tol = rtol * math.sqrt(_ordered_sum(s1))
    rz = _ordered_sum(s2)
    if math.sqrt(_ordered_sum(s3)) <= tol:
        return 0
    for it in range(1, maxiter + 1):
        for c in prange(nb):
            pq = 0.0
            for k in range(c * BLOCK, min((c + 1) * BLOCK, n)):
                qk = _row(indices, data, p, k)
                q[k] = qk
                pq += p[k] * qk
            s1[c] = pq
        pq = _ordered_sum(s1)
        if not pq > 0.0:
            return -1
        alpha = rz / pq
        for c in prange(nb):
            rr = 0.0
            rzn = 0.0
            for k in range(c * BLOCK, min((c + 1) * BLOCK, n)):
                x[k] += alpha * p[k]
                rk = r[k] - alpha * q[k]
                zk = rk / diag[k]
                r[k] = rk
                z[k] = zk
                rr += rk * rk
                rzn += rk * zk
            s2[c] = rr
            s3[c] = rzn
        if math.sqrt(_ordered_sum(s2)) <= tol:
            return it
        rzn = _ordered_sum(s3)
        beta = rzn / rz
        rz = rzn
        for c in prange(nb):
            for k in range(c * BLOCK, min((c + 1) * BLOCK, n)):
                p[k] = z[k] + beta * p[k]
    return -1


@njit(**SERIAL)
def _row(indices, data, v, k):
    """Row k of the matrix times v."""
    b = WIDTH * k
    return (data[b] * v[indices[b]] + data[b + 1] * v[indices[b + 1]] + data[b + 2] * v[indices[b + 2]]
            + data[b + 3] * v[indices[b + 3]] + data[b + 4] * v[indices[b + 4]])


@njit(**SERIAL)
def _ordered_sum(a):
    s = 0.0
    for c in range(a.shape[0]):
        s += a[c]
    return s


@njit(**PARALLEL)
def scatter(x, idx, rows, pg):
    """``pg`` [nx, ny] = the solution of each system cell of the liquid region (0 for the other
    cells of it)."""
    for i in prange(idx.shape[0]):
        for j in range(rows[i, 0], rows[i, 1]):
            k = idx[i, j]
            pg[i, j] = x[k] if k >= 0 else 0.0


@njit(**PARALLEL)
def update_state(F, M, vol_c, au, av, un, vn, idx, pg, dt, dx, rho0, theta, full, theta_min, rows, state):
    """One round of the active set: a filling cell of the system (F < full) whose pressure is
    not positive does not fill (state OUT, for the rest of the step); a partly void cell
    outside the system that the corrected velocities u* - dt / rho0 grad P would fill
    (:func:`_fills`) joins it (state IN).  Returns the number of changes."""
    nx, ny = F.shape
    s = theta * theta * dt / rho0
    area = dx * dx
    cnt = np.zeros(nx, dtype=np.int64)
    for i in prange(nx):
        c = 0
        for j in range(rows[i, 0], rows[i, 1]):
            if vol_c[i, j] <= 0.0 or F[i, j] >= full:
                continue
            k = idx[i, j]
            if k >= 0:
                if pg[i, j] <= 0.0 and state[i, j] != OUT:
                    state[i, j] = OUT
                    c += 1
                continue
            if state[i, j] != FREE:
                continue
            fi = F[i, j]
            ql = 0.0
            qh = 0.0
            qb = 0.0
            qt = 0.0
            if au[i, j] > 0.0:
                ql = au[i, j] * un[i, j]
                if i > 0:
                    ql -= au[i, j] * s * _grad(pg[i - 1, j], 0.0, idx[i - 1, j], -1, F[i - 1, j], fi, dx, theta_min)
            if au[i + 1, j] > 0.0:
                qh = au[i + 1, j] * un[i + 1, j]
                if i < nx - 1:
                    qh -= au[i + 1, j] * s * _grad(0.0, pg[i + 1, j], -1, idx[i + 1, j], fi, F[i + 1, j], dx,
                                                   theta_min)
            if av[i, j] > 0.0:
                qb = av[i, j] * vn[i, j]
                if j > 0:
                    qb -= av[i, j] * s * _grad(pg[i, j - 1], 0.0, idx[i, j - 1], -1, F[i, j - 1], fi, dx, theta_min)
            if av[i, j + 1] > 0.0:
                qt = av[i, j + 1] * vn[i, j + 1]
                if j < ny - 1:
                    qt -= av[i, j + 1] * s * _grad(0.0, pg[i, j + 1], -1, idx[i, j + 1], fi, F[i, j + 1], dx,
                                                   theta_min)
            if _fills(M, vol_c, i, j, ql, qh, qb, qt, dt / dx, rho0 * area):
                state[i, j] = IN
                c += 1
        cnt[i] = c
    return cnt.sum()


@njit(**SERIAL)
def _grad(pa, pb, ka, kb, fa, fb, dx, theta_min):
    """dP/dn between cells a (low side) and b (high side) of the pressure system: the plain
    difference between two system cells, the ghost-fluid free surface (P = 0) between a system
    cell and a partly void one, 0 between two cells outside it."""
    if ka >= 0 and kb >= 0:
        return (pb - pa) / dx
    if ka >= 0:
        return (0.0 - pa) / (_surface_distance(fb, theta_min) * dx)
    if kb >= 0:
        return (pb - 0.0) / (_surface_distance(fa, theta_min) * dx)
    return 0.0


@njit(**PARALLEL)
def correct(un, vn, code_u, code_v, F, au, av, idx, pg, dt, dx, rho0, theta, theta_min, rows):
    """u^{n+1} = u* - dt / rho0 grad P on every open interior face next to a cell of the
    pressure system (those faces become liquid faces, code 2); then the domain-edge faces take
    their inner neighbour's outflow, as in kernels.momentum."""
    nx, ny = F.shape
    s = theta * dt / rho0
    for i in prange(1, nx):
        # The u faces between cells i - 1 and i next to a system cell: in both cells' rows.
        j0 = max(rows[i - 1, 0], rows[i, 0])
        j1 = min(rows[i - 1, 1], rows[i, 1])
        for j in range(j0, j1):
            ka = idx[i - 1, j]
            kb = idx[i, j]
            if au[i, j] > 0.0 and (ka >= 0 or kb >= 0):
                un[i, j] -= s * _grad(pg[i - 1, j], pg[i, j], ka, kb, F[i - 1, j], F[i, j], dx, theta_min)
                code_u[i, j] = 2
    for i in prange(nx):
        for j in range(max(rows[i, 0], 1), min(rows[i, 1] + 1, ny)):
            ka = idx[i, j - 1] if j - 1 >= rows[i, 0] else -1
            kb = idx[i, j] if j < rows[i, 1] else -1
            if av[i, j] > 0.0 and (ka >= 0 or kb >= 0):
                vn[i, j] -= s * _grad(pg[i, j - 1], pg[i, j], ka, kb, F[i, j - 1], F[i, j], dx, theta_min)
                code_v[i, j] = 2
    for j in range(max(rows[0, 0], 0), rows[0, 1]):
        if code_u[0, j] > 0:
            un[0, j] = min(un[1, j], 0.0) if nx > 1 else 0.0
    for j in range(rows[nx - 1, 0], rows[nx - 1, 1]):
        if code_u[nx, j] > 0:
            un[nx, j] = max(un[nx - 1, j], 0.0) if nx > 1 else 0.0
    for i in range(nx):
        if rows[i, 1] > rows[i, 0]:
            if rows[i, 0] == 0 and code_v[i, 0] > 0:
                vn[i, 0] = min(vn[i, 1], 0.0) if ny > 1 else 0.0
            if rows[i, 1] == ny and code_v[i, ny] > 0:
                vn[i, ny] = max(vn[i, ny - 1], 0.0) if ny > 1 else 0.0


@njit(**PARALLEL)
def clear(a, rows):
    for i in prange(a.shape[0]):
        for j in range(rows[i, 0], rows[i, 1]):
            a[i, j] = 0


class ImplicitPressure:
    """Work arrays and the solve of the semi-implicit step, for one grid."""

    def __init__(self, shape, rtol: float = 1e-6, maxiter: int = 5000):
        nx, ny = shape
        self.idx = np.full(shape, -1, dtype=np.int64)
        self.counts = np.zeros(nx + 1, dtype=np.int64)
        self.state = np.zeros(shape, dtype=np.int8)
        self.pg = np.zeros(shape)  # the solved pressure of the step (of its last round)
        self.rtol = rtol
        self.maxiter = maxiter
        self.iterations = 0  # CG iterations summed over the solves
        self.solves = 0
        self.unknowns = 0  # summed over the solves

    def solve(self, F, M, vol_c, au, av, un, vn, ub, vb, code_u, code_v, rows, dt, dx, rho0, c0, theta, full,
              theta_min):
        """Find P and correct (un, vn) in place (see the module docstring).  Raises RuntimeError
        when CG does not converge."""
        clear(self.state, rows)
        for _ in range(MAX_ROUNDS):
            n = select_cells(F, M, vol_c, au, av, ub, vb, dt, dx, rho0, full, rows, self.state, self.idx,
                             self.counts)
            if n == 0:
                clear(self.pg, rows)
                return
            indices = np.empty(WIDTH * n, dtype=np.int64)
            data = np.empty(WIDTH * n)
            rhs = np.empty(n)
            diag = np.empty(n)
            x = np.empty(n)
            # warm start: the last solve's pressure (the last step's, then the last round's)
            assemble(F, M, vol_c, au, av, ub, vb, self.idx, rows, dt, dx, rho0, c0, theta, theta_min, self.pg,
                     indices, data, rhs, diag, x)
            it = pcg(indices, data, diag, rhs, x, self.rtol, self.maxiter)
            if it < 0:
                raise RuntimeError(f"the pressure solve ({n} cells) did not converge in {self.maxiter} "
                                   f"CG iterations")
            self.iterations += it
            self.solves += 1
            self.unknowns += n
            scatter(x, self.idx, rows, self.pg)
            if update_state(F, M, vol_c, au, av, ub, vb, self.idx, self.pg, dt, dx, rho0, theta, full, theta_min, rows,
                            self.state) == 0:
                break
        correct(un, vn, code_u, code_v, F, au, av, self.idx, self.pg, dt, dx, rho0, theta, theta_min, rows)
