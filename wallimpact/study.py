"""The speed-accuracy study (``wallimpact study configs/tradeoff.yaml``).

A study config is an ordinary config (the *base*: scene, fluid, solvers' settings, or a
``fidelity`` preset) plus a ``study:`` section::

    study:
      solvers: [sph, vof]
      scenes:                      # scene keys of each study scene
        - {angle_deg: 45, v0: 2}
        - {angle_deg: -45, v0: 6}
      refine:                      # the resolution ladder of each solver (three levels or more)
        sph.d0: [0.04, 0.02, 0.01]
        vof.dx: [0.04, 0.02, 0.01]
      vary:                        # one numerical choice at a time, around the base
        fluid.c0: [60, 240]
        sph.cfl: [0.125]
        scene.gap: [0.01, 0.04]
        scene.length: [2.0]
        fidelity: [smoke]          # a preset, for every solver
        vof.fidelity: [paper]      # a preset for one solver only (<solver>.fidelity)
      replicas:                    # optional: every ladder level rerun with one setting moved
        sph.cfl: [0.24, 0.26]

For every scene and solver it runs the base, each level of that solver's ladder, and each
variation (a key of the other solver's section is not varied for this one).  With
``replicas`` (one key of a solver's section, not its ladder's) each ladder level is also run
at each of the key's values (a value equal to the level's own adds nothing): an ensemble per
level, for a quantity so sensitive to small perturbations (a pocket breaking into bubbles) that
one run per level is one sample of it; the GCI table then also gives each level's mean and
spread and the GCI of the means (:func:`gci_table`).  Cases that resolve to the same config are
run once.  The *reference* of a scene and solver is its
finest ladder level, the most accurate run of that scene; every run's error is measured
against it.  Where the paper preset ran for a scene and solver, every run of it also has
its error against that paper-resolution result (``err_vs_paper_*``), and the summary names
the cheapest preset within 5% of it on every scene (:func:`preset_choice`).  Cases are
stored and resumed as a sweep's are (``<out>/<name>/cases``).

The report (:func:`study_report`, from the HDF5 files alone) writes under ``<out>/<name>``:
``study.csv`` (one row a run: settings, cost, values, errors), ``gci.csv`` (the Grid
Convergence Index of each quantity from each three consecutive ladder levels, see
:mod:`wallimpact.uncertainty`), ``pareto_<solver>.png`` (error against wall time),
``convergence_<solver>.png`` (each quantity against the resolution, with the observed
order), ``end_time_rule.csv`` (what the end-time rule would have saved and changed),
``qs_windows.csv`` (the quasi-static peak of every run for time windows of 5-80 ms against
the paper's Table 1: the sensor question's time window), ``impact_windows.csv`` (the
impact-stage peak of every run for averaging times of 0.1-0.8 h0/v0), ``velocity_scaling.csv``
(per setting and angle, the exponent b of p ~ v0^b of every quantity, beside the paper's) and
``study_summary.json``.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import yaml

from . import solvers
from .air_report import fill_first_pocket
from .config import SOLVERS, ConfigError, _set_dotted, resolve
from .end_time import evaluate_end_time_rule, rule_summary
from .files import read_attrs, save_figure, write_csv, write_json, write_text
from .paper import paper_lookup
from .peaks import quasi_static_peak, sensor_values
from .sweep import Case, run_cases, select_cases
from .uncertainty import gci

QUANTITIES = {  # summary key -> short name used in the tables
    "peak_pressure_pa": "peak_pressure",
    "quasi_static_peak_pa": "quasi_static_peak",
    "qs_scaled_pa": "quasi_static_scaled",  # peaks.DEFINITIONS["quasi_static_scaled"], from the series
    "impact_stage_pa": "impact_stage",  # peaks.DEFINITIONS["impact_stage"], from the series
    "peak_force_n_per_m": "peak_force",
    "impulse_n_s_per_m": "impulse",
    "air_first_pocket_max_pa": "pocket_pressure",  # with air: the first pocket's largest gauge pressure
}
SHORT_KEYS = {"sph.d0": "d0", "vof.dx": "dx", "fluid.c0": "c0", "sph.cfl": "cfl", "vof.cfl": "cfl",
              "scene.gap": "gap", "scene.length": "L", "run.t_end": "tend", "fidelity": "preset"}
PLAN_FILE = "study_plan.json"


@dataclass(frozen=True)
class Run:
    """One row of the study: a case seen as (solver, scene, what was varied)."""

    case: str
    solver: str
    scene: str
    angle_deg: float
    v0: float
    group: str  # "base", "refine", "replica" or the varied key
    key: str  # the varied config key ("" for the base; a replica's ladder key)
    value: float | str | None  # a replica's ladder level
    preset: str = ""  # the fidelity preset the case is (the base's own, or the varied one); "" if none
    replica: str = ""  # a replica's moved setting (e.g. "cfl-0.24"); "" for the other rows


def _label(key: str, value) -> str:
    short = SHORT_KEYS.get(key, key.split(".")[-1])
    text = f"{value:g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)
    return f"{short}-{text}"


def _scene_label(angle: float, v0: float) -> str:
    return f"a{angle:+g}_v{v0:g}"


def _check_list(key: str, values) -> list:
    if not isinstance(values, list) or not values:
        raise ConfigError(f"{key}: {values!r} is not allowed; expected a non-empty list")
    return values


def expand_study(tree: dict, overrides: dict | None = None) -> tuple[str, list[Case], list[Run]]:
    """The study's name, its distinct cases and its rows (validated; errors name the key)."""
    tree = copy.deepcopy(tree)
    study = tree.pop("study", None)
    if not isinstance(study, dict):
        raise ConfigError(f"study: {study!r} is not allowed; expected a mapping with solvers, scenes, refine, vary")
    unknown = set(study) - {"solvers", "scenes", "refine", "vary", "replicas"}
    if unknown:
        k = sorted(unknown)[0]
        raise ConfigError(f"study.{k}: is not a study key; allowed: solvers, scenes, refine, vary, replicas")
    solvers = _check_list("study.solvers", study.get("solvers", list(SOLVERS)))
    for s in solvers:
        if s not in SOLVERS:
            raise ConfigError(f"study.solvers: {s!r} is not allowed; expected one of {', '.join(SOLVERS)}")
    scenes = _check_list("study.scenes", study.get("scenes"))
    refine = study.get("refine") or {}
    if not isinstance(refine, dict):
        raise ConfigError(f"study.refine: {refine!r} is not allowed; expected a mapping like {{sph.d0: [...]}}")
    ladders = {}
    for key, values in refine.items():
        solver = key.split(".")[0]
        if solver not in SOLVERS:
            raise ConfigError(f"study.refine.{key}: is not allowed; expected a key of the sph or vof section")
        values = _check_list(f"study.refine.{key}", values)
        if len(values) < 3:
            raise ConfigError(f"study.refine.{key}: {values!r} is not allowed; expected at least three levels "
                              "(the Grid Convergence Index needs three)")
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in values):
            raise ConfigError(f"study.refine.{key}: {values!r} is not allowed; expected positive numbers")
        ladders[solver] = (key, sorted({float(v) for v in values}, reverse=True))
    vary = study.get("vary") or {}
    if not isinstance(vary, dict):
        raise ConfigError(f"study.vary: {vary!r} is not allowed; expected a mapping of config keys to lists")
    for key, values in vary.items():
        _check_list(f"study.vary.{key}", values)
    replicas = _replica_keys(study.get("replicas") or {}, ladders)

    base = resolve(tree, overrides)
    name = base.name
    base_preset = base.as_dict().get("fidelity", "custom")
    base_preset = "" if base_preset == "custom" else str(base_preset)
    raw = copy.deepcopy(tree)
    for k, v in (overrides or {}).items():
        if k != "fidelity":
            _set_dotted(raw, k, v)
    cases: dict[str, Case] = {}
    by_hash: dict[str, str] = {}
    rows: list[Run] = []

    def add(cfg_tree: dict, solver: str, scene: str, angle: float, v0: float, group: str, key: str, value,
            where: str, preset: str = "", replica: str = "", unless: str = "") -> str:
        """Add the row (and its case, unless an equal config has one); return the case id.  A row
        whose case would be ``unless`` is not added (a replica at its ladder level's own setting)."""
        try:
            cfg = resolve(cfg_tree)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        h = cfg.hash()
        if unless and by_hash.get(h) == unless:
            return unless
        if h not in by_hash:
            cid = f"{solver}_{scene}_{'base' if group == 'base' else _label(key, value)}"
            cid += f"_{replica}" if replica else ""
            cid = "".join(c if c.isalnum() or c in "_.+-" else "-" for c in cid)
            while cid in cases:
                cid += "x"
            by_hash[h] = cid
            cases[cid] = Case(cid, {"solver": solver, "scene": scene, key or "base": value}, cfg)
        rows.append(Run(by_hash[h], solver, scene, angle, v0, group, key, value, preset, replica))
        return by_hash[h]

    for i, sc in enumerate(scenes):
        if not isinstance(sc, dict):
            raise ConfigError(f"study.scenes[{i}]: {sc!r} is not allowed; expected a mapping of scene keys")
        for solver in solvers:
            t = base.as_dict()
            t["solver"] = solver
            for k, v in sc.items():
                _set_dotted(t, f"scene.{k}", v)
            try:
                cfg0 = resolve(t)
            except ConfigError as exc:
                raise ConfigError(f"study.scenes[{i}]: {exc}") from None
            angle, v0 = cfg0.scene.angle_deg, cfg0.scene.v0
            label = _scene_label(angle, v0)
            add(t, solver, label, angle, v0, "base", "", None, f"study.scenes[{i}]", base_preset)
            if solver in ladders:
                key, values = ladders[solver]
                for v in values:
                    tt = copy.deepcopy(t)
                    _set_dotted(tt, key, v)
                    _align_probes(tt, solver, key, v)
                    level = add(tt, solver, label, angle, v0, "refine", key, v, f"study.refine.{key}")
                    if solver in replicas:
                        rkey, rvalues = replicas[solver]
                        for rv in rvalues:
                            tr = copy.deepcopy(tt)
                            _set_dotted(tr, rkey, rv)
                            add(tr, solver, label, angle, v0, "replica", key, v, f"study.replicas.{rkey}",
                                replica=_label(rkey, rv), unless=level)
            for key, values in vary.items():
                section = key.split(".")[0]
                if section in SOLVERS and section != solver:
                    continue
                preset = key == "fidelity" or key == f"{solver}.fidelity"
                for v in values:
                    if preset:
                        # a preset: applied to the file as written (its explicit keys still win)
                        tt = copy.deepcopy(raw)
                        tt.update(fidelity=v, solver=solver)
                        for k, val in sc.items():
                            _set_dotted(tt, f"scene.{k}", val)
                    else:
                        tt = copy.deepcopy(t)
                        _set_dotted(tt, key, v)
                    row_key = "fidelity" if preset else key  # one preset group for both spellings
                    add(tt, solver, label, angle, v0, row_key, row_key, v, f"study.vary.{key}",
                        str(v) if preset else "")
    return name, list(cases.values()), rows


