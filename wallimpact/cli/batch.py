"""``wallimpact sweep``, ``study`` and ``report``: batches of cases, resumable, and their reports."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .. import interrupts
from ..config import ConfigError, load_yaml
from ..paper import DEFAULT_READING, READINGS
from ..peaks import DEFAULT_DEFINITION, DEFINITIONS
from . import main
from .common import (
    EXIT_BAD_INPUT,
    FIDELITY_OPTION,
    NO_CHECKS_OPTION,
    ONLY_OPTION,
    QUIET_OPTION,
    SET_OPTION,
    fail,
    note,
    overrides_of,
    writable_dir,
)

DEFINITION_OPTION = click.option("--definition", default=DEFAULT_DEFINITION, show_default=True,
                                 type=click.Choice(list(DEFINITIONS)),
                                 help="Peak (sensor model) compared with the paper.")
READING_OPTION = click.option("--reading", default=DEFAULT_READING, show_default=True,
                              type=click.Choice(list(READINGS)),
                              help="How the paper's angle axis is read in Figure 7 and the agreement tables "
                                   "(both readings are in sensor_definitions.csv).")
UNCERTAINTY_OPTION = click.option("--uncertainty", type=click.Path(dir_okay=False), multiple=True,
                                  help="A study's gci.csv: each case's numerical uncertainty (GCI) from its nearest "
                                       "study scene, drawn as error bars; repeat it to use several studies (at equal "
                                       "distance the later file's scene wins).")


def _batch_options(f):
    for option in reversed([
        click.argument("config_file", metavar="CONFIG", type=click.Path(dir_okay=False)),
        click.option("--out", "out_dir", default="results", show_default=True, type=click.Path(file_okay=False),
                     help="Results root: cases go to OUT/<name>/cases/<id>.h5."),
        click.option("--jobs", type=int, default=None, help="Cases run at once (default: the number of cores)."),
        click.option("--force", is_flag=True, help="Rerun every case, complete or not, and replace the report."),
        click.option("--executor", type=click.Choice(["local", "dask"]), default="local", show_default=True,
                     help="local worker processes, or a Dask cluster (docs/clusters.md)."),
        click.option("--scheduler", default=None, help="Dask scheduler address (with --executor dask)."),
        SET_OPTION, click.option("--no-report", is_flag=True, help="Run the cases only; no report."),
        FIDELITY_OPTION, ONLY_OPTION, NO_CHECKS_OPTION, QUIET_OPTION,
    ]):
        f = option(f)
    return f


def _run_batch(kind, runner, report, config_file, out_dir, jobs, force, executor, scheduler, sets, no_report,
               fidelity, only, no_checks):
    """The body of ``sweep`` and ``study``: validate, run the cases (resumable), report, exit status."""
    try:
        if jobs is not None and jobs < 1:
            raise ConfigError(f"--jobs: {jobs} is not allowed; expected an integer >= 1")
        tree = load_yaml(config_file, label="CONFIG")
        with interrupts.deferred():
            status = runner(tree, out=out_dir, jobs=jobs, force=force, executor=executor, scheduler=scheduler,
                            overrides=overrides_of(sets, fidelity), echo=note, only=tuple(only), checks=not no_checks)
    except ConfigError as exc:
        fail(str(exc), EXIT_BAD_INPUT)
    except interrupts.Interrupted as exc:
        done = getattr(exc, "status", None)
        counted = f"{done['n_complete']} of {done['n_cases']} cases complete" if done else "complete cases are kept"
        fail(f"{kind} interrupted ({interrupts.signal_name(exc.signum)}): {counted}; run the same command again to "
             "resume", exc.exit_code)
    if status["n_complete"] and not no_report:
        report(status["root"])
    not_run = f", {status['n_not_run']} not selected" if status.get("n_not_run") else ""
    click.echo(f"{kind} {status['name']}: {status['n_complete']} of {status['n_cases']} cases complete, "
               f"{status['n_failed']} failed{not_run}; results in {status['root']}")
    sys.exit(0 if status["n_failed"] == 0 else 1)


@main.command()
@_batch_options
@DEFINITION_OPTION
@READING_OPTION
@UNCERTAINTY_OPTION
def sweep(config_file, out_dir, jobs, force, executor, scheduler, sets, no_report, fidelity, only, no_checks,
          definition, reading, uncertainty):
    """Run every case of a config's sweep: section (resumable), then the report.

    A second sweep into the same folder is refused while the first runs; Ctrl-C stops the sweep
    and its workers, keeping every complete case.

    Example:  wallimpact sweep configs/table1.yaml --jobs 2
    """
    from ..report import make_report, read_gci
    from ..sweep import run_sweep
    try:  # before any case runs
        for u in uncertainty:
            read_gci(u)
    except ConfigError as exc:
        fail(str(exc), EXIT_BAD_INPUT)
    _run_batch("sweep", run_sweep,
               lambda root: make_report(root, definition=definition, echo=click.echo, uncertainty=uncertainty,
                                        reading=reading, force=force),
               config_file, out_dir, jobs, force, executor, scheduler, sets, no_report, fidelity, only, no_checks)


@main.command()
@_batch_options
def study(config_file, out_dir, jobs, force, executor, scheduler, sets, no_report, fidelity, only, no_checks):
    """Measure the speed-accuracy trade: one numerical choice varied at a time (resumable),
    then the study report (tables, GCI, Pareto and convergence plots).

    Example:  wallimpact study configs/tradeoff.yaml --jobs 2
    """
    from ..study import run_study, study_report
    _run_batch("study", run_study, lambda root: study_report(root, echo=click.echo),
               config_file, out_dir, jobs, force, executor, scheduler, sets, no_report, fidelity, only, no_checks)


@main.command()
@click.argument("root", type=click.Path(file_okay=False, exists=True))
@DEFINITION_OPTION
@READING_OPTION
@UNCERTAINTY_OPTION
@click.option("--force", is_flag=True, help="Replace a report made from other cases (default: write beside it).")
def report(root, definition, reading, uncertainty, force):
    """Regenerate a sweep's (or a study's) tables and figures from its HDF5 files.

    Example:  wallimpact report results/table1 --uncertainty results/impact_stage/gci.csv
    """
    from ..report import make_report, read_gci
    from ..study import PLAN_FILE, study_report
    try:
        for u in uncertainty:
            read_gci(u)
        if (Path(root) / PLAN_FILE).exists():
            study_report(root, echo=click.echo)
        else:
            make_report(root, definition=definition, echo=click.echo, uncertainty=uncertainty, reading=reading,
                        force=force)
    except (FileNotFoundError, ConfigError) as exc:
        fail(str(exc), EXIT_BAD_INPUT)


@main.command()
@click.argument("base", type=click.Path(file_okay=False, exists=True))
@click.argument("other", type=click.Path(file_okay=False, exists=True))
@click.option("--out", "out_file", default=None, type=click.Path(dir_okay=False),
              help="CSV file (default: OTHER/compare_with_<BASE's name>.csv).")
@click.option("--spread", "spreads", multiple=True, type=click.Path(file_okay=False, exists=True),
              help="A reported sweep of BASE's method with one setting moved (repeatable; e.g. "
                   "results/vof_paper_cfl045): the cases it has are also counted within max(GCI, 2%, "
                   "|spread / BASE - 1|).")
def compare(base, other, out_file, spreads):
    """Two reported sweeps case by case: OTHER / BASE for every peak definition, the impulse and
    the peak force, per case and as medians per solver and v0 (from their table1_long.csv).

    Example:  wallimpact compare results/table1 results/table1_air
    """
    from ..compare import check_comparison, format_comparison, write_comparison
    try:
        out = Path(out_file) if out_file else Path(other) / f"compare_with_{Path(base).resolve().name}.csv"
        if out.suffix.lower() != ".csv":
            raise ConfigError(f"--out: {str(out)!r} is not allowed; expected a file ending in .csv")
        table, summary = check_comparison(base, other, spreads)  # every input checked before anything is written
        writable_dir(out.parent if str(out.parent) else ".", "--out")
        click.echo(format_comparison(write_comparison(table, summary, out)))
    except (FileNotFoundError, ValueError, ConfigError) as exc:
        fail(str(exc), EXIT_BAD_INPUT)
