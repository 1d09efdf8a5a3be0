"""The run loop: config -> scene -> solver -> probes -> HDF5.

It owns the schedules (wall sampling at every step, diagnostics and wall intervals every
``run.sample_dt``, snapshots every ``run.snapshot_dt``), the stop criteria and the
blow-up checks; the solver only knows how to take a step.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from . import scene as scene_mod
from .config import Config
from .errors import SimulationError
from .output import CaseWriter
from .probes import StopRule, WallRecorder, build_probes
from .progress import Progress


def solver_class(name: str):
    """The solver registry: one name, one class with the common interface."""
    if name == "sph":
        from .sph.solver import SPHSolver
        return SPHSolver
    if name == "vof":
        try:
            from .vof.solver import VOFSolver
        except ImportError as exc:  # pragma: no cover - until part 2 lands
            raise SimulationError(0.0, 0, "the VOF solver is not available in this version") from exc
        return VOFSolver
    raise ValueError(name)


def output_path(config: Config, out_dir: str | Path) -> Path:
    """results file of one case: <out>/<name>_<solver>[_a<angle>_v<v0>].h5 (names are validated)."""
    sc = config.scene
    stem = f"{config.name}_{config.solver}"
    if sc.kind == "wall_impact":
        stem += f"_a{sc.angle_deg:+g}_v{sc.v0:g}"
    return Path(out_dir) / f"{stem}.h5"


def run_case(config: Config, out_dir: str | Path | None = "results/runs", progress: bool | None = None,
             path: str | Path | None = None) -> dict:
    """Run one case to run.t_end; write its HDF5 file (unless out_dir and path are None).

    Returns the summary dict (see the README).  Raises SimulationError on a numerical
    failure, in which case no file is left under the output name.
    """
    wall0, cpu0 = time.perf_counter(), time.process_time()
    scene = scene_mod.build(config)
    spacing = config.probes.spacing or config.sph.d0
    probes = build_probes(scene, spacing)
    solver = solver_class(config.solver)(scene, config, probes)
    run = config.run
    recorder = WallRecorder(probes, run.sample_dt, run.t_end)
    if path is None and out_dir is not None:
        path = output_path(config, out_dir)
    writer = CaseWriter(path) if path is not None else None
    diag = {k: [] for k in ("time", "dt", "mass", "kinetic_energy", "max_density_error", "escaped_mass_fraction",
                            "n_in_walls")}
    bar = Progress(run.t_end, enabled=progress)
    stop = StopRule(run.stop_fraction, run.stop_hold, config.probes.qs_window, run.sample_dt)
    stopped_early = False
    next_interval = 1  # the sample interval whose start closes the previous one
    next_diag, next_snap = 0.0, 0.0
    dt = float("nan")
    try:
        while True:
            t = solver.time
            done = t >= run.t_end * (1 - 1e-12)
            dt = 0.0 if done else min(solver.stable_dt(), run.t_end - t)
            if not done and not (math.isfinite(dt) and dt > 1e-14):
                raise SimulationError(t, solver.n_steps, f"time step collapsed to {dt:.3g} s",
                                      "the flow has become singular; reduce the CFL number")
            while not done and t >= next_interval * run.sample_dt - 1e-12:
                # sample interval next_interval - 1 is complete: feed the end-time rule
                if stop.update(recorder.force_mean(next_interval - 1)):
                    done = stopped_early = True
                    dt = 0.0
                next_interval += 1
            recorder.record(t, solver.wall_pressure(), dt)
            if t >= next_diag - 1e-12 or done:
                d = solver.diagnostics()
                d.update(time=t, dt=dt)
                for key in diag:
                    diag[key].append(d[key])
                next_diag += run.sample_dt
            if writer is not None and run.snapshot_dt > 0 and (t >= next_snap - 1e-12 or done):
                writer.write_snapshot(t, solver.snapshot())
                next_snap += run.snapshot_dt
            if done:
                break
            if solver.n_steps >= run.max_steps:
                raise SimulationError(t, solver.n_steps, f"run.max_steps = {run.max_steps} reached before "
                                      f"run.t_end = {run.t_end:g} s", "raise run.max_steps or lower run.t_end")
            solver.advance(dt)
            bar.update(solver.time, solver.n_steps)
    except BaseException:
        bar.close()
        if writer is not None:
            writer.abort()
        raise
    bar.close()
    result = recorder.result(config.probes.qs_window)
    wall_time, cpu_time = time.perf_counter() - wall0, time.process_time() - cpu0
    summary = {
        "solver": config.solver,
        "name": config.name,
        "scene": config.scene.kind,
        "angle_deg": scene.angle_deg,
        "v0": scene.v0,
        **result["summary"],
        "rho0_c0_v0_pa": config.fluid.rho0 * config.fluid.c0 * scene.v0 if scene.v0 is not None else None,
        solver.element_name: solver.n_elements,
        "n_steps": solver.n_steps,
        "t_end_s": solver.time,
        "stopped_by": "end-time rule" if stopped_early else "run.t_end",
        "wall_time_s": wall_time,
        "cpu_time_s": cpu_time,
        "mass_relative_change": (diag["mass"][-1] - diag["mass"][0]) / diag["mass"][0],
        "max_density_error": float(max(diag["max_density_error"])),
        "escaped_mass_fraction": float(diag["escaped_mass_fraction"][-1]),
        "n_in_walls_max": int(max(diag["n_in_walls"])),
        "config_hash": config.hash(),
        "output": str(path) if path is not None else None,
    }
    if hasattr(solver, "timers"):
        summary["timers_s"] = dict(solver.timers)
    if writer is not None:
        attrs = {k: v for k, v in summary.items() if v is not None and not isinstance(v, dict)}
        attrs.update(config_yaml=config.to_yaml(), status="complete")
        p = result["series"]
        groups = {
            "wall": {"s": probes.s, "xy": probes.xy, "normal": probes.normal, "weight": probes.weight,
                     "time": p["time"], "pressure": p["pressure"], "pressure_mean": p["pressure_mean"],
                     "pressure_instant": p["pressure_instant"], "force": p["force"],
                     "force_mean": p["force_mean"], "force_instant": p["force_instant"]},
            "diagnostics": {k: np.asarray(v) for k, v in diag.items()},
            "scene": {"decisions": "\n".join(scene.describe())},
        }
        if hasattr(solver, "wall_geometry"):
            groups["geometry"] = solver.wall_geometry()
        writer.finish(attrs, groups)
        summary["file_size_bytes"] = Path(path).stat().st_size
        from .xdmf import write_xdmf
        xdmf = write_xdmf(path)
        summary["xdmf"] = str(xdmf) if xdmf is not None else None
    summary["scene_decisions"] = scene.describe()
    return summary