def _replica_keys(replicas, ladders: dict) -> dict:
    """study.replicas validated: solver -> (key, values), one key of a solver's own section that
    has a ladder, not the ladder's key."""
    if not isinstance(replicas, dict):
        raise ConfigError(f"study.replicas: {replicas!r} is not allowed; expected a mapping like "
                          "{sph.cfl: [0.24, 0.26]}")
    out = {}
    for key, values in replicas.items():
        solver = str(key).split(".")[0]
        if solver not in SOLVERS or "." not in str(key):
            raise ConfigError(f"study.replicas.{key}: is not allowed; expected a key of the sph or vof section")
        if solver not in ladders:
            raise ConfigError(f"study.replicas.{key}: is not allowed; the {solver} solver has no study.refine ladder "
                              "to replicate")
        if key == ladders[solver][0]:
            raise ConfigError(f"study.replicas.{key}: is not allowed; it is the ladder's own key")
        if solver in out:
            raise ConfigError(f"study.replicas.{key}: is not allowed; one replica key per solver "
                              f"({out[solver][0]} is given)")
        out[solver] = (key, _check_list(f"study.replicas.{key}", values))
    return out


def _align_probes(tree: dict, solver: str, key: str, value: float):
    """Probe points may be no farther apart than a solver allows (SPH: d0): refine them with
    the resolution."""
    spec = solvers.get(solver)
    if key != spec.resolution_key:
        return
    limit = spec.max_probe_spacing(tree)
    spacing = tree.get("probes", {}).get("spacing")
    if limit is not None and spacing is not None and spacing > limit:
        tree["probes"]["spacing"] = limit


