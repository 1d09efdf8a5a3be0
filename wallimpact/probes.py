"""Wall pressure probes, shared by both solvers: where pressure is sampled and what is kept.

The probe points are laid along each probe segment of the scene at a spacing no larger
than ``probes.spacing``.  Both solvers return the pressure at exactly these points at
every time step; :class:`WallRecorder` turns that stream into

* the instantaneous peak (max over points and every step), its time and position,
* the normal force per unit width F(t) = sum_k p_k ds_k (trapezoidal weights) at every
  step, its peak and the impulse  I = integral F dt  (trapezoidal in time),
* a max-preserving decimation on ``run.sample_dt`` intervals: for each interval and
  point the maximum, the time mean and the instantaneous value at the interval's start,
  which is what later sensor models need (a time window, a footprint, sampling only at
  output instants) without storing every step.

The quasi-static peak is defined in :func:`quasi_static_peak`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import median_filter

from .scene import Scene


@dataclass(frozen=True)
class ProbeSet:
    """Points on the wall surface where the solvers report pressure."""

    xy: np.ndarray  # [n, 2] positions on the wall surface
    normal: np.ndarray  # [n, 2] unit normals pointing into the liquid
    s: np.ndarray  # [n] distance along the segment from its start (for wall_impact: from the foot)
    weight: np.ndarray  # [n] trapezoidal length weights: F = sum(weight * p)  [m]
    segment: np.ndarray  # [n] index of the scene's probe segment

    def __len__(self) -> int:
        return len(self.s)


def build_probes(scene: Scene, spacing: float) -> ProbeSet:
    """Lay points on every probe segment at a spacing <= ``spacing`` (both end points included)."""
    xy, normal, s, weight, seg = [], [], [], [], []
    for k, segment in enumerate(scene.probe_segments):
        a, b = np.asarray(segment.a, float), np.asarray(segment.b, float)
        length = segment.length
        n = max(1, math.ceil(length / spacing - 1e-9))
        t = np.linspace(0.0, 1.0, n + 1)
        d = (b - a) / length
        xy.append(a[None, :] + t[:, None] * (b - a)[None, :])
        normal.append(np.tile([-d[1], d[0]], (n + 1, 1)))
        s.append(t * length)
        w = np.full(n + 1, length / n)
        w[0] = w[-1] = 0.5 * length / n
        weight.append(w)
        seg.append(np.full(n + 1, k, dtype=np.int32))
    return ProbeSet(np.vstack(xy), np.vstack(normal), np.concatenate(s), np.concatenate(weight),
                    np.concatenate(seg))


def quasi_static_peak(mean_pressure: np.ndarray, sample_dt: float, window: float) -> tuple[float, int, int]:
    """The quasi-static peak and where it is: (value [Pa], sample index, point index).

    Definition: each point's pressure, averaged over the ``run.sample_dt`` intervals (the
    stored interval means), is passed through a centred running *median* ``window``
    seconds long (``probes.qs_window``, default 5 ms); the maximum over points and time of
    the result is the quasi-static peak.  A running median removes any excursion shorter
    than half the window whatever its height (the water-hammer spike lasts of order
    h0/c0 = 0.36 ms at c0 = 1400 m/s) and keeps the slower run-up / deflection load
    (0.1-0.3 s) unchanged; a running mean would instead smear a 2.8 MPa spike into a
    window-dependent value.  With a reduced c0 the acoustic phase lasts longer (h0/c0 =
    10 ms at 50 m/s), so the window must grow with it: see the README.

    Only whole windows count: the median is taken where the window lies inside the record
    (centres from n//2 to nt - n + n//2 for n = window/sample_dt samples, scipy's alignment),
    never over padding.  Padding the ends with the end values (as ``mode="nearest"`` does)
    would let a pulse under way when the run stops fill half the last window and pass as
    quasi-static: it did in 9 of the 114 Table 1 cases (README, "The sensor question").  A
    record shorter than the window is one window: the median of each point's whole record.
    A record holding NaN gives NaN (at its first NaN): it is not a result.
    """
    if mean_pressure.size == 0:
        return 0.0, 0, 0
    p = mean_pressure.reshape(len(mean_pressure), -1)
    if np.isnan(p).any():
        k, j = np.unravel_index(int(np.argmax(np.isnan(p))), p.shape)
        return float("nan"), int(k), int(j)
    nt = p.shape[0]
    n = min(nt, max(1, int(round(window / sample_dt))))
    if n == 1:
        k, j = np.unravel_index(int(np.argmax(p)), p.shape)
        return float(p[k, j]), int(k), int(j)
    lo, hi = n // 2, nt - n + n // 2 + 1  # the centres of the whole windows
    # Exact pruning (the answer is that of filtering every point): a window of n samples has at
    # least ceil(n/2) samples >= its median (scipy takes the upper one for even n), so a point's
    # peak median is at most its ceil(n/2)-th largest sample.  Points are filtered in decreasing
    # order of that bound until it falls below the best median found.
    r = (n + 1) // 2
    bound = np.partition(p, nt - r, axis=0)[nt - r]
    best, bk, bj = -np.inf, 0, 0
    for j in np.argsort(-bound, kind="stable"):
        if bound[j] < best:
            break
        col = median_filter(p[:, j], size=n, mode="nearest")[lo:hi]
        k = int(np.argmax(col))
        # the same tie-break as argmax over the whole (time, point) array: earliest time, then point
        if col[k] > best or (col[k] == best and (lo + k, j) < (bk, bj)):
            best, bk, bj = float(col[k]), lo + k, int(j)
    return best, bk, bj


class StopRule:
    """The end-time rule: has the load passed?

    The quasi-static wall force is the centred running median, ``window`` seconds long, of
    the interval-mean force (the same smoothing as the quasi-static peak, so the acoustic
    spike does not count).  The rule fires once it has stayed below ``fraction`` of its
    running maximum for ``hold`` seconds.  Being centred, the median at time t needs the
    force up to t + window/2: the run stops at the earliest hold + window/2 after the last
    time the load was high, so the quasi-static peak and its window are complete.
    """

    def __init__(self, fraction: float, hold: float, window: float, sample_dt: float):
        self.fraction, self.hold, self.sample_dt = fraction, hold, sample_dt
        self.n = max(1, int(round(window / sample_dt)))
        self.values: list[float] = []
        self.smax = 0.0
        self.last_high = 0.0
        self.fired_at: float | None = None

    def update(self, interval_mean_force: float) -> bool:
        """Add the next complete interval's mean force; True once the rule has fired."""
        if self.fraction <= 0.0:
            return False
        self.values.append(interval_mean_force)
        m = len(self.values) - 1 - self.n // 2  # the interval the centred window is on
        if m < 0:
            return False
        lo = max(0, m - self.n // 2)
        s = float(np.median(self.values[lo:m + self.n // 2 + 1]))
        t = (m + 0.5) * self.sample_dt
        self.smax = max(self.smax, s)
        if s >= self.fraction * self.smax:
            self.last_high = t
        elif self.smax > 0.0 and t - self.last_high >= self.hold:
            self.fired_at = t
            return True
        return False


class WallRecorder:
    """Accumulates the wall pressure of every step into peaks, force, impulse and intervals."""

    def __init__(self, probes: ProbeSet, sample_dt: float, t_end: float):
        self.probes = probes
        self.sample_dt = sample_dt
        n_samples = max(1, math.ceil(t_end / sample_dt - 1e-9))
        n = len(probes)
        self.p_max = np.zeros((n_samples, n))
        self.p_sum = np.zeros((n_samples, n))
        self.p_first = np.full((n_samples, n), np.nan)
        self.f_max = np.full(n_samples, -np.inf)
        self.f_sum = np.zeros(n_samples)
        self.f_first = np.full(n_samples, np.nan)
        self.w_sum = np.zeros(n_samples)
        self.peak = (-np.inf, 0.0, 0)  # (value, time, point)
        self.peak_force = (-np.inf, 0.0)
        self.impulse = 0.0
        self._last = None  # (t, F) of the previous sample
        self.n_records = 0

    def record(self, t: float, p: np.ndarray, dt_next: float) -> None:
        """Record the pressure ``p`` [Pa] at all points at time ``t``; it holds for ``dt_next`` seconds."""
        k = min(int(t / self.sample_dt + 1e-9), len(self.f_sum) - 1)
        force = float(self.probes.weight @ p)
        j = int(np.argmax(p))
        if p[j] > self.peak[0]:
            self.peak = (float(p[j]), t, j)
        if force > self.peak_force[0]:
            self.peak_force = (force, t)
        if self._last is not None:
            self.impulse += 0.5 * (force + self._last[1]) * (t - self._last[0])
        self._last = (t, force)
        if np.isnan(self.f_first[k]):
            self.p_first[k] = p
            self.f_first[k] = force
            self.p_max[k] = p
        else:
            np.maximum(self.p_max[k], p, out=self.p_max[k])
        self.f_max[k] = max(self.f_max[k], force)
        w = max(dt_next, 0.0)
        self.p_sum[k] += w * p
        self.f_sum[k] += w * force
        self.w_sum[k] += w
        self.n_records += 1

    def force_mean(self, k: int) -> float:
        """The time-averaged wall force over sample interval k (0 before any step in it)."""
        return self.f_sum[k] / self.w_sum[k] if self.w_sum[k] > 0 else 0.0

    def result(self, qs_window: float) -> dict:
        """Summary values and the decimated series (intervals never reached are dropped)."""
        reached = ~np.isnan(self.f_first)
        n = int(np.max(np.nonzero(reached)[0])) + 1 if reached.any() else 0
        # An interval that no step started in (dt > sample_dt) holds the value of the step
        # that spans it: repeat the previous interval's values.
        for k in range(1, n):
            if np.isnan(self.f_first[k]):
                self.p_first[k] = self.p_first[k - 1]
                self.p_max[k] = self.p_first[k - 1]
                self.f_max[k] = self.f_first[k] = self.f_first[k - 1]
        w = np.where(self.w_sum[:n] > 0, self.w_sum[:n], 1.0)
        p_mean = np.where(self.w_sum[:n, None] > 0, self.p_sum[:n] / w[:, None], self.p_first[:n])
        f_mean = np.where(self.w_sum[:n] > 0, self.f_sum[:n] / w, self.f_first[:n])
        qs, qs_k, qs_j = quasi_static_peak(p_mean, self.sample_dt, qs_window)
        peak, t_peak, j_peak = self.peak
        return {
            "summary": {
                "peak_pressure_pa": float(peak),
                "peak_time_s": float(t_peak),
                "peak_position_m": float(self.probes.s[j_peak]),
                "quasi_static_peak_pa": qs,
                "quasi_static_peak_time_s": float((qs_k + 0.5) * self.sample_dt),
                "quasi_static_peak_position_m": float(self.probes.s[qs_j]) if len(self.probes) else 0.0,
                "peak_force_n_per_m": float(self.peak_force[0]),
                "peak_force_time_s": float(self.peak_force[1]),
                "impulse_n_s_per_m": float(self.impulse),
            },
            "series": {
                "time": np.arange(n) * self.sample_dt,
                "pressure": self.p_max[:n],
                "pressure_mean": p_mean,
                "pressure_instant": self.p_first[:n],
                "force": self.f_max[:n],
                "force_mean": f_mean,
                "force_instant": self.f_first[:n],
            },
        }
