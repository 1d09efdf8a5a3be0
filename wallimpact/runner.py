"""One case, end to end: config -> scene -> solver -> Simulation (recorder, diagnostics,
snapshots, end-time rule) -> HDF5 file -> summary.

The run loop itself is :class:`wallimpact.simulation.Simulation`; this module wires a case's
pieces into it and writes the result.  Tests and benchmarks build their solvers with
:func:`build_case` and run them through the same loop.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numba
import numpy as np

from . import checkpoint, solvers
from . import scene as scene_mod
from .air import first_sealed
from .config import Config
from .end_time import StopRule
from .files import read_attrs, remove_stale_temporaries
from .output import CaseWriter
from .peaks import CONTACT_FORCE, impact_stage_values
from .probes import WallRecorder, build_probes
from .progress import Progress
from .simulation import Simulation, TimeInterval

DIAGNOSTICS = ("time", "dt", "mass", "kinetic_energy", "max_density_error", "escaped_mass_fraction", "n_in_walls")


def output_path(config: Config, out_dir: str | Path) -> Path:
    """results file of one case: <out>/<name>_<solver>[_a<angle>_v<v0>].h5 (names are validated)."""
    sc = config.scene
    stem = f"{config.name}_{config.solver}"
    if sc.kind == "wall_impact":
        stem += f"_a{sc.angle_deg:+g}_v{sc.v0:g}"
    return Path(out_dir) / f"{stem}.h5"


def choose_output(config: Config, out_dir: str | Path) -> tuple[Path, str]:
    """(the output file of a case, why it differs from :func:`output_path` or ""): a file under the
    usual name that holds another configuration is kept, and this case gets its hash in its name."""
    path = output_path(config, out_dir)
    if path.exists():
        try:
            other = read_attrs(path).get("config_hash")
        except OSError:
            other = None
        if other is not None and other != config.hash():
            alt = path.with_name(f"{path.stem}_{config.hash()[:8]}.h5")
            return alt, f"{path.name} holds another configuration (hash {other}); this run writes {alt.name}"
    return path, ""


def build_case(config: Config):
    """(scene, probes, solver) of a resolved config."""
    spec = solvers.get(config.solver)
    scene = scene_mod.build(config)
    probes = build_probes(scene, solvers.probe_spacing(config.as_dict()), config.probes.dry_fraction)
    return scene, probes, spec.build(scene, config, probes)


def stability_hint(config: Config) -> str:
    """What to change when a run of this config blows up, with the values it has now."""
    tree = config.as_dict()
    parts = []
    for key in solvers.get(config.solver).stability_keys:
        section, name = key.split(".")
        value = tree[section][name]
        parts.append(f"{'reduce' if name == 'cfl' else 'raise'} {key} (now {value:g})")
    return " or ".join(parts)


class EndTimeRule:
    """The end-time rule as a stop criterion: fed each sample interval's mean wall force as the
    interval completes (see :class:`wallimpact.end_time.StopRule`)."""

    name = "end-time rule"

    def __init__(self, rule: StopRule, recorder: WallRecorder, sample_dt: float):
        self.rule, self.recorder, self.sample_dt = rule, recorder, sample_dt
        self.next_interval = 1  # the sample interval whose start closes the previous one

    def should_stop(self, t: float) -> bool:
        while t >= self.next_interval * self.sample_dt - 1e-12:
            fired = self.rule.update(self.recorder.force_mean(self.next_interval - 1))
            self.next_interval += 1
            if fired:
                return True
        return False


class ImpactStageEnd:
    """Stop run.stop_after_contact h0/v0 after first contact: the first sample interval whose mean
    wall force exceeds peaks.CONTACT_FORCE rho0 v0^2 h0 (the contact of peaks.contact_time)."""

    name = "impact stage over"

    def __init__(self, recorder: WallRecorder, sample_dt: float, threshold: float, after: float):
        self.recorder, self.sample_dt, self.threshold, self.after = recorder, sample_dt, threshold, after
        self.next_interval = 1
        self.t_contact: float | None = None

    def should_stop(self, t: float) -> bool:
        while self.t_contact is None and t >= self.next_interval * self.sample_dt - 1e-12:
            k = self.next_interval - 1
            if self.recorder.force_mean(k) > self.threshold:
                self.t_contact = k * self.sample_dt
            self.next_interval += 1
        return self.t_contact is not None and t >= self.t_contact + self.after - 1e-12


class DiagnosticsLog:
    """The solver's diagnostics at every sample interval and at the end (a callback)."""

    def __init__(self):
        self.values: dict[str, list] = {k: [] for k in DIAGNOSTICS}

    def __call__(self, sim: Simulation, t: float, dt: float) -> None:
        d = sim.solver.diagnostics()
        d.update(time=t, dt=dt)
        for key, series in self.values.items():
            value = d[key]
            series.append(value.item() if isinstance(value, np.generic) else value)  # plain numbers

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.values.items()}