def run_study(tree: dict, out: str | Path = "results", jobs: int | None = None, force: bool = False,
              executor: str = "local", scheduler: str | None = None, overrides: dict | None = None,
              progress: bool | None = None, echo=print, only: tuple[str, ...] = (), checks: bool = True) -> dict:
    """Run every case of the study that is not complete (or only those whose id matches one of
    the glob patterns ``only``: the plan, and so the report, is still the whole study's);
    write the plan beside the cases."""
    name, cases, rows = expand_study(tree, overrides)
    select_cases(cases, only)  # a pattern matching nothing is refused before anything is written

    def write_plan(root: Path):
        write_text(root / PLAN_FILE, json.dumps({"name": name, "rows": [r.__dict__ for r in rows]}, indent=1) + "\n")
    return run_cases(name, cases, out=out, jobs=jobs, force=force, executor=executor, scheduler=scheduler,
                     progress=progress, echo=echo, kind="study", only=only, checks=checks, prepare=write_plan)


# --- the report ---------------------------------------------------------------------------
def _case_attrs(path: Path) -> dict | None:
    """A complete case's summary attributes plus its sensor-model peaks (None if incomplete)."""
    try:
        with h5py.File(path, "r") as f:
            attrs = read_attrs(f)
            if attrs.get("status") != "complete":
                return None
            attrs.update(sensor_values(f))
            fill_first_pocket(f, attrs)
    except (OSError, KeyError):
        return None
    return attrs


