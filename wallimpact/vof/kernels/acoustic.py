"""The acoustic substeps of the split-explicit step (``vof.pressure = split``).

Split-explicit (multirate) time integration as in compressible atmospheric models (Klemp &
Wilhelmson 1978; Wicker & Skamarock 2002, the scheme of WRF): the slow terms of the momentum
equation (advection, gravity, viscosity) are evaluated once per advective step and held as a
tendency, while the fast acoustic terms (the pressure gradient, the divergence and the
equation of state) are stepped forward-backward on small substeps, the velocity first from the
pressure, then the density from the new velocity.  The divergence damping of the substeps is
the explicit step's bulk viscosity (:func:`wallimpact.vof.kernels.state.damped_pressure`).

Here the momentum update without the pressure gradient (the slow tendency) and each donor's
weight (its density, or rho0 times the liquid fraction of its PLIC strip) are computed once per
advective step; every substep updates the face velocities from the pressure, moves the mass of
every wet face with those weights (this is the whole mass transport of the split step: no
geometric sweep follows) and applies the equation of state, so that every cell's pressure is that
of the mass it holds.  The velocity extension, the volume fractions and the held flags are
updated at the end of the advective step (VOFSolver._split_step).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ...jit import PARALLEL, SERIAL
from .momentum import _grad_p
from .plic import _normal_mirrored, _normal_open, plic_alpha, strip_area_alpha
from .region import _u_range, _v_range
from .state import SURFACE_MARGIN
from .wall import probe_pressure


@njit(**PARALLEL)
def slow_tendency(w, wn, code, dt, rows, axis, split):
    """Turn the momentum update without pressure gradient, ``wn`` = w + dt R, into the slow
    tendency R (in place) and set the substeps' start velocity (w on faces with a code, 0 on the
    others, as the momentum update gives them); over the faces of the velocity region ``rows``
    (``axis`` 0: u faces, 1: v faces)."""
    n0 = w.shape[0]
    inv = 1.0 / dt
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else n0
        for i in range(split[ck], i_hi):
            j0, j1 = _u_range(rows, i) if axis == 0 else _v_range(rows, i)
            for j in range(j0, j1):
                if code[i, j] == 0:
                    wn[i, j] = 0.0
                    w[i, j] = 0.0
                else:
                    wn[i, j] = (wn[i, j] - w[i, j]) * inv


@njit(**PARALLEL)
def acoustic_faces(u, v, ru, rv, pd, F, code_u, code_v, dt, dx, rho0, full, theta_min, rows, split):
    """One acoustic substep of the face velocities, in place: w += dt (R - grad(pd) / rho0) on
    the wet faces (code > 0) with a pressure gradient, w += dt R on the other wet ones; faces
    without a code stay 0.  ``F`` is the substeps' volume fraction (``Fs`` of
    :func:`acoustic_cells`), and a face has a pressure gradient where the momentum update would
    give it one with these fractions (next to a full cell or between two at least half full;
    the ghost-fluid gradient of :func:`wallimpact.vof.kernels.momentum._grad_p`): a cell that
    fills, or empties, during the step pushes on its faces from that substep on.  The domain
    edges let liquid out, never in (as :func:`wallimpact.vof.kernels.momentum.momentum`).
    Parallel over i: each face writes only itself and reads only pd and F."""
    nx, ny = F.shape
    inv_rho = 1.0 / rho0
    one = np.uint64(1)
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx + 1
        for i in range(split[ck], i_hi):
            if i == 0 or i == nx:
                continue  # edge faces below, from the inner ones
            j0, j1 = _u_range(rows, i)
            iu = np.uint64(i)
            for j in range(j0, j1):
                ju = np.uint64(j)
                if code_u[iu, ju] == 0:
                    continue
                x = u[iu, ju] + dt * ru[iu, ju]
                u[iu, ju] = x - dt * inv_rho * _grad_p(pd[iu - one, ju], pd[iu, ju], F[iu - one, ju], F[iu, ju],
                                                              dx, full, theta_min)
    for ie in (0, nx):
        inner = 1 if ie == 0 else nx - 1
        j0, j1 = _u_range(rows, ie)
        for j in range(j0, j1):
            if code_u[ie, j] > 0:
                x = 0.0
                if nx > 1:
                    x = min(u[inner, j], 0.0) if ie == 0 else max(u[inner, j], 0.0)
                u[ie, j] = x
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            j0, j1 = _v_range(rows, i)
            iu = np.uint64(i)
            for j in range(max(j0, 1), min(j1, ny)):
                ju = np.uint64(j)
                if code_v[iu, ju] == 0:
                    continue
                x = v[iu, ju] + dt * rv[iu, ju]
                v[iu, ju] = x - dt * inv_rho * _grad_p(pd[iu, ju - one], pd[iu, ju], F[iu, ju - one], F[iu, ju],
                                                              dx, full, theta_min)
            if j1 > j0 and j0 == 0 and code_v[i, 0] > 0:
                x = min(v[i, 1], 0.0) if ny > 1 else 0.0
                v[i, 0] = x
            if j1 > j0 and j1 == ny + 1 and code_v[i, ny] > 0:
                x = max(v[i, ny - 1], 0.0) if ny > 1 else 0.0
                v[i, ny] = x


@njit(**SERIAL)
def _strip_fraction(mx, my, alpha, f, w, dt, dx, axis, high):
    """The liquid fraction of the strip of a cell of volume fraction f (0 < f < 1), PLIC normal
    (mx, my) and line constant alpha along its face on the ``high`` or low side of ``axis``, of
    the width the face velocity w sweeps in dt (at least 1% of a cell): what the geometric
    transport takes from the cell through that face, per unit of swept volume.  Scalars only
    (see strip_area)."""
    s = min(max(abs(w) * dt / dx, 0.01), 1.0)
    if mx == 0.0 and my == 0.0:
        return min(f * s / s, 1.0)
    return min(strip_area_alpha(mx, my, alpha, f, s, axis, high) / s, 1.0)


@njit(**PARALLEL)
def donor_densities(F, vol, nbr, held, rho, rho0, u, v, dt, dx, wu, wv, rows, split):
    """The liquid mass each cell of ``rows`` gives through each of its faces per unit of swept
    volume during the advective step: its density (``rho``, of the start of the step) for a full
    (held) cell; rho0 times the liquid fraction of its PLIC strip along the face for the others
    (:func:`_strip_fraction`, with the Youngs normal of the geometric transport and the face
    velocities of the start of the step: what that transport would take from it).
    ``wu`` [nx+1, ny, 2]: index 0 for a flow toward +x (the donor is the cell on the face's low
    side), 1 toward -x; ``wv`` likewise in y.  At the back of a moving column the strip at the
    liquid's side is full however little the cell holds: a weight of F there made the column's
    last full cell expand on every step.  Each entry is written by its donor only, so the loop
    has no race; the entries of donors outside ``rows`` are not written (:func:`acoustic_fluxes`
    reads them only from donors that held liquid at the start of the step, which are inside)."""
    nx, ny = F.shape
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            for j in range(rows[i, 0], rows[i, 1]):
                if held[i, j] == 1:
                    r = rho[i, j]
                    wu[i, j, 1] = r
                    wu[i + 1, j, 0] = r
                    wv[i, j, 1] = r
                    wv[i, j + 1, 0] = r
                    continue
                f = F[i, j]
                if f <= 1e-6 or f >= 1.0 - 1e-6:  # empty, a trace, or all but full: no geometry to reconstruct
                    r = rho0 * min(max(f, 0.0), 1.0)
                    wu[i, j, 1] = r
                    wu[i + 1, j, 0] = r
                    wv[i, j, 1] = r
                    wv[i, j + 1, 0] = r
                    continue
                if nbr[i, j]:
                    mx, my = _normal_open(F, i, j)
                else:
                    mx, my = _normal_mirrored(F, vol, i, j)
                al = plic_alpha(abs(mx), abs(my), f)  # the same line for the four strips
                wu[i, j, 1] = rho0 * _strip_fraction(mx, my, al, f, u[i, j], dt, dx, 0, False)
                wu[i + 1, j, 0] = rho0 * _strip_fraction(mx, my, al, f, u[i + 1, j], dt, dx, 0, True)
                wv[i, j, 1] = rho0 * _strip_fraction(mx, my, al, f, v[i, j], dt, dx, 1, False)
                wv[i, j + 1, 0] = rho0 * _strip_fraction(mx, my, al, f, v[i, j + 1], dt, dx, 1, True)


@njit(**SERIAL)
def _weight(wgt, held, fs, rho0):
    """A donor's weight this substep: that of the start of the step (``donor_densities``), or
    rho0 for a cell that was not held then but is full now (``fs`` = 1, from the last substep):
    its strip's fraction no longer says what it gives, and keeping it made such a cell give too
    little, compress, and leave its receivers to cavitate (a foam of cells at F ~ 0.95 after
    the impact with 16 substeps)."""
    return rho0 if held == 0 and fs >= 1.0 else wgt


@njit(**PARALLEL)
def acoustic_fluxes(M, u, v, au, av, F, held, Fs, rho0, code_u, code_v, wu, wv, dx, dt, out, colesc, rows, split):
    """The mass fluxes of one acoustic substep (kg per metre of width and second, per dx), from
    the new face velocities: each cell's outflow through each of its four faces, the volume flux
    out of it (u a, 0 for an inflow or a face without a code) times its weight (:func:`_weight`)
    and its ratio, into ``out`` [nx, ny, 4] (left, right, bottom, top; the left and bottom ones
    <= 0, the others >= 0, as the face's flux).  A wet face's flux is then the sum of its two
    cells' outflows through it, one of which is 0 (:func:`acoustic_cells`); nothing comes in
    through the domain's edges.  A donor's ratio is the share of its outflow it can give,
    min(1, M / (outflow dt dx)), for a cell that was not held at the start of the step (a film
    may hold less than its strip's weight lets out over the whole step), 1 for a held one (its
    outflow is a few thousandths of its content); as the limiter of the geometric sweep
    (:func:`wallimpact.vof.kernels.transport.sweep`), so M stays >= 0.  Returns the mass that left
    through the domain's edges in dt.

    Every cell of ``rows`` (which holds both cells of every wet face) writes its own four
    entries, whatever its flow's direction: no race, and no branch on the signs of the noisy
    velocities of a cavitated bulk (each unpredictable branch of the earlier per-face writes cost
    more than the flux itself).  Entries of cells outside ``rows`` are not written and are read
    only through faces without a code, i.e. not at all.  Reads use unsigned indices (see
    kernels/__init__.py)."""
    nx, ny = F.shape
    one = np.uint64(1)
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            esc = 0.0
            iu = np.uint64(i)
            for j in range(rows[i, 0], rows[i, 1]):
                ju = np.uint64(j)
                h = held[iu, ju]
                fs = Fs[iu, ju]
                # the volume fluxes out of the cell through its four faces (0 if in, or no code)
                wl = min(u[iu, ju] * au[iu, ju], 0.0) if code_u[iu, ju] > 0 else 0.0
                wr = max(u[iu + one, ju] * au[iu + one, ju], 0.0) if code_u[iu + one, ju] > 0 else 0.0
                wb = min(v[iu, ju] * av[iu, ju], 0.0) if code_v[iu, ju] > 0 else 0.0
                wt = max(v[iu, ju + one] * av[iu, ju + one], 0.0) if code_v[iu, ju + one] > 0 else 0.0
                ml = wl * _weight(wu[iu, ju, one], h, fs, rho0)
                mr = wr * _weight(wu[iu + one, ju, 0], h, fs, rho0)
                mb = wb * _weight(wv[iu, ju, one], h, fs, rho0)
                mt = wt * _weight(wv[iu, ju + one, 0], h, fs, rho0)
                r = 1.0
                if h == 0:
                    o = (mr - ml + mt - mb) * dt * dx
                    m = M[iu, ju]
                    if F[iu, ju] <= 0.0:
                        r = 0.0  # held no liquid at the start of the step: it has no weight to give
                    elif o > m:
                        r = max(m, 0.0) / o
                out[iu, ju, 0] = ml * r
                out[iu, ju, 1] = mr * r
                out[iu, ju, 2] = mb * r
                out[iu, ju, 3] = mt * r
                if i == 0:
                    esc -= ml * r
                if i == nx - 1:
                    esc += mr * r
                if j == 0:
                    esc -= mb * r
                if j == ny - 1:
                    esc += mt * r
            colesc[i] = esc * dt * dx
    lost = 0.0
    for i in range(nx):
        if rows[i, 1] > rows[i, 0]:
            lost += colesc[i]
    return lost


@njit(**PARALLEL)
def acoustic_cells(M, u, v, au, av, vol_c, held, code_u, code_v, out, dx, dt, rho0, c0, rho_min, alpha, p, pd, pv,
                   band, Fs, Fs_new, rows, split):
    """One acoustic substep of the cells of the liquid region, in place: their mass from the
    face fluxes of :func:`acoustic_fluxes` (a wet face's flux the sum of its two cells'
    outflows through it, one of them 0), then their pressure by the equation of state, the
    damped pressure of the next substep (pd = p - alpha rho0 c0 dx div u) and the volume fraction
    the next substep's pressure gradient and fluxes see.

    These fluxes are the whole transport of the step: every cell sees all its fluxes on every
    substep, so its pressure is that of the mass it holds and the equation of state at the end
    of the step continues it without a jump.  (Moving some faces by the geometric sweep at the
    end of the step instead left their cells without those fluxes during the substeps: the cell
    ahead of a moving block's front, filled from behind and emptied only at the end, was
    compressed on every step and braked the block.  At c0 = 1400 m/s a thousandth of the mass a
    face moves in a step is a pressure of ~0.4 bar.)

    A cell is full by the rule of :func:`wallimpact.vof.kernels.state.equation_of_state` (its
    pressure above the void's, or, if it has been full since the start of the step, inside the
    liquid and above the tension: a cell that cavitated must fill to rho0 again, as across steps),
    so a cell that fills during the step pushes back from that substep on.  Its substep volume
    fraction is 1 when full, else its mass over rho0 times its capacity (just below 1 at most),
    what the equation of state would give it.  ``Fs`` is that of the last substep and ``Fs_new``
    receives this one's (the caller swaps them): a cell's fullness is read by its neighbours'
    fluxes and pressure gradients, so it is not written in place.  (Without the substep
    fullness a cell that fills within the step stays at p = 0 until its end and is overfilled by
    up to the step's flow Courant number: a checkerboard of over- and under-full cells grew at
    the back of a water-hammer column with 8 substeps.)  Parallel over i: each cell writes only
    itself; a face's flux is one value read by both its cells, so the mass is conserved to
    round-off."""
    nx, ny = held.shape
    c2 = c0 * c0
    tension = c2 * (rho0 - rho_min)
    kd = alpha * rho0 * c0
    area = dx * dx
    k = dt * dx
    one = np.uint64(1)
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            iu = np.uint64(i)
            for j in range(rows[i, 0], rows[i, 1]):
                ju = np.uint64(j)
                vc = vol_c[iu, ju]
                if vc <= 0.0:
                    continue
                fl = 0.0
                if code_u[iu, ju] > 0:
                    fl = out[iu, ju, 0] + (out[iu - one, ju, 1] if i > 0 else 0.0)
                fr = 0.0
                if code_u[iu + one, ju] > 0:
                    fr = out[iu, ju, 1] + (out[iu + one, ju, 0] if i < nx - 1 else 0.0)
                fb = 0.0
                if code_v[iu, ju] > 0:
                    fb = out[iu, ju, 2] + (out[iu, ju - one, 3] if j > 0 else 0.0)
                ft = 0.0
                if code_v[iu, ju + one] > 0:
                    ft = out[iu, ju, 3] + (out[iu, ju + one, 2] if j < ny - 1 else 0.0)
                m = M[iu, ju] - k * (fr - fl + ft - fb)
                if m < 0.0:
                    m = 0.0  # round-off of an emptied donor (~1e-20): the limiter gave what it held
                M[iu, ju] = m
                div = (u[iu + one, ju] * au[iu + one, ju] - u[iu, ju] * au[iu, ju] + v[iu, ju + one] * av[iu, ju + one]
                       - v[iu, ju] * av[iu, ju]) / vc
                r = m / (vc * area)
                q = pv[iu, ju]
                if band[iu, ju] == 1:
                    margin = abs(q) + (min(tension, SURFACE_MARGIN * rho0 * c2) if q > 0.0 else 0.0)
                    full = r >= rho0 + (q - margin) / c2
                else:
                    full = r >= rho0
                if (not full and Fs[iu, ju] >= 1.0 and held[iu, ju] == 1 and r >= rho_min and rho_min < rho0
                        and _interior_fs(Fs, au, av, i, j)):
                    full = True  # full inside the liquid, in tension: only while it has not cavitated
                # selects, not branches: whether a cell of a cavitated bulk is full is unpredictable
                pc = c2 * (r - rho0)
                p[iu, ju] = pc if full else q
                pd[iu, ju] = pc - kd * div if full else q
                Fs_new[iu, ju] = 1.0 if full else min(max(r / rho0, 0.0), 1.0 - 1e-8)


@njit(**SERIAL)
def _interior_fs(Fs, au, av, i, j):
    """True when every open face of cell (i, j) leads to a cell full at the last substep (Fs = 1):
    kernels.state._interior with the substeps' fullness, so that cavitation spreads from cell to
    cell on the substeps, as across explicit steps."""
    nx, ny = Fs.shape
    if au[i, j] > 0.0 and (i == 0 or Fs[i - 1, j] < 1.0):
        return False
    if au[i + 1, j] > 0.0 and (i == nx - 1 or Fs[i + 1, j] < 1.0):
        return False
    if av[i, j] > 0.0 and (j == 0 or Fs[i, j - 1] < 1.0):
        return False
    if av[i, j + 1] > 0.0 and (j == ny - 1 or Fs[i, j + 1] < 1.0):
        return False
    return True


@njit(**PARALLEL)
def held_from_substeps(held, Fs, rows, split):
    """The held flags at the end of the step: the cells full at its last substep (Fs = 1).  The
    equation of state at the end of the step then gives every cell the pressure of its last
    substep: a cell that cavitated and recovered above the tension within the step stays at the
    void's pressure until it refills to rho0, as across explicit steps (with the flags of the
    step's start it was full again at the end, in tension: a jump)."""
    nx = held.shape[0]
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            for j in range(rows[i, 0], rows[i, 1]):
                held[i, j] = 1 if Fs[i, j] >= 1.0 else 0


@njit(**PARALLEL)
def copy_region(src, dst, rows, split):
    """dst = src over the cells of the region ``rows``."""
    nx = src.shape[0]
    for ck in prange(split.shape[0] - 1):
        i_hi = split[ck + 1] if ck < split.shape[0] - 2 else nx
        for i in range(split[ck], i_hi):
            for j in range(rows[i, 0], rows[i, 1]):
                dst[i, j] = src[i, j]


@njit(**SERIAL)
def acoustic_substeps(n, dtau, u, v, ru, rv, pd, p, pv, M, F, held, Fs, Fs_new, au, av, vol, vol_c, code_u, code_v,
                      wu, wv, out, colesc, band, dx, rho0, c0, rho_min, alpha, full, theta_min, rows, split,
                      vrows, vsplit, px, py, nxs, nys, x0, y0, probe_dist, g, dry_fraction, wall, t0, wall_t, escaped):
    """The ``n`` acoustic substeps of dt / n = ``dtau`` of one split-explicit step, in one call:
    on each, :func:`acoustic_faces`, :func:`acoustic_fluxes` and :func:`acoustic_cells` (each of
    them parallel over the grid's columns), the substep volume fractions swapped, and, after
    every substep but the last (the step's end records that one), the wall pressure at the
    probes (``px, py, nxs, nys``; :func:`wallimpact.vof.kernels.wall.probe_pressure` with the
    substep's fractions) into row k of ``wall`` and its time t0 + (k + 1) dtau into ``wall_t``,
    for as many substeps as ``wall`` has rows.  (One call instead of four Python calls a
    substep: their dispatch cost about a third of a substep on the paper scene.)

    Returns ``escaped`` (the mass that has left through the domain's edges so far) plus what left
    in these substeps, added substep by substep (as the caller did before: the same sum to the bit),
    the number of wall rows written, and whether the last substep's fractions are in ``Fs_new``
    (n odd: the caller swaps its two buffers so that its ``Fs`` names them)."""
    lost = escaped
    n_wall = 0
    for k in range(n):
        acoustic_faces(u, v, ru, rv, pd, Fs, code_u, code_v, dtau, dx, rho0, full, theta_min, vrows, vsplit)
        lost += acoustic_fluxes(M, u, v, au, av, F, held, Fs, rho0, code_u, code_v, wu, wv, dx, dtau, out, colesc,
                                rows, split)
        acoustic_cells(M, u, v, au, av, vol_c, held, code_u, code_v, out, dx, dtau, rho0, c0, rho_min, alpha, p,
                       pd, pv, band, Fs, Fs_new, rows, split)
        Fs, Fs_new = Fs_new, Fs
        if k < n - 1 and k < wall.shape[0]:
            probe_pressure(px, py, nxs, nys, p, Fs, vol, x0, y0, dx, probe_dist, rho0, g, dry_fraction, pv, wall[k])
            wall_t[k] = t0 + (k + 1) * dtau
            n_wall = k + 1
    return lost, n_wall, n % 2 == 1
