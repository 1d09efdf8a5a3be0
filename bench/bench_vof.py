"""Benchmark of the VOF solver on the paper scene (make bench).

The paper scene (alpha = 0, v0 = 4 m/s, c0 = 1400 m/s) at dx = 0.01 m: prints the number of
cells, time steps per simulated second, cell-steps per second on 1 and on all threads, and
the wall time to simulate the first 0.1 s (measured over --sim-time and scaled when
shorter).  Usage: python bench/bench_vof.py [--dx DX] [--sim-time T]
"""

import argparse
import time

import numba

from wallimpact import config as C
from wallimpact.probes import build_probes
from wallimpact.scene import build
from wallimpact.vof.solver import VOFSolver


def measure(threads: int, dx: float, sim_time: float) -> dict:
    numba.set_num_threads(threads)
    cfg = C.resolve({"solver": "vof", "scene": {"angle_deg": 0.0, "v0": 4.0}, "vof": {"dx": dx},
                     "probes": {"spacing": 0.005}})
    scene = build(cfg)
    solver = VOFSolver(scene, cfg, build_probes(scene, 0.005))
    for _ in range(3):  # warm-up: compile and cache
        solver.advance(solver.stable_dt())
        solver.wall_pressure()
    t_sim0, steps0 = solver.time, solver.n_steps
    t0 = time.perf_counter()
    while solver.time - t_sim0 < sim_time:
        solver.advance(solver.stable_dt())
        solver.wall_pressure()
    wall = time.perf_counter() - t0
    steps = solver.n_steps - steps0
    simulated = solver.time - t_sim0
    return {"threads": threads, "cells": solver.n_elements, "steps": steps, "wall_s": wall,
            "steps_per_sim_s": steps / simulated, "cell_steps_per_s": solver.n_elements * steps / wall,
            "wall_s_per_0.1s": wall * 0.1 / simulated}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=0.01)
    ap.add_argument("--sim-time", type=float, default=0.02)
    args = ap.parse_args()
    for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
        r = measure(threads, args.dx, args.sim_time)
        print(f"VOF dx={args.dx:g}: {r['cells']} cells, {r['steps_per_sim_s']:.0f} steps per simulated s, "
              f"{threads} thread(s): {r['cell_steps_per_s'] / 1e6:.1f} M cell-steps/s, first 0.1 s in "
              f"{r['wall_s_per_0.1s']:.0f} s of wall time (measured over {args.sim_time:g} s simulated)")


if __name__ == "__main__":
    main()