def load_study(root: str | Path) -> pd.DataFrame:
    """The study's rows joined with their cases' summaries (rows whose case is not complete
    are kept, with NaN values, so a partial study reports what it has)."""
    root = Path(root)
    plan = json.loads((root / PLAN_FILE).read_text())
    cols = ["wall_time_s", "cpu_time_s", "n_steps", "n_particles", "n_cells", "t_end_s", *QUANTITIES,
            "max_density_error", "mass_relative_change"]
    cache: dict[str, dict | None] = {}
    rows = []
    for r in plan["rows"]:
        if r["case"] not in cache:
            cache[r["case"]] = _case_attrs(root / "cases" / f"{r['case']}.h5")
        a = cache[r["case"]] or {}
        row = dict(r)
        if "preset" not in row:  # a plan written before rows named their preset: the varied ones only
            row["preset"] = str(r["value"]) if r["group"] == "fidelity" else ""
        row.setdefault("replica", "")  # a plan written before replicas
        row["complete"] = bool(a)
        for c in cols:
            row[c] = a.get(c, np.nan)
        row["air_model"] = str(a.get("air_model", "none"))  # files written before the air model: none
        row["elements"] = row[solvers.get(r["solver"]).element_name]
        rows.append(row)
    df = pd.DataFrame(rows)
    df["setting"] = [("base" if g == "base" else _label(k, v) + (f"_{rep}" if rep else ""))
                     for g, k, v, rep in zip(df.group, df.key, df.value, df.replica)]
    # Errors against the reference: the finest ladder level of the scene and solver.
    for q in QUANTITIES:
        df[f"err_{QUANTITIES[q]}"] = np.nan
    df["reference_case"] = ""
    for _, g in df.groupby(["solver", "scene"]):
        ladder = g[(g.group == "refine") & g.complete]
        if ladder.empty:
            continue
        ref = ladder.loc[ladder.value.astype(float).idxmin()]
        df.loc[g.index, "reference_case"] = ref.case
        for q, short in QUANTITIES.items():
            if ref[q] and np.isfinite(ref[q]):
                df.loc[g.index, f"err_{short}"] = g[q] / ref[q] - 1.0
    # Errors against the paper-resolution result, where the study ran the paper preset for the
    # scene and solver (the criterion for the default preset; see preset_choice).
    for q in QUANTITIES:
        df[f"err_vs_paper_{QUANTITIES[q]}"] = np.nan
    for _, g in df.groupby(["solver", "scene"]):
        paper = g[(g.preset == "paper") & g.complete]
        if paper.empty:
            continue
        ref = paper.iloc[0]
        for q, short in QUANTITIES.items():
            if ref[q] and np.isfinite(ref[q]):
                df.loc[g.index, f"err_vs_paper_{short}"] = g[q] / ref[q] - 1.0
    return df


PRESET_QUANTITIES = ("peak_force", "impulse", "quasi_static_scaled")  # what Table 1 and Figure 7 report


def preset_choice(df: pd.DataFrame, tol: float = 0.05) -> dict:
    """Per solver: each preset the study ran (the base's, where the base is a preset, and the
    varied ones) with its median cost and its largest |error| over the study's scenes
    against the paper preset's run of the same scene (``err_vs_paper_*``), and the cheapest
    preset within ``tol`` on every scene for each of PRESET_QUANTITIES (None if none is, or if
    the paper preset was not run on every scene where the preset was).  The peak pressure is
    listed but not part of the criterion: the instantaneous peak does not converge with
    resolution in either solver (see the GCI table)."""
    out = {}
    rows = df[df.complete & (df.preset != "")]  # load_study names every row's preset
    # a preset run twice in one scene (as the base and as a varied preset: one case) counts once
    rows = rows.drop_duplicates(["solver", "preset", "scene", "case"])
    for solver, g in rows.groupby("solver"):
        scenes_paper = set(g[g.preset == "paper"].scene)
        presets = {}
        for preset, h in g.groupby("preset"):
            entry = {"n_scenes": int(h.scene.nunique()), "n_scenes_with_paper": int(len(set(h.scene) & scenes_paper)),
                     "median_cpu_time_s": float(h.cpu_time_s.median())}
            for short in (*PRESET_QUANTITIES, "peak_pressure"):
                e = np.abs(h[f"err_vs_paper_{short}"].to_numpy(float))
                entry[f"max_abs_err_vs_paper_{short}"] = float(np.nanmax(e)) if np.isfinite(e).any() else None
                entry[f"median_abs_err_vs_paper_{short}"] = float(np.nanmedian(e)) if np.isfinite(e).any() else None
            entry["within_tol"] = bool(
                preset != "paper" and entry["n_scenes_with_paper"] == entry["n_scenes"] and all(
                    entry[f"max_abs_err_vs_paper_{s}"] is not None and entry[f"max_abs_err_vs_paper_{s}"] <= tol
                    for s in PRESET_QUANTITIES))
            presets[str(preset)] = entry
        ok = [(v["median_cpu_time_s"], k) for k, v in presets.items() if v["within_tol"]]
        out[solver] = {"tolerance": tol, "quantities": list(PRESET_QUANTITIES), "presets": presets,
                       "cheapest_within_tolerance": min(ok)[1] if ok else None}
    return out


