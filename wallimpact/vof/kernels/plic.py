"""PLIC interface geometry in a unit square (Scardovelli & Zaleski 2000, JCP 164) and the
Youngs normals (Youngs 1982) of a cell's neighbourhood."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...jit import SERIAL


@njit(**SERIAL)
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


@njit(**SERIAL)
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


@njit(**SERIAL)
def _f_or(F, vol, i, j, fc):
    """F of a neighbour for the normal estimate; a solid or outside neighbour mirrors the cell."""
    nx, ny = F.shape
    if i < 0 or j < 0 or i >= nx or j >= ny or vol[i, j] <= 0.0:
        return fc
    return F[i, j]


@njit(**SERIAL)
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


@njit(**SERIAL)
def _normal_from(f00, f01, f02, f10, f12, f20, f21, f22):
    """Youngs (1982) normal -grad F of a 3 x 3 block of F (the centre is not needed), pointing
    out of the liquid, normalised so that |nx| + |ny| = 1; (0, 0) for a uniform block."""
    gx = (f22 + 2.0 * f21 + f20) - (f02 + 2.0 * f01 + f00)
    gy = (f22 + 2.0 * f12 + f02) - (f20 + 2.0 * f10 + f00)
    s = abs(gx) + abs(gy)
    if s < 1e-12:
        return 0.0, 0.0
    return -gx / s, -gy / s


@njit(**SERIAL)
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


@njit(**SERIAL)
def _normal_mirrored(F, vol, i, j):
    """Youngs' normal with each solid or outside neighbour mirroring the cell (:func:`_f_or`)."""
    fc = F[i, j]
    return _normal_from(_f_or(F, vol, i - 1, j - 1, fc), _f_or(F, vol, i - 1, j, fc),
                        _f_or(F, vol, i - 1, j + 1, fc), _f_or(F, vol, i, j - 1, fc),
                        _f_or(F, vol, i, j + 1, fc), _f_or(F, vol, i + 1, j - 1, fc),
                        _f_or(F, vol, i + 1, j, fc), _f_or(F, vol, i + 1, j + 1, fc))


@njit(**SERIAL)
def strip_area(mx, my, f, s, axis, high):
    """Liquid area (in units of dx^2) of a cell of volume fraction f, 0 < f < 1, with the PLIC
    line of normal (mx, my), in the strip of width s (in dx) along its face on the high
    (``high``) or low side of ``axis`` (0: x, 1: y).  Scalars only: a helper that takes
    arrays and branches keeps Numba's reference counting of them on every call (measured:
    60-80 ns a call against 8 for the same arithmetic inline), so the hot loop of
    :func:`_face_fluxes` reads the arrays itself and calls this."""
    if mx == 0.0 and my == 0.0:
        return f * s
    return strip_area_alpha(mx, my, plic_alpha(abs(mx), abs(my), f), f, s, axis, high)


@njit(**SERIAL)
def strip_area_alpha(mx, my, alpha, f, s, axis, high):
    """:func:`strip_area` for a normal (mx, my) not (0, 0) whose line constant
    alpha = plic_alpha(|mx|, |my|, f) is known (it does not depend on the strip's face, so a
    caller that needs the strips of all four faces computes it once)."""
    if axis == 1:  # swap roles: the strip is along y
        mx, my = my, mx
    # Reflect so that both components are >= 0 (liquid in the corner at the origin).
    flip = mx < 0.0
    ax, ay = abs(mx), abs(my)
    # Strip on the high side [1-s, 1] becomes [0, s] after a flip, and vice versa.
    if high != flip:
        return max(f - rect_area_below(ax, ay, alpha, 1.0 - s, 1.0), 0.0)
    return rect_area_below(ax, ay, alpha, s, 1.0)
