"""``wallimpact plot``, ``frames`` and ``show``: reading stored cases (no solver runs)."""

from __future__ import annotations

import json

import click
import yaml

from ..config import ConfigError
from . import main
from .common import EXIT_BAD_INPUT, fail, image_path


def _case_file(path) -> None:
    """ConfigError unless ``path`` is a complete, intact case file."""
    from ..output import verify
    reason = verify(path)
    if reason:
        raise ConfigError(f"{path}: not a complete wallimpact case file: {reason}")


@main.command()
@click.argument("case_file", type=click.Path(dir_okay=False, exists=True))
@click.option("--out", "out_file", default=None, type=click.Path(dir_okay=False),
              help="Image file (default: CASE.png beside the case).")
def plot(case_file, out_file):
    """Plot a case's wall-pressure history: peak point p(t), force F(t), map p(s, t).

    Example:  wallimpact plot results/runs/quickstart_sph_a-30_v4.h5
    """
    from ..plots import plot_case
    try:
        _case_file(case_file)
        if out_file is not None:
            image_path(out_file)
        out, _ = plot_case(case_file, out_file)
    except ConfigError as exc:
        fail(str(exc), EXIT_BAD_INPUT)
    except (OSError, KeyError) as exc:
        fail(f"{case_file}: not a complete wallimpact case file ({exc})", EXIT_BAD_INPUT)
    click.echo(f"wrote {out}")


@main.command(name="frames")
@click.argument("case_files", nargs=-1, required=True, type=click.Path(dir_okay=False, exists=True))
@click.option("--times", required=True, help="Comma-separated instants [s] within the stored snapshots; the "
                                             "nearest snapshot of each is drawn.")
@click.option("--out", "out_file", default=None, type=click.Path(dir_okay=False),
              help="Image file (default: beside the first case, <case>_frames.png).")
@click.option("--animate", "animate_file", default=None, type=click.Path(dir_okay=False),
              help="Also write an animation of every snapshot (.gif with Pillow, .mp4 with ffmpeg).")
@click.option("--xlim", default=None, help="Show only x0,x1 [m], e.g. -1.5,1 around the wall.")
def frames_cmd(case_files, times, out_file, animate_file, xlim):
    """Pressure fields at chosen instants, solvers side by side (the paper's Figures 5-6).

    Example:  wallimpact frames sph.h5 vof.h5 --times 0.05,0.1,0.2
    """
    from ..frames import animate, frames, snapshot_times
    try:
        if len(case_files) > 2:
            raise ConfigError(f"CASE_FILES: {len(case_files)} files is not allowed; expected one or two")
        for f in case_files:
            _case_file(f)
        try:
            ts = [float(t) for t in times.split(",") if t.strip()]
        except ValueError:
            raise ConfigError(f"--times: {times!r} is not allowed; expected comma-separated numbers, e.g. "
                              "0.05,0.1") from None
        if not ts:
            raise ConfigError(f"--times: {times!r} is not allowed; expected at least one instant")
        for f in case_files:
            stored = snapshot_times(f)
            if len(stored) == 0:
                raise ConfigError(f"{f}: it holds no snapshots; expected a case run with --set run.snapshot_dt=...")
            step = float(min(abs(b - a) for a, b in zip(stored[:-1], stored[1:]))) if len(stored) > 1 else 0.0
            for t in ts:
                if t < stored[0] - 0.5 * step or t > stored[-1] + 0.5 * step:
                    raise ConfigError(f"--times: {t:g} is not allowed; expected instants within the snapshots of {f} "
                                      f"({stored[0]:g} to {stored[-1]:g} s)")
        out = out_file or str(case_files[0]).rsplit(".", 1)[0] + "_frames.png"
        image_path(out)
        limits = None
        if xlim:
            try:
                limits = tuple(float(v) for v in xlim.split(","))
                assert len(limits) == 2 and limits[0] < limits[1]
            except (ValueError, AssertionError):
                raise ConfigError(f"--xlim: {xlim!r} is not allowed; expected x0,x1 with x0 < x1, e.g. -1.5,1") \
                    from None
        path, _ = frames(list(case_files), ts, out, xlim=limits)
    except ConfigError as exc:
        fail(str(exc), EXIT_BAD_INPUT)
    except (KeyError, OSError) as exc:
        fail(str(exc).strip("'\""), EXIT_BAD_INPUT)
    click.echo(f"wrote {path}")
    if animate_file:
        try:
            anim = animate(list(case_files), animate_file)
        except RuntimeError as exc:
            click.echo(f"animation skipped: {exc}", err=True)
        else:
            click.echo(f"wrote {anim}")


def _checkpoint_state(path) -> dict:
    """Where the run of a checkpoint stands: its case, time, t_end, step, wall time so far, and
    whether this code can resume it (``why_not`` otherwise)."""
    from .. import checkpoint
    from ..config import resolve
    attrs = checkpoint.read_attrs(path)
    fingerprint = checkpoint.code_fingerprint()
    usable = attrs.get("code_fingerprint") == fingerprint
    why = "" if usable else (f"written by other code (wallimpact {attrs.get('wallimpact_version')}, fingerprint "
                             f"{attrs.get('code_fingerprint')}; this code {fingerprint})")
    try:
        config = resolve(yaml.safe_load(attrs.get("config_yaml", "")) or {})
        what = f"{config.solver} on {config.name}"
        if config.scene.kind == "wall_impact":
            what += f" (angle {config.scene.angle_deg:+g} deg, v0 {config.scene.v0:g} m/s)"
        t_end = config.run.t_end
    except Exception:  # noqa: BLE001 - a checkpoint of another version's schema: say what is known
        what, t_end = "a case", float("nan")
    keep = {k: v for k, v in attrs.items() if k not in ("config_yaml", "status")}
    return {"what": what, "t_end": t_end, "usable": usable, "why_not": why, **keep}