LEVELS = ("fine", "medium", "coarse")


def gci_table(df: pd.DataFrame) -> pd.DataFrame:
    """The GCI of every quantity from every three consecutive complete ladder levels.

    Where the study has replicas (``study.replicas``) of all three levels, each level's runs (its
    ladder run and its complete replicas; a level with a missing value of the quantity gives the
    row no ensemble) are an ensemble, and the row also gives, per level, the
    number of runs, their mean and their spread (the largest |phi / mean - 1|); the GCI of the
    means (``gci_fine_mean``, ``gci_medium_mean``, with their order and convergence); the
    uncertainty of a single run of the level, ``u_single_fine`` = gci_fine_mean + spread_fine
    (its distance from the converged mean is at most the mean's from it plus its own from the
    mean); and ``within_spread``: whether the fine and medium means differ by no more than the
    larger of their spreads (relative to the fine mean; empty where it is 0), where the ladder
    cannot tell the grid's error from the scatter.
    Without replicas these columns are empty."""
    out = []
    done = df[df.complete]
    for (solver, scene), g in done[done.group == "refine"].groupby(["solver", "scene"]):
        g = g.drop_duplicates("case").sort_values("value", key=lambda s: s.astype(float))
        h = g.value.astype(float).to_numpy()
        reps = done[(done.solver == solver) & (done.scene == scene) & (done.group == "replica")]
        for k in range(len(g) - 2):
            trio = g.iloc[k:k + 3]
            members = []  # each level's runs: the ladder run and its replicas (each case once)
            for _, r in trio.iterrows():
                m = pd.concat([r.to_frame().T, reps[reps.value.astype(float) == float(r.value)]])
                members.append(m.drop_duplicates("case"))
            ensemble = all(len(m) >= 2 for m in members)
            for q, short in QUANTITIES.items():
                phi = trio[q].to_numpy(float)
                if not np.all(np.isfinite(phi)):
                    continue
                res = gci(h[k:k + 3], phi)
                row = {"solver": solver, "scene": scene, "angle_deg": trio.angle_deg.iloc[0],
                       "v0": trio.v0.iloc[0], "air_model": trio.air_model.iloc[0],
                       "key": trio.key.iloc[0], "quantity": short,
                       "h_fine": res.h[0], "h_medium": res.h[1], "h_coarse": res.h[2],
                       "phi_fine": res.phi[0], "phi_medium": res.phi[1], "phi_coarse": res.phi[2],
                       "observed_order": res.order, "order_used": res.order_used,
                       "safety_factor": res.safety_factor, "convergence": res.convergence,
                       "phi_extrapolated": res.phi_extrapolated,
                       "gci_fine": res.gci_fine, "gci_medium": res.gci_medium}
                row.update(_ensemble_columns(h[k:k + 3], [m[q].to_numpy(float) for m in members] if ensemble
                                             else None))
                out.append(row)
    return pd.DataFrame(out)


def _ensemble_columns(h, values) -> dict:
    """The replica columns of a gci.csv row (see gci_table); NaN without an ensemble of every level."""
    cols = {f"{c}_{lv}": np.nan for c in ("n_runs", "phi_mean", "spread") for lv in LEVELS}
    cols.update({"observed_order_mean": np.nan, "convergence_mean": "", "gci_fine_mean": np.nan,
                 "gci_medium_mean": np.nan, "u_single_fine": np.nan, "u_single_medium": np.nan,
                 "within_spread": np.nan})
    if values is None or not all(np.all(np.isfinite(v)) for v in values):
        return cols
    means = [float(np.mean(v)) for v in values]
    spreads = [float(np.max(np.abs(v / m - 1.0))) if m else np.nan for v, m in zip(values, means)]
    for lv, v, m, sp in zip(LEVELS, values, means, spreads):
        cols[f"n_runs_{lv}"], cols[f"phi_mean_{lv}"], cols[f"spread_{lv}"] = len(v), m, sp
    res = gci(h, means)
    cols.update({"observed_order_mean": res.order, "convergence_mean": res.convergence,
                 "gci_fine_mean": res.gci_fine, "gci_medium_mean": res.gci_medium,
                 "u_single_fine": res.gci_fine + spreads[0], "u_single_medium": res.gci_medium + spreads[1]})
    if means[0] != 0.0 and np.isfinite(spreads[0]) and np.isfinite(spreads[1]):
        cols["within_spread"] = bool(abs(means[1] / means[0] - 1.0) <= max(spreads[0], spreads[1]))
    return cols


