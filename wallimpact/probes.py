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

Every peak definition built on these series is in :mod:`wallimpact.peaks`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .peaks import quasi_static_peak
from .scene import Scene


@dataclass(frozen=True)
class ProbeSet:
    """Points on the wall surface where the solvers report pressure."""

    xy: np.ndarray  # [n, 2] positions on the wall surface
    normal: np.ndarray  # [n, 2] unit normals pointing into the liquid
    s: np.ndarray  # [n] distance along the segment from its start (for wall_impact: from the foot)
    weight: np.ndarray  # [n] trapezoidal length weights: F = sum(weight * p)  [m]
    segment: np.ndarray  # [n] index of the scene's probe segment
    dry_fraction: float = 0.1  # a point reads 0 Pa while the liquid fraction around it is below this

    def __len__(self) -> int:
        return len(self.s)


def build_probes(scene: Scene, spacing: float, dry_fraction: float = 0.1) -> ProbeSet:
    """Lay points on every probe segment at a spacing <= ``spacing`` (both end points included);
    ``dry_fraction`` is the liquid fraction below which a point reads 0 Pa (probes.dry_fraction)."""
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
                    np.concatenate(seg), dry_fraction)


class WallRecorder:
    """Accumulates the wall pressure of every step into peaks, force, impulse and intervals."""

    CHECKPOINT_STATIC = ("probes",)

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
                "quasi_static_window_covers_record": bool(qs_window <= n * self.sample_dt + 1e-12),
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