class AirLog:
    """The live air pockets (id, volume, gauge pressure) at every sample interval (a callback)."""

    def __init__(self):
        self.time: list[float] = []
        self.pocket_id: list[int] = []
        self.volume: list[float] = []
        self.pressure: list[float] = []

    def __call__(self, sim: Simulation, t: float, dt: float) -> None:
        for p in sim.solver.air_pockets():
            self.time.append(float(t))
            self.pocket_id.append(int(p.id))
            self.volume.append(float(p.volume))
            self.pressure.append(float(p.pressure))

    def arrays(self, tracker) -> dict[str, np.ndarray]:
        out = {"time": np.array(self.time, dtype=float), "record_pocket_id": np.array(self.pocket_id, dtype=np.int64),
               "volume": np.array(self.volume, dtype=float), "pressure": np.array(self.pressure, dtype=float)}
        out.update(tracker.table())
        return out


def air_summary(tracker) -> dict:
    """The summary's air values: pockets sealed, the largest gauge pressure any reached, and that
    of the first pocket sealed: the one the first contact traps (under an overhanging wall, the
    pocket between the block's front and the wall; it keeps its id through splits as the part
    that takes most of it).  A finer spacing resolves more and smaller bubbles, which the water
    compresses further, so the largest of any pocket grows with resolution where the first
    pocket's does not (docs/trapped-air.md, "One level finer at +25°")."""
    if tracker is None:
        return {"air_model": "none"}
    t = tracker.table()
    k = first_sealed(t["pocket_id"], t["t_sealed"])
    nan = float("nan")
    return {"air_model": "adiabatic", "air_pockets_sealed": int(tracker.n_sealed),
            "air_max_pressure_pa": float(t["max_pressure"].max(initial=0.0)),
            "air_first_pocket_max_pa": float(t["max_pressure"][k]) if k >= 0 else nan,
            "air_first_sealed_s": float(t["t_sealed"][k]) if k >= 0 else nan,
            "air_volume_sealed_m2": float(t["v_sealed"].max(initial=0.0))}


def record_wall(recorder: WallRecorder, solver, t: float, dt: float) -> None:
    """The wall pressure of the state at t, which holds until the next sample, into the recorder;
    with a solver that samples the wall inside its step (the VOF split step's substeps), first
    those samples of the step that ended at t, and the state at t then holds for the first
    substep of the next step.  ``dt`` is the step about to be taken (Simulation's callbacks),
    and ``substeps_of`` sees the max|u| that step will use, so the weights of a run add up to
    its simulated time (test_vof_split)."""
    inner = getattr(solver, "substep_wall_pressures", None)
    if inner is not None:
        times, pressures, dtau = inner()
        for tk, pk in zip(times, pressures):
            recorder.record(float(tk), pk, dtau)
        dt = dt / solver.substeps_of(dt) if dt > 0 else dt
    recorder.record(t, solver.wall_pressure(), dt)


def make_simulation(config: Config, solver, recorder: WallRecorder | None = None, progress=None) -> Simulation:
    """The Simulation of a case: its t_end, guards and, with a recorder, the wall recording at
    every step and the end-time rule when run.stop_fraction > 0."""
    run = config.run
    sim = Simulation(solver, run.t_end, max_steps=run.max_steps, max_density_error=run.max_density_error,
                     stability_hint=stability_hint(config), progress=progress)
    if recorder is not None:
        if run.stop_fraction > 0:
            rule = StopRule(run.stop_fraction, run.stop_hold, config.probes.qs_window, run.sample_dt)
            sim.add_stop(EndTimeRule(rule, recorder, run.sample_dt))
        if run.stop_after_contact > 0:
            sc = config.scene
            threshold = CONTACT_FORCE * config.fluid.rho0 * sc.v0 * sc.v0 * sc.h0
            sim.add_stop(ImpactStageEnd(recorder, run.sample_dt, threshold, run.stop_after_contact * sc.h0 / sc.v0))
        sim.add_callback(lambda s, t, dt: record_wall(recorder, s.solver, t, dt), name="wall")
    return sim


def checkpoint_parts(solver, recorder: WallRecorder, diagnostics: DiagnosticsLog, air_log: AirLog,
                     sim: Simulation) -> dict:
    """What a case's checkpoint holds: every object the run loop carries from step to step."""
    parts = {"solver": solver, "recorder": recorder, "diagnostics": diagnostics, "air_log": air_log}
    for cb in sim.callbacks:
        parts[f"schedule {cb.name}"] = cb.schedule
    for criterion in sim.stop_criteria:
        parts[f"stop {criterion.name}"] = criterion
    return parts