QS_WINDOWS_S = (0.005, 0.01, 0.02, 0.04, 0.08)  # the sensor question's time windows


def qs_window_table(df: pd.DataFrame, root: Path, windows=QS_WINDOWS_S) -> pd.DataFrame:
    """The sensor question's time window, on every complete case: the running-median
    quasi-static peak (probes.quasi_static_peak of the interval-mean wall pressure) for each
    window, against the paper's Table 1 value of the same scene from the paper's counterpart
    method (SPH for sph, Flow3D for vof), its angle axis read as paper.DEFAULT_READING.  One
    row per study row and window, so that each setting (c0 = 1400 m/s, the paper preset, ...) can
    be read off by itself."""
    paper = paper_lookup()
    per_case = {}
    for case in sorted(set(df[df.complete].case)):
        try:
            with h5py.File(root / "cases" / f"{case}.h5", "r") as f:
                w = f["wall"]
                p_mean = w["pressure_mean"][:]
                cfg = yaml.safe_load(f.attrs["config_yaml"])
        except (OSError, KeyError):
            continue
        dt = float(cfg["run"]["sample_dt"])  # as the recorder's own quasi-static peak
        per_case[case] = (float(cfg["fluid"]["c0"]), [quasi_static_peak(p_mean, dt, win)[0] for win in windows])
    rows = []
    for r in df[df.complete & df.case.isin(list(per_case))].itertuples():
        c0, values = per_case[r.case]
        ref = paper.get((solvers.counterpart(r.solver), float(r.v0), float(r.angle_deg) + 0.0), np.nan)
        for win, v in zip(windows, values):
            rows.append({"case": r.case, "solver": r.solver, "scene": r.scene, "setting": r.setting,
                         "angle_deg": r.angle_deg, "v0": r.v0, "c0": c0, "window_s": win, "qs_peak_pa": v,
                         "paper_pa": ref, "err_vs_table1": v / ref - 1.0 if ref else np.nan})
    return pd.DataFrame(rows, columns=["case", "solver", "scene", "setting", "angle_deg", "v0", "c0", "window_s",
                                       "qs_peak_pa", "paper_pa", "err_vs_table1"])


IMPACT_WINDOWS_K = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8)  # the impact-stage averaging times, in h0/v0


def impact_window_table(df: pd.DataFrame, root: Path, ks=IMPACT_WINDOWS_K) -> pd.DataFrame:
    """The impact-stage peak of every complete case for each averaging time k (in h0/v0; the stage
    T = peaks.IMPACT_T): one row per study row and k, for the velocity-scaling question."""
    from .peaks import impact_stage_values
    per_case = {}
    for case in sorted(set(df[df.complete].case)):
        try:
            with h5py.File(root / "cases" / f"{case}.h5", "r") as f:
                cfg = yaml.safe_load(f.attrs["config_yaml"])
                p_mean, f_mean = f["wall/pressure_mean"][:], f["wall/force_mean"][:]
        except (OSError, KeyError):
            continue
        per_case[case] = [impact_stage_values(cfg, p_mean, f_mean, k)["impact_stage_pa"] for k in ks]
    rows = [{"case": r.case, "solver": r.solver, "scene": r.scene, "setting": r.setting, "angle_deg": r.angle_deg,
             "v0": r.v0, "k": k, "impact_stage_pa": v}
            for r in df[df.complete & df.case.isin(list(per_case))].itertuples() for k, v in zip(ks, per_case[r.case])]
    return pd.DataFrame(rows, columns=["case", "solver", "scene", "setting", "angle_deg", "v0", "k", "impact_stage_pa"])