def _show_checkpoint(path, as_json) -> None:
    """``show`` of a checkpoint: its case, time, step, wall time so far, and whether it is usable."""
    from .. import checkpoint
    from ..files import plain
    try:
        st = _checkpoint_state(path)
    except checkpoint.CheckpointError as exc:
        fail(f"{path}: not a usable checkpoint: {exc}", EXIT_BAD_INPUT, as_json)
    if as_json:
        click.echo(json.dumps({"status": "checkpoint", **plain(st)}))
        return
    click.echo(f"{path}: checkpoint of {st['what']}, config hash {st.get('config_hash')}")
    click.echo(f"at t = {float(st['time']):.6g} s of {st['t_end']:g} s, step {int(st['n_steps'])}, "
               f"{float(st['wall_time_s']):.0f} s of wall time so far ({int(st['n_resumes'])} resume(s)), "
               f"written on {int(st['numba_threads'])} thread(s)")
    click.echo("this code can go on from it: the command that started the run resumes it" if st["usable"]
               else f"not usable by this code: {st['why_not']}")


def _show_folder(folder, as_json) -> None:
    """``show`` of a sweep's or study's folder (or its cases/): which cases are complete, damaged,
    in progress (their checkpoints: where each stands) and, from the last run's status, failed."""
    from pathlib import Path

    from .. import checkpoint
    from ..files import plain
    from ..output import verify
    root = Path(folder)
    cases = root / "cases" if (root / "cases").is_dir() else root
    complete, damaged, running, bad = [], {}, [], {}
    for path in sorted(cases.glob("*.h5")):
        reason = verify(path)
        if reason:
            damaged[path.stem] = reason
        else:
            complete.append(path.stem)
    for path in sorted(cases.glob(f"*{checkpoint.SUFFIX}")):
        try:
            st = _checkpoint_state(path)
        except checkpoint.CheckpointError as exc:
            bad[path.name] = str(exc)
            continue
        running.append({"checkpoint": path.name, **st})
    status = {}
    for where in (root / "sweep_status.json", cases.parent / "sweep_status.json"):
        if where.is_file():
            try:
                status = json.loads(where.read_text())
            except (OSError, ValueError):
                status = {}
            break
    failed = status.get("failed", {}) if isinstance(status.get("failed"), dict) else {}
    failed = {k: v for k, v in failed.items() if k not in complete}
    if as_json:
        click.echo(json.dumps(plain({"status": "folder", "folder": str(root), "complete": complete,
                                     "damaged": damaged, "in_progress": running, "unreadable_checkpoints": bad,
                                     "failed_last_run": failed, "n_cases_last_run": status.get("n_cases")})))
        return
    click.echo(f"{root}: {len(complete)} case file(s) complete, {len(damaged)} damaged, {len(running)} case(s) "
               "in progress")
    if status.get("n_cases"):
        click.echo(f"  its last run (sweep_status.json): {status.get('n_complete', '?')} of {status['n_cases']} "
                   f"cases complete, {len(failed)} failed")
    for name, reason in damaged.items():
        click.echo(f"  damaged     {name}: {reason}")
    for st in running:
        frac = float(st["time"]) / st["t_end"] if st["t_end"] == st["t_end"] and st["t_end"] > 0 else float("nan")
        click.echo(f"  in progress {st['checkpoint']}: t = {float(st['time']):.4g} of {st['t_end']:g} s "
                   f"({100 * frac:.0f}%), step {int(st['n_steps'])}, {float(st['wall_time_s']):.0f} s of wall time "
                   "so far"
                   + ("" if st["usable"] else f"; not usable by this code: {st['why_not']}"))
    for name, why in bad.items():
        click.echo(f"  unreadable  {name}: {why}")
    for name, error in failed.items():
        click.echo(f"  failed      {name}: {error}")


@main.command()
@click.argument("case_file", type=click.Path(exists=True))
@click.option("--json", "as_json", is_flag=True, help="Print the stored summary as one JSON object.")
def show(case_file, as_json):
    """Print a stored case's summary again (and whether the file is intact); of a checkpoint
    (<case>.<hash>.ckpt), where its run stands and whether this code can resume it; of a sweep's or
    study's folder, which cases are complete, damaged, in progress (where each stands) or failed.

    Example:  wallimpact show results/runs/quickstart_sph_a-30_v4.h5
    """
    import os

    import h5py

    if os.path.isdir(case_file):
        _show_folder(case_file, as_json)
        return
    if str(case_file).endswith(".ckpt"):
        _show_checkpoint(case_file, as_json)
        return

    from ..air_report import fill_first_pocket
    from ..files import plain, read_attrs
    from ..output import verify
    from ..peaks import sensor_values
    from .run import format_summary
    reason = verify(case_file)
    try:
        with h5py.File(case_file, "r") as f:
            attrs = read_attrs(f)
            if not reason:
                attrs.update(sensor_values(f))
                fill_first_pocket(f, attrs)
    except (OSError, KeyError, ValueError) as exc:
        fail(f"{case_file}: not a wallimpact case file ({type(exc).__name__})", EXIT_BAD_INPUT)
    if reason:
        fail(f"{case_file}: not a complete wallimpact case file: {reason}", EXIT_BAD_INPUT, as_json)
    attrs.pop("config_yaml", None)
    attrs.setdefault("output", case_file)
    if as_json:
        click.echo(json.dumps({"status": "complete", **plain(attrs)}))
        return
    click.echo(f"{case_file}: complete, datasets intact; wallimpact {attrs.get('wallimpact_version', '?')}, "
               f"config hash {attrs.get('config_hash', '?')}")
    click.echo(format_summary(attrs))
