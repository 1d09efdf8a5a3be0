"""Benchmark of the VOF solver on the paper scene (make bench).

The paper scene (alpha = 0, v0 = 4 m/s, c0 = 1400 m/s) at dx = 0.01 m: prints the number of
cells, time steps per simulated second, cell-steps per second on 1 and on all threads, the
time per step split into momentum (damped pressure + face velocities), velocity extension,
mass transport (two sweeps + volume fractions) and equation of state, and the wall time to
simulate the first 0.1 s (measured over --sim-time from t = 0 and scaled when shorter).  The
liquid spreads and cavitates after the impact, so the later steps cost more than the first
ones (at t = 0.06 s about 1.7x): ``--whole`` also runs the first 0.1 s itself, once, on all
threads, with the explicit step and then with the split-explicit one (vof.pressure = split), and
prints both wall times and their ratio (make bench does).  The machine is a
shared virtual one whose speed varies from minute to minute (up to 2x seen), so each thread
count is measured ``--repeats`` times, alternating, each time from a fresh solver, and the
best and the median repeat are printed; the best is the figure the README quotes.
Usage: python bench/bench_vof.py [--dx DX] [--sim-time T] [--repeats R] [--whole] [--pressure P] [--json]
"""

import argparse
import json
import resource
import time

import numba

from wallimpact import config as C
from wallimpact.probes import WallRecorder
from wallimpact.runner import build_case, make_simulation
from wallimpact.simulation import StepCount


def measure(threads: int, dx: float, sim_time: float, t_end: float = 0.3, pressure: str = "explicit") -> dict:
    """A fresh solver of the scene sized for ``t_end`` (its floor behind the block grows with it),
    3 warm-up steps, then ``sim_time`` simulated seconds through the run loop."""
    numba.set_num_threads(threads)
    cfg = C.resolve({"solver": "vof", "scene": {"angle_deg": 0.0, "v0": 4.0}, "vof": {"dx": dx, "pressure": pressure},
                     "probes": {"spacing": 0.005}, "run": {"t_end": t_end}})
    _, probes, solver = build_case(cfg)
    recorder = WallRecorder(probes, cfg.run.sample_dt, cfg.run.t_end + sim_time)
    warm = make_simulation(cfg, solver, recorder)  # compiles (or loads) the kernels
    warm.add_stop(StepCount(solver, 3))
    warm.run()
    for k in solver.timers:
        solver.timers[k] = 0.0
    t_sim0, steps0, sub0 = solver.time, solver.n_steps, solver.n_substeps
    sim = make_simulation(cfg, solver, recorder)
    sim.t_end = solver.time + sim_time
    t0 = time.perf_counter()
    sim.run()
    wall = time.perf_counter() - t0
    steps = solver.n_steps - steps0
    simulated = solver.time - t_sim0
    return {"threads": threads, "pressure": pressure, "cells": solver.n_elements, "steps": steps,
            "acoustic_steps": solver.n_substeps - sub0, "wall_s": wall,
            "steps_per_sim_s": steps / simulated, "cell_steps_per_s": solver.n_elements * steps / wall,
            "wall_s_per_0.1s": wall * 0.1 / simulated,
            "ms_per_step": {k: 1e3 * v / steps for k, v in solver.timers.items() if k != "setup"}}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=0.01)
    ap.add_argument("--sim-time", type=float, default=0.02)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--whole", action="store_true", help="also simulate the first 0.1 s itself, on all threads, "
                    "with the explicit and the split step one after the other (the same minutes)")
    ap.add_argument("--pressure", choices=("explicit", "split"), default="explicit",
                    help="the time integration of the per-step measurements (vof.pressure)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    thread_counts = sorted({1, numba.config.NUMBA_NUM_THREADS})
    runs = {t: [] for t in thread_counts}
    for _ in range(args.repeats):
        for threads in thread_counts:
            runs[threads].append(measure(threads, args.dx, args.sim_time, pressure=args.pressure))
    results = []
    for threads in thread_counts:
        rs = sorted(runs[threads], key=lambda r: r["wall_s"])
        r = dict(rs[0], median_wall_s_per_01s=rs[len(rs) // 2]["wall_s_per_0.1s"],
                 median_ms_per_step=1e3 * rs[len(rs) // 2]["wall_s"] / rs[len(rs) // 2]["steps"])
        results.append(r)
        if not args.json:
            split = ", ".join(f"{k} {v:.2f}" for k, v in r["ms_per_step"].items())
            print(f"VOF dx={args.dx:g} ({args.pressure}): {r['cells']} cells, "
                  f"{r['steps_per_sim_s']:.0f} steps per simulated s, "
                  f"{threads} thread(s): {1e3 * r['wall_s'] / r['steps']:.2f} ms/step best of {args.repeats} "
                  f"(median {r['median_ms_per_step']:.2f}; best: {split} ms), "
                  f"{r['cell_steps_per_s'] / 1e6:.1f} M cell-steps/s; first 0.1 s in "
                  f"{r['wall_s_per_0.1s']:.0f} s of wall time (median {r['median_wall_s_per_01s']:.0f} s; "
                  f"measured over {args.sim_time:g} s simulated)")
    if len(results) == 2 and not args.json:
        print(f"speed-up 1 -> {results[1]['threads']} threads: {results[0]['wall_s'] / results[1]['wall_s']:.2f}x")
    if args.whole:
        threads = thread_counts[-1]
        whole = {}
        # `wallimpact run --solver vof --set run.t_end=0.1 [--set vof.pressure=split]`
        for pressure in ("explicit", "split"):
            r = measure(threads, args.dx, 0.1, t_end=0.1, pressure=pressure)
            r["whole"] = True
            results.append(r)
            whole[pressure] = r
            if not args.json:
                split = ", ".join(f"{k} {v:.2f}" for k, v in r["ms_per_step"].items())
                print(f"VOF dx={args.dx:g}: the first 0.1 s itself on {threads} thread(s), vof.pressure = {pressure}: "
                      f"{r['wall_s']:.1f} s of wall time, {r['steps']} steps ({r['acoustic_steps']} acoustic), "
                      f"{1e3 * r['wall_s'] / r['steps']:.2f} ms/step ({split} ms)")
        if not args.json:
            print(f"split-explicit speed-up on the first 0.1 s (both measured in these minutes): "
                  f"{whole['explicit']['wall_s'] / whole['split']['wall_s']:.2f}x")
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB
    if args.json:
        print(json.dumps({"runs": results, "peak_rss_mib": peak_mib}))
    else:
        print(f"peak resident memory of the benchmark process (Python, Numba and the solver): {peak_mib:.0f} MiB")


if __name__ == "__main__":
    main()