class _Case:
    """The pieces of one case's run, wired together (see :func:`run_case`)."""

    def __init__(self, config: Config, path: Path | None, progress: bool | None):
        self.scene, self.probes, self.solver = build_case(config)
        run = config.run
        self.recorder = WallRecorder(self.probes, run.sample_dt, run.t_end)
        self.writer = CaseWriter(path) if path is not None else None
        self.bar = Progress(run.t_end, enabled=progress)
        self.sim = make_simulation(config, self.solver, self.recorder, progress=self.bar)
        self.diagnostics = DiagnosticsLog()
        self.sim.add_callback(self.diagnostics, TimeInterval(run.sample_dt), name="diagnostics")
        self.tracker = getattr(self.solver, "air", None)
        self.air_log = AirLog()
        if self.tracker is not None:
            self.sim.add_callback(self.air_log, TimeInterval(run.sample_dt), name="air")
        writer = self.writer
        if writer is not None and run.snapshot_dt > 0:
            self.sim.add_callback(lambda s, t, dt: writer.write_snapshot(t, s.solver.snapshot()),
                                  TimeInterval(run.snapshot_dt), name="snapshots")

    def parts(self) -> dict:
        return checkpoint_parts(self.solver, self.recorder, self.diagnostics, self.air_log, self.sim)

    def abort(self) -> None:
        self.bar.close()
        if self.writer is not None:
            self.writer.abort()


def _resume(case: _Case, config: Config, ckpt: Path) -> dict:
    """Restore ``case`` from the checkpoint ``ckpt``: its attributes; CheckpointError if it cannot."""
    attrs = checkpoint.check(ckpt, config.hash())
    checkpoint.restore_into(case.parts(), ckpt)
    if case.solver.time != attrs["time"] or case.solver.n_steps != attrs["n_steps"]:
        raise checkpoint.CheckpointError(f"its solver state is not that of t = {attrs['time']} s, step "
                                         f"{attrs['n_steps']}")
    if case.writer is not None:
        case.writer.n_snapshots = checkpoint.restore_snapshots(ckpt, case.writer.file)
    return attrs


def _resume_caveat(attrs: dict) -> str:
    """What differs between the run that wrote a checkpoint and this one, such that the result
    agrees with an uninterrupted run's to round-off only ("" when nothing does)."""
    threads, cpu = numba.get_num_threads(), checkpoint.host_cpu()
    diffs = []
    if int(attrs["numba_threads"]) != threads:
        diffs.append(f"written on {int(attrs['numba_threads'])} thread(s), resumed on {threads}")
    if str(attrs.get("cpu", cpu)) != cpu:
        diffs.append(f"written on a {attrs['cpu']} CPU, resumed on a {cpu}")
    if not diffs:
        return ""
    return "; " + ", ".join(diffs) + ": the result agrees with an uninterrupted run's to round-off, not to the bit"


