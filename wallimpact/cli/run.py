"""``wallimpact run``: one case, end to end, with its cost estimated before it starts."""

from __future__ import annotations

import json
import logging
import sys

import click

from .. import __version__, interrupts, solvers
from ..config import ConfigError
from ..errors import SimulationError
from . import main
from .common import (
    EXIT_BAD_INPUT,
    EXIT_NUMERICAL,
    FIDELITY_OPTION,
    NO_CHECKS_OPTION,
    QUIET_OPTION,
    SET_OPTION,
    build_config,
    fail,
    note,
    quiet,
    writable_dir,
)


@main.command()
@click.option("--config", "config_file", type=click.Path(dir_okay=False), help="YAML config file.")
@click.option("--solver", type=click.Choice(list(solvers.NAMES)), help="Solver (overrides the config).")
@click.option("--angle", type=float, help="Wall angle from the vertical [deg], scene.angle_deg.")
@click.option("--v0", type=float, help="Impact velocity [m/s], scene.v0.")
@SET_OPTION
@click.option("--out", "out_dir", default="results/runs", show_default=True, type=click.Path(file_okay=False),
              help="Directory of the HDF5 output.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of the text summary.")
@click.option("--threads", type=int, default=None, help="Numba threads (default: all cores).")
@FIDELITY_OPTION
@NO_CHECKS_OPTION
@click.option("--force", is_flag=True, help="The same as --no-checks.")
@click.option("--fresh", is_flag=True, help="Start from t = 0 even where a checkpoint of this case exists "
              "(and remove it).")
@QUIET_OPTION
def run(config_file, solver, angle, v0, sets, out_dir, as_json, threads, fidelity, no_checks, force, fresh):
    """Run one case and write its wall-pressure history to HDF5.

    The cost (steps, elements, time, memory) is printed before the run starts; Ctrl-C stops it
    between two steps and writes no result, only the case's checkpoint (<case>.<hash>.ckpt beside
    where its result goes; also written every run.checkpoint_every seconds): the same command
    goes on from it.

    Example:  wallimpact run --angle -30 --v0 4 --fidelity fast
    """
    from ..estimate import check, describe, estimate
    from ..runner import choose_output, run_case
    from ..scene import build as build_scene

    try:
        tree, config = build_config(config_file, sets, fidelity, solver=solver, angle=angle, v0=v0)
        scene = build_scene(config)
        if threads is not None:
            import numba
            if not 1 <= threads <= numba.config.NUMBA_NUM_THREADS:
                raise ConfigError(f"--threads: {threads} is not allowed; expected 1..{numba.config.NUMBA_NUM_THREADS}")
            numba.set_num_threads(threads)
        est = estimate(config, scene, threads)
        if not (no_checks or force):
            check(config, scene, est)
        out = writable_dir(out_dir)
    except ConfigError as exc:
        fail(str(exc), EXIT_BAD_INPUT, as_json)
    path, why = choose_output(config, out)
    log = logging.getLogger("wallimpact.run")
    for line in scene.describe():
        log.info("scene: %s", line)
    if not as_json:
        for key in ("sweep", "study"):
            if key in tree:
                click.echo(f"warning: the config's {key}: section is not run by `wallimpact run`, only its base case;"
                           f" `wallimpact {key} {config_file}` runs it", err=True)
        sc = config.scene
        what = f"angle {sc.angle_deg:+g} deg, v0 {sc.v0:g} m/s" if sc.kind == "wall_impact" else "custom scene"
        fid = f", fidelity {config.as_dict()['fidelity']}" if config.as_dict()["fidelity"] != "custom" else ""
        note(f"wallimpact {__version__}: {config.solver} on {config.name} ({what}{fid}), t_end {config.run.t_end:g} s")
        for line in config.notes:
            note(f"  config: {line}")
        note(f"  cost: {describe(est, threads)}")
        if est["seconds"] > 600 and config.as_dict()["fidelity"] in ("custom", "paper"):
            note("  (for a quick look: --fidelity fast, or a coarser --set "
                 f"{solvers.get(config.solver).resolution_key}=...)")
        for line in scene.describe():  # what the scene builder sized, and why
            note(f"  scene: {line}")
        if why:
            note(f"  output: {why}")
    progress = None if not quiet() else False
    with interrupts.deferred():
        try:
            summary = run_case(config, out_dir=None, path=path, progress=progress, resume=not fresh,
                               notify=lambda line: note(f"  {line}"))
        except SimulationError as exc:
            fail(str(exc), EXIT_NUMERICAL, as_json, time_s=exc.time, step=exc.step)
        except interrupts.Interrupted as exc:
            where = f" at t = {exc.time:.6g} s, step {exc.step}" if exc.time is not None else ""
            kept = (f"; no result written; checkpoint {exc.checkpoint}: the same command goes on from it"
                    if exc.checkpoint is not None else "; nothing written")
            fail(f"interrupted ({interrupts.signal_name(exc.signum)}){where}{kept}", exc.exit_code, as_json,
                 time_s=exc.time, step=exc.step)
    if as_json:
        click.echo(json.dumps({"status": "complete", **summary}, default=str))
    else:
        click.echo(format_summary(summary))
    sys.exit(0)