def velocity_exponents(df: pd.DataFrame, windows: pd.DataFrame) -> pd.DataFrame:
    """The velocity question: per solver, setting and angle with two velocities or more, the
    exponent b of p ~ v0^b of each quantity (and of the impact-stage peak for each averaging time
    k), beside the paper's exponent at the same angle (its angles read as paper.DEFAULT_READING;
    the paper's SPH for sph, Flow3D for vof)."""
    from .paper import DEFAULT_READING, READINGS, paper_table
    t = paper_table()
    sign = READINGS[DEFAULT_READING]
    paper_b = {(s, float(sign * a) + 0.0): float(np.polyfit(np.log(g.v0_m_s), np.log(g.max_pressure_pa), 1)[0])
               for (s, a), g in t.groupby(["solver", "angle_deg"])}
    series = [(QUANTITIES[q], df[df.complete].assign(measured=df[q])) for q in QUANTITIES]
    series += [(f"impact_stage_k{k:g}", windows[windows.k == k].assign(measured=windows.impact_stage_pa))
               for k in sorted(set(windows.k))]
    rows = []
    for quantity, frame in series:
        frame = frame.drop_duplicates(["solver", "setting", "scene"])
        for (solver, setting, angle), g in frame.groupby(["solver", "setting", "angle_deg"]):
            v, p = g.v0.to_numpy(float), g.measured.to_numpy(float)
            ok = np.isfinite(p) & (p > 0) & (v > 0)
            if len(set(v[ok])) < 2:
                continue
            rows.append({"solver": solver, "setting": setting, "angle_deg": angle, "quantity": quantity,
                         "v0s": " ".join(f"{x:g}" for x in sorted(set(v[ok]))),
                         "exponent": float(np.polyfit(np.log(v[ok]), np.log(p[ok]), 1)[0]),
                         "paper_exponent": paper_b.get((solvers.counterpart(solver), float(angle) + 0.0), np.nan)})
    return pd.DataFrame(rows, columns=["solver", "setting", "angle_deg", "quantity", "v0s", "exponent",
                                       "paper_exponent"])


def _exponent_summary(ve: pd.DataFrame) -> dict:
    """Per solver, quantity and setting: the median exponent over the angles and the paper's."""
    out = {}
    for (solver, quantity, setting), g in ve.groupby(["solver", "quantity", "setting"]):
        out.setdefault(solver, {}).setdefault(quantity, {})[setting] = {
            "median_exponent": float(g.exponent.median()), "paper_median_exponent": float(g.paper_exponent.median()),
            "n_angles": int(len(g))}
    return out


def _window_summary(qw: pd.DataFrame) -> dict:
    """Per solver and setting: the median and largest |error| against Table 1 of each window."""
    out = {}
    for (solver, setting), g in qw.groupby(["solver", "setting"]):
        # scenes with a Table 1 value (the others have no error to take a median of)
        entry = out.setdefault(solver, {})[setting] = {"n_scenes": int(g[g.err_vs_table1.notna()].scene.nunique())}
        for win, h in g.groupby("window_s"):
            e = np.abs(h.err_vs_table1.to_numpy(float))
            entry[f"{win * 1e3:g}ms"] = {"median_abs_err": float(np.nanmedian(e)) if np.isfinite(e).any() else None,
                                         "max_abs_err": float(np.nanmax(e)) if np.isfinite(e).any() else None}
    return out