def run_case(config: Config, out_dir: str | Path | None = "results/runs", progress: bool | None = None,
             path: str | Path | None = None, resume: bool = True, notify=None) -> dict:
    """Run one case to run.t_end (or the end-time rule); write its HDF5 file (unless out_dir and
    path are None).

    With an output file and run.checkpoint_every > 0 the run writes its restart file
    (:mod:`wallimpact.checkpoint`; ``<stem>.<hash>.ckpt``) beside it every run.checkpoint_every
    seconds of wall-clock time and when interrupted, and removes it once the result is in place;
    unless ``resume`` is false, a run that finds one of this case and code goes on from it
    (``notify(line)`` says so, and why one is not used; by default the lines are logged).

    Returns the summary dict (docs/hdf5-layout.md).  Raises SimulationError on a numerical
    failure and Interrupted on a signal; in either case no file is left under the output name
    (a checkpoint may be: the same call resumes from it).
    """
    notify = notify or logging.getLogger("wallimpact.run").info
    wall0, cpu0 = time.perf_counter(), time.process_time()
    run = config.run
    if path is None and out_dir is not None:
        path = output_path(config, out_dir)
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(path.parent)  # of runs killed before they could clean up
    case = _Case(config, path, progress)
    ckpt = checkpoint.checkpoint_path(path, config.hash()) if path is not None and run.checkpoint_every > 0 else None
    before = {"wall_time_s": 0.0, "cpu_time_s": 0.0, "n_resumes": 0}
    resumed_at = None
    if ckpt is not None and ckpt.exists():
        if not resume:
            ckpt.unlink(missing_ok=True)
        else:
            try:
                attrs = _resume(case, config, ckpt)
            except BaseException as exc:  # noqa: BLE001 - any failure of the restore: this case, afresh
                case.abort()
                if not isinstance(exc, Exception):  # an interrupt during the restore
                    raise
                why = str(exc) if isinstance(exc, checkpoint.CheckpointError) else f"{type(exc).__name__}: {exc}"
                notify(f"checkpoint {ckpt.name} not used ({why}); starting from t = 0")
                case = _Case(config, path, progress)  # the restore may have begun: build the case afresh
            else:
                before = {k: float(attrs[k]) for k in ("wall_time_s", "cpu_time_s")}
                before["n_resumes"] = int(attrs["n_resumes"]) + 1
                resumed_at = float(attrs["time"])
                notify(f"resuming from checkpoint {ckpt.name} at t = {resumed_at:.6g} s, step {attrs['n_steps']}"
                       f" ({before['wall_time_s']:.0f} s of wall time so far){_resume_caveat(attrs)}")
    solver, sim = case.solver, case.sim
    if ckpt is not None:
        def attrs_now() -> dict:
            return {"config_hash": config.hash(), "time": solver.time, "n_steps": solver.n_steps,
                    "numba_threads": numba.get_num_threads(), "cpu": checkpoint.host_cpu(),
                    "n_resumes": before["n_resumes"],
                    "wall_time_s": before["wall_time_s"] + time.perf_counter() - wall0,
                    "cpu_time_s": before["cpu_time_s"] + time.process_time() - cpu0,
                    "config_yaml": config.to_yaml()}
        sim.checkpointer = checkpoint.Checkpointer(ckpt, run.checkpoint_every, case.parts, attrs_now,
                                                   lambda: case.writer.file if case.writer is not None else None,
                                                   notify)
        sim.checkpointer.current = resumed_at is not None
    try:
        sim.run()
    except BaseException:
        case.abort()
        raise
    scene, probes, recorder, writer, bar = case.scene, case.probes, case.recorder, case.writer, case.bar
    diagnostics, tracker, air_log = case.diagnostics, case.tracker, case.air_log
    bar.close()
    result = recorder.result(config.probes.qs_window)
    wall_time = before["wall_time_s"] + time.perf_counter() - wall0
    cpu_time = before["cpu_time_s"] + time.process_time() - cpu0
    diag = diagnostics.values
    summary = {
        "solver": config.solver,
        "name": config.name,
        "scene": config.scene.kind,
        "angle_deg": scene.angle_deg,
        "v0": scene.v0,
        **result["summary"],
        **impact_stage_values(config.as_dict(), result["series"]["pressure_mean"], result["series"]["force_mean"]),
        "rho0_c0_v0_pa": config.fluid.rho0 * config.fluid.c0 * scene.v0 if scene.v0 is not None else None,
        solver.element_name: solver.n_elements,
        "n_steps": solver.n_steps,
        **({"n_acoustic_steps": solver.n_substeps} if getattr(solver, "split", False) else {}),
        "t_end_s": solver.time,
        "stopped_by": sim.stopped_by,
        "wall_time_s": wall_time,
        "cpu_time_s": cpu_time,
        "n_resumes": before["n_resumes"],
        **({"resumed_from_s": resumed_at} if resumed_at is not None else {}),
        "mass_relative_change": (diag["mass"][-1] - diag["mass"][0]) / diag["mass"][0],
        "max_density_error": float(max(diag["max_density_error"])),
        "escaped_mass_fraction": float(diag["escaped_mass_fraction"][-1]),
        "n_in_walls_max": int(max(diag["n_in_walls"])),
        **air_summary(tracker),
        "config_hash": config.hash(),
        "output": str(path) if path is not None else None,
    }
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
            "diagnostics": diagnostics.arrays(),
            "scene": {"decisions": "\n".join(scene.describe())},
            "geometry": solver.wall_geometry(),
        }
        if tracker is not None:
            groups["air"] = air_log.arrays(tracker)
        writer.finish(attrs, groups, snapshot_layout=solvers.get(config.solver).snapshot_layout)
        summary["file_size_bytes"] = Path(path).stat().st_size
        from .xdmf import write_xdmf
        xdmf = write_xdmf(path)
        if xdmf is None:  # no snapshots: a sidecar of an earlier run under this name no longer matches
            Path(path).with_suffix(".xdmf").unlink(missing_ok=True)
        summary["xdmf"] = str(xdmf) if xdmf is not None else None
    if ckpt is not None:
        ckpt.unlink(missing_ok=True)  # the result is in place: the restart file has served
    summary["scene_decisions"] = scene.describe()
    return summary