def format_summary(s: dict) -> str:
    """The text summary of a case (``run`` and ``show``)."""
    n_key = solvers.get(s["solver"]).element_name
    where = "from its foot" if s.get("scene", "wall_impact") == "wall_impact" else "along the probe segments"
    lines = [
        f"peak wall pressure     {s['peak_pressure_pa']:12.1f} Pa  at t = {s['peak_time_s']:.5f} s, "
        f"{s['peak_position_m']:.3f} m along the wall {where}",
        f"quasi-static peak      {s['quasi_static_peak_pa']:12.1f} Pa  at t = {s['quasi_static_peak_time_s']:.4f} s, "
        f"{s['quasi_static_peak_position_m']:.3f} m",
    ]
    if not s.get("quasi_static_window_covers_record", True):
        lines.append("                       (probes.qs_window is longer than the record: the median of the whole "
                     "record)")
    if s.get("impact_stage_pa") is not None and s.get("impact_stage_pa") == s.get("impact_stage_pa"):
        lines.append(f"impact-stage peak      {s['impact_stage_pa']:12.1f} Pa  (window centred at "
                     f"t = {s['impact_stage_time_s']:.4f} s; first contact at {s['contact_time_s']:.4f} s)")
    lines += [
        f"peak wall force        {s['peak_force_n_per_m']:12.1f} N/m at t = {s['peak_force_time_s']:.5f} s",
        f"impulse                {s['impulse_n_s_per_m']:12.2f} N s/m",
    ]
    if s.get("rho0_c0_v0_pa"):
        lines.append(f"rho0 c0 v0 (reference) {s['rho0_c0_v0_pa']:12.1f} Pa")
    if s.get("air_model") == "adiabatic":
        if s.get("air_pockets_sealed"):
            lines.append(f"trapped air            {s['air_first_pocket_max_pa']:12.1f} Pa  the first pocket's "
                         f"largest pressure (gauge; sealed at t = {s['air_first_sealed_s']:.4f} s); "
                         f"{s['air_pockets_sealed']} pocket(s) sealed, the largest of any "
                         f"{s['air_max_pressure_pa']:.1f} Pa")
        else:
            lines.append("trapped air            none sealed")
    lines += [
        f"{n_key.replace('n_', '')}: {s[n_key]}, steps: {s['n_steps']}"
        + (f" ({s['n_acoustic_steps']} acoustic)" if "n_acoustic_steps" in s else "")
        + f", wall time {s['wall_time_s']:.1f} s, "
        f"stopped by {s.get('stopped_by', 'run.t_end')} at t = {s.get('t_end_s', float('nan')):.4g} s",
        f"mass change {s['mass_relative_change']:.1e}, max |rho/rho0-1| {s['max_density_error']:.2e}",
    ]
    if s.get("output"):
        size = s.get("file_size_bytes", 0) / 1e6
        lines.append(f"output: {s['output']} ({size:.1f} MB)")
    return "\n".join(lines)
