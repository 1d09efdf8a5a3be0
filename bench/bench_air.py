"""Benchmark of the trapped-air model's cost (make bench).

The paper scene at alpha = +45 deg, v0 = 2 m/s (where the block seals a pocket under the
overhanging wall at t ~ 0.008 s; ``--v0 6``: the tallest domain of Table 1, its wall's run-up
height 3.3 m), VOF at dx = 0.01 m or (``--solver sph``) SPH at d0 = 0.01 m, c0 = 120 m/s (Table 1's
settings), the first 0.08 s on one thread, with ``air.model: adiabatic`` and ``none``, alternating, ``--repeats``
times each from a fresh solver.  Prints the time per step of each, the air model's own share
(``solver.timers["air"]``: labelling the void, the pockets' bookkeeping, writing their pressure
back; for SPH also the pockets' volumes once a step, their forces at every evaluation of the rates and the
tensile-instability flags) and the difference of the two runs' steps.  The best repeat is the
figure the docs quote.
Usage: python bench/bench_air.py [--solver vof|sph] [--dx DX] [--v0 V0] [--t-end T] [--repeats R]
"""

import argparse
import time

import numba

from wallimpact import config as C
from wallimpact.runner import build_case, make_simulation


def measure(model: str, dx: float, t_end: float, v0: float = 2.0, solver_name: str = "vof") -> dict:
    cfg = C.resolve({"solver": solver_name, "fidelity": "fast", "scene": {"angle_deg": 45.0, "v0": v0},
                     "vof": {"dx": dx}, "sph": {"d0": dx}, "air": {"model": model},
                     "run": {"t_end": t_end, "max_density_error": 0.9}})
    _, _, solver = build_case(cfg)
    sim = make_simulation(cfg, solver)
    t0 = time.perf_counter()
    sim.run()
    wall = time.perf_counter() - t0
    steps = solver.n_steps
    return {"model": model, "steps": steps, "ms_per_step": 1e3 * wall / steps,
            "air_ms_per_step": 1e3 * solver.timers.get("air", 0.0) / steps,
            "pockets": len(solver.air.pockets()) if solver.air is not None else 0}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--solver", choices=("vof", "sph"), default="vof")
    ap.add_argument("--dx", type=float, default=0.01, help="the VOF's dx or the SPH's d0 [m]")
    ap.add_argument("--v0", type=float, default=2.0)
    ap.add_argument("--t-end", type=float, default=0.08)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    numba.set_num_threads(1)
    measure("adiabatic", args.dx, 0.01, args.v0, args.solver)  # compiles (or loads) the kernels
    runs = {"adiabatic": [], "none": []}
    for _ in range(args.repeats):
        for model in runs:
            runs[model].append(measure(model, args.dx, args.t_end, args.v0, args.solver))
    best = {m: min(rs, key=lambda r: r["ms_per_step"]) for m, rs in runs.items()}
    a, n = best["adiabatic"], best["none"]
    res = "d0" if args.solver == "sph" else "dx"
    print(f"{args.solver.upper()} {res}={args.dx:g}, alpha +45 deg, {args.v0:g} m/s, first {args.t_end:g} s, 1 thread, "
          f"best of {args.repeats}: "
          f"air none {n['ms_per_step']:.3f} ms/step ({n['steps']} steps); air adiabatic {a['ms_per_step']:.3f} "
          f"ms/step ({a['steps']} steps, {a['pockets']} pocket(s)), of which the air model "
          f"{a['air_ms_per_step']:.3f} ms ({100 * a['air_ms_per_step'] / a['ms_per_step']:.0f}% of a step)")


if __name__ == "__main__":
    main()