def _plot_pareto(df: pd.DataFrame, solver: str, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = df[(df.solver == solver) & df.complete]
    # a ladder level that is the base run is shown once, as "base"
    g = g[~((g.group == "refine") & g.case.isin(g[g.group == "base"].case))]
    if g.empty:
        return None
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.4))
    for ax, short in zip(axes, ("peak_pressure", "peak_force", "impulse")):
        agg = g.groupby("setting").agg(wall=("wall_time_s", "median"),
                                       err=(f"err_{short}", lambda e: float(np.nanmedian(np.abs(e)))))
        agg = agg[np.isfinite(agg.err)]
        ref = agg.err <= 0
        shown = agg[~ref]
        ax.loglog(shown.wall, shown.err, "o")
        for label, r in shown.iterrows():
            ax.annotate(label, (r.wall, r.err), fontsize=7, xytext=(3, 3), textcoords="offset points")
        # the Pareto front: no setting is both cheaper and more accurate
        front = shown.sort_values("wall")
        best, fx, fy = math.inf, [], []
        for _, r in front.iterrows():
            if r.err < best:
                best = r.err
                fx.append(r.wall)
                fy.append(r.err)
        ax.step(fx, fy, where="post", lw=0.8, alpha=0.6)
        ax.set_xlabel("wall time per run (median over scenes) [s]")
        ax.set_ylabel(f"|{short} error| vs finest run (median)")
        ax.set_title(short.replace("_", " "))
        ax.grid(alpha=0.3, which="both")
    fig.suptitle(f"{solver.upper()}: accuracy against cost (reference = finest ladder level; "
                 f"{g.scene.nunique()} scenes)", fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    return path


def _plot_convergence(df: pd.DataFrame, gt: pd.DataFrame, solver: str, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = df[(df.solver == solver) & (df.group == "refine") & df.complete]
    reps = df[(df.solver == solver) & (df.group == "replica") & df.complete]
    if g.empty:
        return None
    shown = {q: short for q, short in QUANTITIES.items() if g[q].notna().any()}  # the pocket's: with air only
    fig, axes = plt.subplots(1, len(shown), figsize=(4.2 * len(shown), 4.2), squeeze=False)
    for ax, (q, short) in zip(axes[0], shown.items()):
        for scene, s in g.groupby("scene"):
            s = s.drop_duplicates("case").sort_values("value", key=lambda v: v.astype(float))
            label = scene
            if not gt.empty:
                row = gt[(gt.solver == solver) & (gt.scene == scene) & (gt.quantity == short)]
                if len(row):
                    r = row.iloc[0]
                    label += f" (p = {r.observed_order:.2f}, {r.convergence})"
            (line,) = ax.semilogx(s.value.astype(float), s[q] / 1e3, "o-", label=label)
            r = reps[reps.scene == scene].drop_duplicates("case")
            if len(r):  # the replicas of each level, unjoined: the scatter the ladder sits in
                ax.semilogx(r.value.astype(float), r[q] / 1e3, "x", color=line.get_color(), ms=5)
        ax.set_xlabel(f"{g.key.iloc[0]} [m]")
        ax.set_ylabel(f"{short.replace('_', ' ')} [k{'Pa' if 'pa' in q else 'N/m' if 'force' in q else 'N s/m'}]")
        levels = sorted(g.value.astype(float).unique())
        ax.set_xticks(levels, [f"{v:g}" for v in levels])  # the ladder itself, not log-axis minor labels
        ax.minorticks_off()
        ax.invert_xaxis()
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6)
    fig.suptitle(f"{solver.upper()}: convergence with resolution (observed order p from the three finest "
                 "levels" + ("; x: replicas" if len(reps) else "") + ")", fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    return path


def _save(fig, path: Path):
    import matplotlib.pyplot as plt
    save_figure(fig, path, dpi=130)
    plt.close(fig)


def study_report(root: str | Path, echo=print) -> dict:
    """Write the study's tables and plots from its HDF5 files; return the summary."""
    root = Path(root)
    if not (root / PLAN_FILE).exists():
        raise FileNotFoundError(f"{root}: no {PLAN_FILE} (run `wallimpact study CONFIG` first)")
    df = load_study(root)
    write_csv(df, root / "study.csv", index=False)
    gt = gci_table(df)
    write_csv(gt, root / "gci.csv", index=False)
    plots = []
    for solver in sorted(df.solver.unique()):
        for fn, name in ((_plot_pareto, "pareto"), (_plot_convergence, "convergence")):
            args = (df, solver, root / f"{name}_{solver}.png") if fn is _plot_pareto else \
                (df, gt, solver, root / f"{name}_{solver}.png")
            p = fn(*args)
            if p is not None:
                plots.append(str(p.name))
    files = sorted({root / "cases" / f"{c}.h5" for c in df[df.complete].case})
    etr = evaluate_end_time_rule(files)
    write_csv(etr, root / "end_time_rule.csv", index=False)
    qw = qs_window_table(df, root)
    write_csv(qw, root / "qs_windows.csv", index=False)
    iw = impact_window_table(df, root)
    write_csv(iw, root / "impact_windows.csv", index=False)
    ve = velocity_exponents(df, iw)
    write_csv(ve, root / "velocity_scaling.csv", index=False)
    summary = {"n_rows": int(len(df)), "n_cases": int(df.case.nunique()),
               "n_complete": int(df[df.complete].case.nunique()), "plots": plots,
               "cost_s": float(df.drop_duplicates("case").wall_time_s.sum(skipna=True)),
               "settings": _settings_summary(df), "presets_against_paper": preset_choice(df),
               "end_time_rule": rule_summary(etr), "quasi_static_window_vs_table1": _window_summary(qw),
               "velocity_exponents": _exponent_summary(ve)}
    write_json(root / "study_summary.json", summary)
    echo(f"study {root.name}: {summary['n_complete']} of {summary['n_cases']} cases complete; "
         f"wrote study.csv, gci.csv, end_time_rule.csv, qs_windows.csv, impact_windows.csv, velocity_scaling.csv, "
         f"{', '.join(plots)}")
    for solver, pc in summary["presets_against_paper"].items():
        if "paper" in pc["presets"]:
            echo(f"  {solver}: cheapest preset within {pc['tolerance']:.0%} of the paper preset on every scene "
                 f"({', '.join(pc['quantities'])}): {pc['cheapest_within_tolerance'] or 'none'}")
    return summary


def _settings_summary(df: pd.DataFrame) -> dict:
    """Per solver and setting: median wall time and median |error| of each quantity over scenes."""
    out = {}
    for (solver, setting), g in df[df.complete].groupby(["solver", "setting"]):
        out.setdefault(solver, {})[setting] = {
            "n_scenes": int(g.scene.nunique()), "median_wall_time_s": float(g.wall_time_s.median()),
            **{f"median_abs_err_{s}": float(np.nanmedian(np.abs(g[f"err_{s}"]))) if g[f"err_{s}"].notna().any()
               else None for s in QUANTITIES.values()}}
    return out


__all__ = ["expand_study", "run_study", "study_report", "load_study", "gci_table", "preset_choice",
           "evaluate_end_time_rule", "rule_summary", "qs_window_table"]
