"""Numerical uncertainty from a three-level refinement: the Grid Convergence Index.

Roache (1994, J. Fluids Eng. 116) and the ASME procedure of Celik, Ghia, Roache, Freitas,
Coleman & Raad (2008, J. Fluids Eng. 130, 078001), for a quantity phi computed on three
resolutions h1 < h2 < h3 (fine, medium, coarse; for SPH h is d0, for the VOF solver dx):

  r21 = h2/h1, r32 = h3/h2, e21 = phi2 - phi1, e32 = phi3 - phi2, s = sign(e32/e21)
  observed order p:  p = |ln|e32/e21| + q(p)| / ln r21,  q(p) = ln((r21^p - s)/(r32^p - s))
                     (a fixed-point iteration; q = 0 for a constant ratio)
  extrapolated value phi_ext = (r21^p phi1 - phi2)/(r21^p - 1)
  GCI_fine   = Fs |e21/phi1| / (r21^p - 1)     (the uncertainty of phi1)
  GCI_medium = Fs |e32/phi2| / (r32^p - 1)     (the uncertainty of phi2)

with the safety factor Fs = 1.25 when the convergence is monotone (s > 0), the differences
shrink with refinement (|e21| < |e32|: the convergence ratio R = e21/e32 of Stern, Wilson,
Coleman & Paterson 2001, J. Fluids Eng. 123, lies in (0, 1)) and the observed order is
credible.  Where it is not (oscillatory convergence, s < 0; divergence, |e21| >= |e32|, where
the absolute value in p's formula would otherwise turn a growing difference into a positive
order; or p outside [P_MIN, P_MAX]) the index is still reported but with Fs = 3 and the order
fixed at 1 (the formal order of both methods at a free surface and a wall), as Roache
recommends for two-grid estimates; the row says which case applied (``convergence``:
monotone, oscillatory, divergent, not credible order, converged), so no number hides its
provenance.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

P_MIN, P_MAX = 0.5, 4.0
FS_CONVERGED, FS_FALLBACK = 1.25, 3.0


@dataclass(frozen=True)
class GCI:
    h: tuple[float, float, float]  # fine, medium, coarse resolution
    phi: tuple[float, float, float]
    order: float  # observed order p (nan when undefined)
    order_used: float
    safety_factor: float
    convergence: str  # monotone | oscillatory | divergent | converged | not credible order
    phi_extrapolated: float
    gci_fine: float  # relative uncertainty of phi[0]
    gci_medium: float  # relative uncertainty of phi[1]

    def as_dict(self) -> dict:
        return asdict(self)


def observed_order(h, phi, iterations: int = 50) -> tuple[float, float]:
    """(p, s) for three levels; p = nan when the differences vanish."""
    (h1, h2, h3), (f1, f2, f3) = h, phi
    r21, r32 = h2 / h1, h3 / h2
    e21, e32 = f2 - f1, f3 - f2
    if e21 == 0.0 or e32 == 0.0:
        return math.nan, 1.0
    s = math.copysign(1.0, e32 / e21)
    ratio = abs(e32 / e21)
    p = abs(math.log(ratio)) / math.log(r21)
    for _ in range(iterations):
        a, b = r21 ** p - s, r32 ** p - s
        q = math.log(a / b) if a > 0 and b > 0 else 0.0
        p_new = abs(math.log(ratio) + q) / math.log(r21)
        if abs(p_new - p) < 1e-10:
            p = p_new
            break
        p = p_new
    return p, s


def gci(h, phi) -> GCI:
    """The Grid Convergence Index of three levels (h and phi ordered fine, medium, coarse)."""
    h = tuple(float(v) for v in h)
    phi = tuple(float(v) for v in phi)
    if not (h[0] < h[1] < h[2]):
        raise ValueError(f"resolutions must be ordered fine < medium < coarse, got {h}")
    (h1, h2, h3), (f1, f2, f3) = h, phi
    r21, r32 = h2 / h1, h3 / h2
    p, s = observed_order(h, phi)
    if f2 == f1 and f3 == f2:
        return GCI(h, phi, math.nan, math.nan, FS_CONVERGED, "converged", f1, 0.0, 0.0)
    shrinking = abs(f2 - f1) < abs(f3 - f2)  # |e21| < |e32|
    if s > 0 and shrinking and math.isfinite(p) and P_MIN <= p <= P_MAX:
        used, fs, kind = p, FS_CONVERGED, "monotone"
    else:
        used, fs = 1.0, FS_FALLBACK
        kind = "oscillatory" if s < 0 else ("divergent" if not shrinking else "not credible order")
    a21, a32 = r21 ** used, r32 ** used
    ext = (a21 * f1 - f2) / (a21 - 1.0)
    g_fine = fs * abs((f1 - f2) / f1) / (a21 - 1.0) if f1 != 0 else math.inf
    g_med = fs * abs((f2 - f3) / f2) / (a32 - 1.0) if f2 != 0 else math.inf
    return GCI(h, phi, p, used, fs, kind, ext, g_fine, g_med)
