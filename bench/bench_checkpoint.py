"""Benchmark of a checkpoint's cost (make bench): its size, the time to write and to read it back,
against the time of one step.

The paper scene at alpha = +25 deg, v0 = 2 m/s with trapped air (a pocket seals under the
overhanging wall), SPH at d0 (default 0.0025 m: 320,000 particles, the finest run of the
project's studies) or VOF at dx, after ``--steps`` steps on one thread; the checkpoint holds what
run_case's holds (the solver and a wall recorder of the run's length).  Best of ``--repeats``.
Usage: python bench/bench_checkpoint.py [--solver sph|vof] [--res D] [--steps N] [--repeats R]
"""

import argparse
import os
import tempfile
import time
from pathlib import Path

import numba

from wallimpact import checkpoint
from wallimpact import config as C
from wallimpact.probes import WallRecorder
from wallimpact.runner import build_case


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--solver", choices=("sph", "vof"), default="sph")
    ap.add_argument("--res", type=float, default=0.0025, help="the SPH's d0 or the VOF's dx [m]")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    numba.set_num_threads(1)
    cfg = C.resolve({"name": "bench", "solver": args.solver, "fidelity": "fast",
                     "scene": {"length": 4.0, "h0": 0.5, "angle_deg": 25.0, "v0": 2.0}, "air": {"model": "adiabatic"},
                     "sph": {"d0": args.res}, "vof": {"dx": args.res}, "probes": {"spacing": args.res},
                     "run": {"t_end": 0.3}})
    _, probes, solver = build_case(cfg)
    t0 = time.perf_counter()
    for _ in range(args.steps):
        solver.advance(solver.stable_dt())
    step = (time.perf_counter() - t0) / args.steps
    recorder = WallRecorder(probes, cfg.run.sample_dt, cfg.run.t_end)
    writes, reads = [], []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.ckpt"
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            checkpoint.state_of({"solver": solver, "recorder": recorder}, path, {})
            writes.append(time.perf_counter() - t0)
            _, probes2, fresh = build_case(cfg)
            t0 = time.perf_counter()
            checkpoint.restore_into({"solver": fresh, "recorder": WallRecorder(probes2, cfg.run.sample_dt,
                                                                               cfg.run.t_end)}, path)
            reads.append(time.perf_counter() - t0)
        size = os.path.getsize(path)
    every = C.resolve({}).run.checkpoint_every
    print(f"{args.solver.upper()} {'d0' if args.solver == 'sph' else 'dx'}={args.res:g} ({solver.n_elements} "
          f"{solver.element_name.removeprefix('n_')}), +25 deg 2 m/s with air, 1 thread, best of {args.repeats}: "
          f"checkpoint {size / 1e6:.0f} MB, write {min(writes):.2f} s, read {min(reads):.2f} s; one step "
          f"{step:.3f} s; at run.checkpoint_every = {every:g} s the writes take "
          f"{100 * min(writes) / every:.2f}% of the run")


if __name__ == "__main__":
    main()
