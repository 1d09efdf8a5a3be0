"""Reports of a sweep, regenerated from its HDF5 files alone (a report never runs a solver).

``wallimpact report results/<name>`` writes, beside the cases:

* ``table1_long.csv``   one row a case: parameters, cost, every peak definition, the contact
  time, the numerical uncertainty (GCI) when a study's ``gci.csv`` is given;
* ``table1.csv``        the paper's layout for the chosen definition: rows solver x v0, columns
  the angles;
* ``table1_vs_paper.csv`` one row a case: ours against the paper's SPH and Flow3D values under
  both readings of the paper's angle axis (:mod:`wallimpact.paper`), and the ratios;
* ``sensor_definitions.csv`` every peak definition x reading x solver x v0: the median and
  largest |ours/paper - 1| against the paper's same method, the correlation with the paper's
  values, our slope against the angle and the paper's, and the R^2 of our linear fit;
* ``impact_stage_sensitivity.csv`` the impact-stage peak for other averaging times k and stage
  lengths T (in h0/v0): median error, slope sign and R^2 per solver;
* ``velocity_scaling.csv`` per definition, solver and angle, the exponent b of p ~ v0^b over
  the sweep's velocities, beside the paper's;
* ``figure7.png/.pdf/.csv`` the chosen definition against the angle, a panel per v0, both
  solvers, the paper's values as markers under the chosen reading (the legend names it);
* ``end_time_rule.csv`` what the end-time rule would have saved and changed;
* ``summary.json``      the agreement per v0 and solver under both readings, which reading the
  evidence supports and why, the targets of the comparison met or missed, the SPH-vs-VOF
  spread, the velocity exponents, and the files skipped with the reason.

A report made from another set of cases than the one already in the folder (a partial sweep,
another configuration) is written beside it, in ``report-<fingerprint>/``, unless ``force``:
the committed report of the full sweep is never silently replaced.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import yaml

from . import solvers
from .air_report import write_air_report
from .config import ConfigError
from .end_time import evaluate_end_time_rule, rule_summary
from .files import read_attrs, save_figure, write_csv, write_json
from .output import verify
from .paper import DEFAULT_READING, READINGS, paper_lookup, paper_table
from .peaks import DEFAULT_DEFINITION, DEFINITIONS, IMPACT_K, IMPACT_T, impact_stage_values, sensor_values

PAPER_SOLVER = {name: spec.paper_counterpart for name, spec in solvers.SPECS.items()}
LONG_COLUMNS = ["case", "solver", "angle_deg", "v0", "peak_pressure_pa", "peak_time_s", "peak_position_m",
                "quasi_static_peak_pa", "peak_force_n_per_m", "impulse_n_s_per_m", "n_steps", "n_particles",
                "n_cells", "t_end_s", "stopped_by", "wall_time_s", "cpu_time_s", "config_hash"]
SENSOR_COLUMNS = [v[0] for k, v in DEFINITIONS.items() if k not in ("quasi_static", "instantaneous")]
EXTRA_COLUMNS = ["qs_scaled_window_s", "impact_stage_time_s", "contact_time_s", "resolution_m", "c0", "air_model"]
# The impact-stage sensitivity grid: averaging time k and stage length T, in h0/v0.
SENSITIVITY_K = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8)
SENSITIVITY_T = (0.25, 0.5, 0.75, 1.0)
# The comparison's targets (the issue's): median |ours/paper - 1| per v0 and solver, R^2 of our
# linear fit against the angle, median |SPH/VOF - 1| per v0.
TARGET_MEDIAN_ERROR = 0.20
TARGET_R2 = 0.8
TARGET_SOLVER_SPREAD = 0.15


# --- reading the cases ------------------------------------------------------------------------
def load_cases(root: str | Path) -> tuple[pd.DataFrame, list[dict], dict]:
    """(one row per complete case file under root/cases, the files skipped with the reason,
    the impact-stage sensitivity values {(case, k, T): Pa})."""
    rows, skipped, grid = [], [], {}
    for path in sorted(Path(root, "cases").glob("*.h5")):
        reason = verify(path)
        if reason:
            skipped.append({"file": path.name, "reason": reason})
            continue
        try:
            with h5py.File(path, "r") as f:
                attrs = read_attrs(f)
                row = {"case": path.stem, **{k: attrs.get(k, np.nan) for k in LONG_COLUMNS[1:]}}
                cfg = yaml.safe_load(f.attrs["config_yaml"])
                row.update(sensor_values(f))
                row["resolution_m"] = solvers.get(row["solver"]).resolution(cfg)
                row["c0"] = float(cfg["fluid"]["c0"])
                row["air_model"] = str(attrs.get("air_model", "none"))  # files from before the air model: none
                p_mean, f_mean = f["wall/pressure_mean"][:], f["wall/force_mean"][:]
        except (OSError, KeyError, ValueError) as exc:
            skipped.append({"file": path.name, "reason": f"unreadable ({type(exc).__name__}: {exc})"})
            continue
        for k in SENSITIVITY_K:
            for T in SENSITIVITY_T:
                grid[(path.stem, k, T)] = impact_stage_values(cfg, p_mean, f_mean, k, T)["impact_stage_pa"]
        rows.append(row)
    return pd.DataFrame(rows, columns=LONG_COLUMNS + SENSOR_COLUMNS + EXTRA_COLUMNS), skipped, grid


# Which study quantity carries the uncertainty of each definition's peak.
GCI_QUANTITY = {"quasi_static": "quasi_static_peak", "instantaneous": "peak_pressure",
                "quasi_static_scaled": "quasi_static_scaled", "impact_stage": "impact_stage"}
GCI_COLUMNS = {"peak_pressure": "peak_pressure_pa", "quasi_static_peak": "quasi_static_peak_pa",
               "quasi_static_scaled": "qs_scaled_pa", "impact_stage": "impact_stage_pa",
               "peak_force": "peak_force_n_per_m", "impulse": "impulse_n_s_per_m"}


GCI_REQUIRED = ("solver", "scene", "angle_deg", "v0", "quantity", "h_fine", "h_medium", "gci_fine", "gci_medium")


def read_gci(path) -> pd.DataFrame:
    """A study's gci.csv (``--uncertainty``), its columns checked: a file that is not one is a
    ConfigError naming it and what it lacks."""
    head = f"--uncertainty: {str(path)!r} is not allowed; expected a study's gci.csv file"
    if not Path(path).is_file():
        raise ConfigError(head)
    try:
        g = pd.read_csv(path)
    except (OSError, UnicodeDecodeError, ValueError) as exc:  # pandas' empty/parse errors are ValueErrors
        raise ConfigError(f"{head} ({type(exc).__name__}: {exc})") from None
    missing = [c for c in GCI_REQUIRED if c not in g.columns]
    if missing:
        raise ConfigError(f"{head} (it has no column {', '.join(missing)})")
    return g


def attach_uncertainty(cases: pd.DataFrame, gci_path) -> pd.DataFrame:
    """Add, for every case, the relative numerical uncertainty (GCI) of each quantity at the
    resolution it ran at, from a study's three-level refinement of the nearest study scene
    (same solver and air model; nearest angle, then nearest v0).  ``gci_path``: one gci.csv or a
    list of them (e.g. the impact-stage study's and the air study's for a table whose alpha > 0 VOF
    half ran with air); where two files have a scene at the same distance the later file's wins.
    A gci.csv without an ``air_model`` column (written before the air model) is of runs without air.
    ``gci_<quantity>`` is relative (0.1 = 10%),
    ``gci_scene`` names the study scene it came from; NaN where the study has no such level.
    With a ladder of four levels or more a resolution can be the fine level of one triplet and
    the medium level of the next finer one: the finer triplet's estimate is used (it rests on
    the better-resolved runs).  Where a row has replicas (``u_single_fine``, ``u_single_medium``:
    study.gci_table) that uncertainty of a single run is used instead of the single runs' GCI."""
    cases = cases.copy()
    for q in GCI_COLUMNS:
        cases[f"gci_{q}"] = np.nan
    cases["gci_scene"] = ""
    paths = [gci_path] if isinstance(gci_path, (str, Path)) else list(gci_path or [])
    frames = [read_gci(p).assign(_file=k) for k, p in enumerate(paths)]
    g = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    if g.empty:
        return cases
    g["air_model"] = g["air_model"].fillna("none") if "air_model" in g else "none"
    for idx, c in cases.iterrows():
        h = c.get("resolution_m", np.nan)
        if not np.isfinite(h):
            continue
        air = c.get("air_model", "none")
        air = "none" if not isinstance(air, str) else air
        cand = g[(g.solver == c.solver) & (g.air_model == air) & (np.isclose(g.h_fine, h) | np.isclose(g.h_medium, h))]
        if cand.empty:
            continue
        d = (np.abs(cand.angle_deg - c.angle_deg) * 100 + np.abs(cand.v0 - c.v0))
        if not np.isfinite(d).any():
            continue  # a custom scene (no angle, no v0): no study scene is near it
        best = cand[np.isclose(d, d.min())]
        k = best._file.max()
        scene = best[best._file == k].scene.iloc[0]
        # coarsest triplet first, so that the finest one's value is the one left
        mine = cand[(cand.scene == scene) & (cand._file == k)]
        for _, r in mine.sort_values("h_fine", ascending=False).iterrows():
            level = "fine" if np.isclose(r.h_fine, h) else "medium"
            # a study with replicas: the uncertainty of one run of the level (the GCI of the levels'
            # means plus the level's spread), which is what a case of the table is
            single = pd.to_numeric(r.get(f"u_single_{level}", np.nan), errors="coerce")
            cases.loc[idx, f"gci_{r.quantity}"] = single if np.isfinite(single) else r[f"gci_{level}"]
        cases.loc[idx, "gci_scene"] = scene
    return cases


# --- against the paper --------------------------------------------------------------------------
def compare_with_paper(cases: pd.DataFrame, definition: str = DEFAULT_DEFINITION,
                       reading: str = DEFAULT_READING) -> pd.DataFrame:
    """One row per case: ours (the definition's column) against the paper's SPH and Flow3D values
    of the same v0 and angle under ``reading``, and against the paper's same method."""
    column = DEFINITIONS[definition][0]
    paper = paper_lookup(reading)
    rows = []
    for _, c in cases.iterrows():
        key = (float(c.v0), float(c.angle_deg) + 0.0)
        p_sph = paper.get(("SPH",) + key, np.nan)
        p_f3d = paper.get(("Flow3D",) + key, np.nan)
        ours = float(c[column])
        same = paper.get((PAPER_SOLVER[c.solver],) + key, np.nan)
        gq = GCI_QUANTITY.get(definition)
        rel = float(c.get(f"gci_{gq}", np.nan)) if gq else np.nan
        rows.append({"solver": c.solver, "angle_deg": c.angle_deg, "v0": c.v0, "definition": definition,
                     "reading": reading, "ours_pa": ours,
                     "ours_uncertainty_pa": ours * rel if np.isfinite(rel) else np.nan,
                     "paper_sph_pa": p_sph, "paper_flow3d_pa": p_f3d, "paper_same_method_pa": same,
                     "ratio_to_paper_sph": ours / p_sph, "ratio_to_paper_flow3d": ours / p_f3d,
                     "ratio_to_paper_same_method": ours / same})
    cols = ["solver", "angle_deg", "v0", "definition", "reading", "ours_pa", "ours_uncertainty_pa", "paper_sph_pa",
            "paper_flow3d_pa", "paper_same_method_pa", "ratio_to_paper_sph", "ratio_to_paper_flow3d",
            "ratio_to_paper_same_method"]
    out = pd.DataFrame(rows, columns=cols)
    return out.sort_values(["solver", "v0", "angle_deg"], ascending=[True, True, False]) if len(out) else out


def linear_fit(angle: np.ndarray, value: np.ndarray) -> tuple[float, float]:
    """Slope [Pa/deg] and R^2 of a least-squares line value = a + slope * angle."""
    ok = np.isfinite(angle) & np.isfinite(value)
    angle, value = angle[ok], value[ok]
    if len(angle) < 3:
        return float("nan"), float("nan")
    slope, intercept = np.polyfit(angle, value, 1)
    fit = intercept + slope * angle
    ss_res = float(np.sum((value - fit) ** 2))
    ss_tot = float(np.sum((value - value.mean()) ** 2))
    return float(slope), (1.0 - ss_res / ss_tot) if ss_tot > 0 else float("nan")


def _correlation(a: np.ndarray, b: np.ndarray) -> float:
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3 or np.std(a[ok]) == 0 or np.std(b[ok]) == 0:
        return float("nan")
    return float(np.corrcoef(a[ok], b[ok])[0, 1])


def group_agreement(vs: pd.DataFrame) -> pd.DataFrame:
    """Per solver and v0 of one comparison (one definition, one reading): the median and largest
    |ours/paper - 1|, the median ratio, the correlation with the paper's values, our slope and
    R^2 against the angle, the paper's slope under the same reading, and whether the signs of
    the slopes agree."""
    rows = []
    for (solver, v0), g in vs.groupby(["solver", "v0"]):
        ratio = g.ratio_to_paper_same_method.to_numpy(float)
        ok = np.isfinite(ratio)
        if not ok.any():
            continue
        err = np.abs(ratio[ok] - 1.0)
        angle = g.angle_deg.to_numpy(float)
        slope, r2 = linear_fit(angle, g.ours_pa.to_numpy(float))
        paper_slope, paper_r2 = linear_fit(angle, g.paper_same_method_pa.to_numpy(float))
        rows.append({"definition": g.definition.iloc[0], "reading": g.reading.iloc[0], "solver": solver, "v0": v0,
                     "n_cases": int(ok.sum()), "median_abs_rel_diff_vs_paper": float(np.median(err)),
                     "max_abs_rel_diff_vs_paper": float(np.max(err)),
                     "median_ratio_to_paper": float(np.median(ratio[ok])),
                     "correlation_with_paper": _correlation(g.ours_pa.to_numpy(float),
                                                            g.paper_same_method_pa.to_numpy(float)),
                     "slope_pa_per_deg": slope, "r2_linear": r2, "paper_slope_pa_per_deg": paper_slope,
                     "paper_r2_linear": paper_r2,
                     "slope_sign_agrees": bool(np.sign(slope) == np.sign(paper_slope)) if np.isfinite(slope) else None})
    return pd.DataFrame(rows)


def sensor_comparison(cases: pd.DataFrame) -> pd.DataFrame:
    """Every peak definition under both readings of the angle axis: :func:`group_agreement`
    per definition, reading, solver and v0 (sensor_definitions.csv)."""
    parts = [group_agreement(compare_with_paper(cases, name, reading))
             for name in DEFINITIONS for reading in READINGS]
    parts = [p for p in parts if len(p)]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def overall_sensor_errors(cases: pd.DataFrame, reading: str = DEFAULT_READING) -> pd.Series:
    """Per definition, the median over all cases (both solvers) of |ours/paper - 1| against
    the paper's same method, best first."""
    out = {}
    for name in DEFINITIONS:
        err = np.abs(compare_with_paper(cases, name, reading).ratio_to_paper_same_method.to_numpy(float) - 1.0)
        if np.isfinite(err).any():
            out[name] = float(np.nanmedian(err))
    return pd.Series(out, dtype=float).sort_values()


def reading_evidence(sensors: pd.DataFrame, definition: str) -> dict:
    """Which reading of the paper's angle axis the cases support, and why: under each reading,
    the correlations of ours with the paper's values per solver and v0 (default definition), the
    groups correlating positively, and the definitions whose median correlation is higher under
    it."""
    out = {"definition": definition, "readings": {}}
    if sensors.empty:
        return out
    for reading in READINGS:
        g = sensors[(sensors.definition == definition) & (sensors.reading == reading)]
        r = g.correlation_with_paper.to_numpy(float)
        out["readings"][reading] = {
            "correlation_min": float(np.nanmin(r)) if np.isfinite(r).any() else None,
            "correlation_max": float(np.nanmax(r)) if np.isfinite(r).any() else None,
            "n_groups": int(len(g)), "n_groups_positive": int(np.sum(r > 0)),
            "median_abs_rel_diff_vs_paper": float(np.nanmedian(g.median_abs_rel_diff_vs_paper)) if len(g) else None,
            "n_groups_slope_sign_agrees": int(g.slope_sign_agrees.fillna(False).astype(bool).sum())}
    med = sensors.groupby(["definition", "reading"]).correlation_with_paper.median().unstack()
    med = med.reindex(columns=list(READINGS))
    for reading in READINGS:
        others = [r for r in READINGS if r != reading]
        better = (med[reading] > med[others].max(axis=1)) if others and reading in med else pd.Series(dtype=bool)
        out["readings"][reading]["n_definitions_correlating_better"] = int(better.sum())
    out["n_definitions"] = int(len(med))
    best = max(READINGS, key=lambda rd: (out["readings"][rd]["n_groups_positive"],
                                         out["readings"][rd]["correlation_min"] or -2))
    e = out["readings"][best]
    others = [rd for rd in READINGS if rd != best]
    o = out["readings"][others[0]] if others else None
    out["supported_reading"] = best
    if e["correlation_min"] is not None and o is not None and o["correlation_min"] is not None:
        out["why"] = (f"with the {definition} peak, ours correlates with the paper's values at r = "
                      f"{e['correlation_min']:+.2f} to {e['correlation_max']:+.2f} read {best} "
                      f"({e['n_groups_positive']} of {e['n_groups']} solver and v0 groups positive) against "
                      f"r = {o['correlation_min']:+.2f} to {o['correlation_max']:+.2f} read {others[0]}; "
                      f"{e['n_definitions_correlating_better']} of {out['n_definitions']} peak definitions "
                      f"correlate better read {best}")
    return out


def solver_agreement(vs: pd.DataFrame) -> dict:
    """Per v0: the median |SPH/VOF - 1| of ours (the solvers whose counterparts are the paper's
    SPH and Flow3D) and the paper's own median |SPH/Flow3D - 1|."""
    out = {}
    pair = solvers.by_counterpart()
    a, b = pair.get("SPH"), pair.get("Flow3D")
    both = vs.pivot_table(index=["v0", "angle_deg"], columns="solver", values="ours_pa")
    if a in both.columns and b in both.columns:
        for v0, g in both.groupby(level=0):
            out.setdefault(f"v0={v0:g}", {})["median_abs_sph_over_vof_minus_1"] = float(
                np.nanmedian(np.abs(g[a] / g[b] - 1)))
    paper = paper_table()
    for v0, g in paper.groupby("v0_m_s"):
        piv = g.pivot_table(index="angle_deg", columns="solver", values="max_pressure_pa")
        out.setdefault(f"v0={v0:g}", {})["paper_median_abs_sph_over_flow3d_minus_1"] = float(
            np.median(np.abs(piv.SPH / piv.Flow3D - 1)))
    return out


def agreement(vs: pd.DataFrame) -> dict:
    """The summary's agreement block of one comparison: per v0 and solver, plus the solvers' spread."""
    out = {}
    for _, r in group_agreement(vs).iterrows():
        out.setdefault(f"v0={r.v0:g}", {})[r.solver] = {
            k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in r.items()
            if k not in ("definition", "reading", "solver", "v0")}
    for key, entry in solver_agreement(vs).items():
        out.setdefault(key, {}).update(entry)
    return out


def targets(agree: dict) -> dict:
    """The comparison's targets per v0 and solver (median error, slope sign, R^2) and per v0 (the
    solvers' spread): met or missed, and by how much."""
    out = {"median_abs_rel_diff_max": TARGET_MEDIAN_ERROR, "r2_min": TARGET_R2,
           "sph_vs_vof_max": TARGET_SOLVER_SPREAD, "groups": {}, "all_met": True}
    for v0, entry in agree.items():
        for solver in solvers.NAMES:
            e = entry.get(solver)
            if not e:
                continue
            err, r2 = e["median_abs_rel_diff_vs_paper"], e["r2_linear"]
            t = {"median_error_met": bool(err is not None and err <= TARGET_MEDIAN_ERROR),
                 "median_error_excess": None if err is None else max(0.0, err - TARGET_MEDIAN_ERROR),
                 "slope_sign_met": bool(e["slope_sign_agrees"]),
                 "r2_met": bool(r2 is not None and r2 >= TARGET_R2),
                 "r2_shortfall": None if r2 is None else max(0.0, TARGET_R2 - r2)}
            out["groups"][f"{v0} {solver}"] = t
            out["all_met"] &= t["median_error_met"] and t["slope_sign_met"] and t["r2_met"]
        spread = entry.get("median_abs_sph_over_vof_minus_1")
        if spread is not None:
            ok = spread <= TARGET_SOLVER_SPREAD
            out["groups"][f"{v0} sph_vs_vof"] = {"met": bool(ok), "excess": max(0.0, spread - TARGET_SOLVER_SPREAD)}
            out["all_met"] &= ok
    return out


def velocity_scaling(cases: pd.DataFrame) -> pd.DataFrame:
    """Per definition, solver and angle with two velocities or more: the exponent b of the
    least-squares fit log p = a + b log v0, and the paper's same-method exponent at the angle
    under each reading."""
    paper = paper_table()
    paper_b = {}
    for (name, a), g in paper.groupby(["solver", "angle_deg"]):
        paper_b[(name, float(a) + 0.0)] = float(np.polyfit(np.log(g.v0_m_s), np.log(g.max_pressure_pa), 1)[0])
    rows = []
    for name, (column, _) in DEFINITIONS.items():
        for (solver, angle), g in cases.groupby(["solver", "angle_deg"]):
            v, p = g.v0.to_numpy(float), g[column].to_numpy(float)
            ok = np.isfinite(p) & (p > 0) & (v > 0)
            if len(set(v[ok])) < 2:
                continue
            b = float(np.polyfit(np.log(v[ok]), np.log(p[ok]), 1)[0])
            row = {"definition": name, "solver": solver, "angle_deg": angle, "v0s": " ".join(f"{x:g}" for x in
                                                                                              sorted(set(v[ok]))),
                   "exponent": b}
            for reading, sign in READINGS.items():
                row[f"paper_exponent_{reading}"] = paper_b.get((PAPER_SOLVER[solver], float(sign * angle) + 0.0),
                                                               np.nan)
            rows.append(row)
    return pd.DataFrame(rows, columns=["definition", "solver", "angle_deg", "v0s", "exponent",
                                       *[f"paper_exponent_{r}" for r in READINGS]])


def impact_stage_sensitivity(cases: pd.DataFrame, grid: dict, reading: str) -> pd.DataFrame:
    """The impact-stage peak for each averaging time k and stage length T of the grid: per k, T
    and solver, the cases it could be computed for (the record must hold the stage and half a
    window after it), the median |ours/paper - 1|, and over the velocities the worst R^2 of our
    linear fit against the angle, the slope signs that agree with the paper's and the median
    ratio at each v0."""
    paper = paper_lookup(reading)
    rows = []
    for k in SENSITIVITY_K:
        for T in SENSITIVITY_T:
            values = cases.assign(p=[grid.get((c, k, T), np.nan) for c in cases.case])
            for solver, g in values.groupby("solver"):
                same = np.array([paper.get((PAPER_SOLVER[solver], float(v), float(a) + 0.0), np.nan)
                                 for v, a in zip(g.v0, g.angle_deg)])
                ratio = g.p.to_numpy(float) / same
                ok = np.isfinite(ratio)
                err = float(np.median(np.abs(ratio[ok] - 1))) if ok.any() else np.nan
                entry = {"k": k, "T": T, "solver": solver, "reading": reading, "n_cases": int(ok.sum()),
                         "n_cases_in_sweep": int(len(g)), "median_abs_rel_diff_vs_paper": err}
                r2s, signs = [], 0
                for v0, h in g.assign(same=same).groupby("v0"):
                    slope, r2 = linear_fit(h.angle_deg.to_numpy(float), h.p.to_numpy(float))
                    pslope, _ = linear_fit(h.angle_deg.to_numpy(float), h.same.to_numpy(float))
                    r2s.append(r2)
                    signs += bool(np.isfinite(slope) and np.sign(slope) == np.sign(pslope))
                    rr = h.p.to_numpy(float) / h.same.to_numpy(float)
                    entry[f"median_ratio_v{v0:g}"] = float(np.nanmedian(rr)) if np.isfinite(rr).any() else np.nan
                entry["r2_linear_min"] = float(np.nanmin(r2s)) if np.isfinite(r2s).any() else np.nan
                entry["n_v0_slope_sign_agrees"] = signs
                rows.append(entry)
    return pd.DataFrame(rows)


# --- Figure 7 ---------------------------------------------------------------------------------
READING_LABEL = {"text": "α as its text defines it", "mirrored": "its α read mirrored (our α = its −α)"}


def figure7(vs: pd.DataFrame, root: Path, reading: str = DEFAULT_READING) -> pd.DataFrame:
    """Figure 7: the definition's peak against the angle, a panel per v0, the paper's values as
    markers under ``reading``; returns the plotted numbers."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paper = paper_table()
    sign = READINGS[reading]
    v0s = sorted(set(vs.v0.astype(float))) or sorted(set(paper.v0_m_s.astype(float)))
    fig, axes = plt.subplots(1, len(v0s), figsize=(4.2 * len(v0s), 3.9), squeeze=False)
    rows = []
    definition = vs.definition.iloc[0] if len(vs) else DEFAULT_DEFINITION
    for ax, v0 in zip(axes[0], v0s):
        for solver, spec in solvers.SPECS.items():
            g = vs[(vs.solver == solver) & (vs.v0 == v0)].sort_values("angle_deg")
            if len(g):
                line, = ax.plot(g.angle_deg, g.ours_pa / 1e3, spec.line_style, lw=1.6,
                                label=f"wallimpact {spec.title}")
                unc = g.ours_uncertainty_pa.to_numpy(float)
                if np.isfinite(unc).any():  # the GCI of the study scene nearest each case
                    ax.errorbar(g.angle_deg, g.ours_pa / 1e3, yerr=np.nan_to_num(unc) / 1e3, fmt="none",
                                ecolor=line.get_color(), elinewidth=0.8, capsize=2, alpha=0.7)
                rows += [{"series": f"wallimpact_{solver}", "v0": v0, "angle_deg": a, "pressure_pa": p,
                          "uncertainty_pa": u} for a, p, u in zip(g.angle_deg, g.ours_pa, unc)]
        for spec in solvers.SPECS.values():
            name = spec.paper_counterpart
            g = paper[(paper.solver == name) & (paper.v0_m_s == v0)]
            ours_angle = sign * g.angle_deg.to_numpy(float) + 0.0  # the paper's column alpha is our sign * alpha
            order = np.argsort(ours_angle)
            ax.plot(ours_angle[order], g.max_pressure_pa.to_numpy(float)[order] / 1e3, spec.marker, ms=4, mfc="none",
                    label=f"paper {name}")
            rows += [{"series": f"paper_{name}", "v0": v0, "angle_deg": a, "pressure_pa": p, "reading": reading}
                     for a, p in zip(ours_angle[order], g.max_pressure_pa.to_numpy(float)[order])]
        ax.set_title(f"v0 = {v0:g} m/s")
        ax.set_xlabel("wall angle α [deg] (> 0: the wall leans over the water)")
        ax.set_ylabel("maximum wall pressure [kPa]")
        ax.set_xlim(47, -47)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8, title=f"paper: {READING_LABEL[reading]}", title_fontsize=7)
    has_unc = "ours_uncertainty_pa" in vs and np.isfinite(vs.ours_uncertainty_pa.to_numpy(float)).any()
    fig.suptitle(f"Figure 7: maximum wall pressure ({definition} peak"
                 + ("; error bars: GCI of the study's nearest scene" if has_unc else "") + ")", fontsize=10)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        save_figure(fig, root / f"figure7.{ext}", dpi=150)
    plt.close(fig)
    data = pd.DataFrame(rows)
    write_csv(data, root / "figure7.csv", index=False)
    return data


# --- the report -------------------------------------------------------------------------------
def fingerprint(cases: pd.DataFrame) -> str:
    """Of the set of cases a report is made from: their ids and config hashes."""
    text = "\n".join(sorted(f"{c}:{h}" for c, h in zip(cases.case, cases.config_hash)))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def report_folder(root: Path, fp: str, force: bool) -> Path:
    """Where a report with fingerprint ``fp`` goes: ``root`` when it holds no report or one of the
    same cases (or ``force``), else ``root/report-<fp>``."""
    existing = root / "summary.json"
    if force or not existing.exists():
        return root
    try:
        import json
        old = json.loads(existing.read_text()).get("cases_fingerprint")
    except (OSError, ValueError):
        old = None
    if old == fp:
        return root
    out = root / f"report-{fp}"
    out.mkdir(exist_ok=True)
    return out


def make_report(root: str | Path, definition: str = DEFAULT_DEFINITION, echo=print,
                uncertainty: str | Path | None = None, reading: str = DEFAULT_READING, force: bool = False) -> dict:
    """Write every report file of the sweep at root; return the summary.

    ``uncertainty``: the gci.csv of a study (:mod:`wallimpact.study`) whose scenes give each
    case's numerical uncertainty; ``reading``: how the paper's angle axis is read in Figure 7,
    table1.csv's comparison and the targets (both readings are in sensor_definitions.csv)."""
    if definition not in DEFINITIONS:
        raise ValueError(f"definition: {definition!r} is not allowed; expected one of {', '.join(DEFINITIONS)}")
    if reading not in READINGS:
        raise ValueError(f"reading: {reading!r} is not allowed; expected one of {', '.join(READINGS)}")
    root = Path(root)
    cases, skipped, grid = load_cases(root)
    for s in skipped:
        echo(f"skipped {s['file']}: {s['reason']}")
    if cases.empty:
        raise FileNotFoundError(f"{root}: no complete case files under {root / 'cases'}")
    cases = cases.sort_values(["solver", "v0", "angle_deg"], ascending=[True, True, False])
    cases = attach_uncertainty(cases, uncertainty)
    fp = fingerprint(cases)
    out = report_folder(root, fp, force)
    if out != root:
        echo(f"{root}/summary.json was made from other cases; this report goes to {out} (--force replaces it)")
    write_csv(cases, out / "table1_long.csv", index=False)
    column = DEFINITIONS[definition][0]
    wide = cases.pivot_table(index=["solver", "v0"], columns="angle_deg", values=column)
    wide = wide[sorted(wide.columns, reverse=True)]
    wide.columns = [f"{a:+g}" for a in wide.columns]
    write_csv(wide.round(1), out / "table1.csv")
    both = pd.concat([compare_with_paper(cases, definition, r) for r in READINGS], ignore_index=True)
    write_csv(both, out / "table1_vs_paper.csv", index=False)
    vs = both[both.reading == reading]
    figure7(vs, out, reading)
    sensors = sensor_comparison(cases)
    write_csv(sensors, out / "sensor_definitions.csv", index=False)
    sens = impact_stage_sensitivity(cases, grid, reading)
    write_csv(sens, out / "impact_stage_sensitivity.csv", index=False)
    scaling = velocity_scaling(cases)
    write_csv(scaling, out / "velocity_scaling.csv", index=False)
    overall = overall_sensor_errors(cases, reading)
    etr = evaluate_end_time_rule(sorted(root / "cases" / f"{c}.h5" for c in cases.case))
    write_csv(etr, out / "end_time_rule.csv", index=False)
    air = write_air_report(root, out, cases.case)
    agree = agreement(vs)
    summary = {"definition": definition, "definition_text": DEFINITIONS[definition][1],
               "impact_stage_k": IMPACT_K, "impact_stage_T": IMPACT_T,
               "reading": reading, "reading_text": READING_LABEL[reading],
               "n_cases": int(len(cases)), "cases_fingerprint": fp,
               "skipped_files": skipped, "agreement": agree,
               "agreement_other_reading": {r: agreement(both[both.reading == r]) for r in READINGS if r != reading},
               "targets": targets(agree), "angle_reading_evidence": reading_evidence(sensors, definition),
               "velocity_exponents": _exponent_summary(scaling),
               "sensor_definitions_median_abs_rel_diff_vs_paper": {k: float(v) for k, v in overall.items()},
               "best_sensor_definition": str(overall.index[0]) if len(overall) else None,
               "end_time_rule": rule_summary(etr), "air": _air_summary(air)}
    write_json(out / "summary.json", summary)
    echo(format_summary(summary))
    summary["folder"] = str(out)
    return summary


def _air_summary(air: pd.DataFrame) -> dict:
    """The cases with trapped air: how many, and per solver and v0 the range of the first pocket's
    largest gauge pressure (air_pockets.csv has every case)."""
    if air.empty:
        return {"cases_with_air": 0}
    out = {"cases_with_air": int(len(air)), "first_pocket_max_pressure_pa": {}}
    for (solver, v0), g in air.dropna(subset=["max_pressure_pa"]).groupby(["solver", "v0"], dropna=False):
        key = f"{solver} v0={v0:g}" if np.isfinite(v0) else f"{solver} custom scenes"
        out["first_pocket_max_pressure_pa"][key] = [float(g.max_pressure_pa.min()), float(g.max_pressure_pa.max())]
    return out


def _exponent_summary(scaling: pd.DataFrame) -> dict:
    """Per definition and solver: the median exponent over the angles, ours and the paper's."""
    out = {}
    for (name, solver), g in scaling.groupby(["definition", "solver"]):
        out.setdefault(name, {})[solver] = {
            "median_exponent": float(g.exponent.median()),
            **{f"paper_median_exponent_{r}": float(g[f"paper_exponent_{r}"].median()) for r in READINGS}}
    return out


def format_summary(summary: dict) -> str:
    lines = [f"compared with the paper's Table 1 using the {summary['definition']} peak, the paper's angles "
             f"{summary['reading']} ({summary['n_cases']} cases):"]
    for v0, entry in summary["agreement"].items():
        for solver in solvers.NAMES:
            if solver not in entry:
                continue
            e = entry[solver]

            def fmt(key, spec, e=e):
                return "-" if e.get(key) is None else format(e[key], spec)
            lines.append(f"  {v0:7s} {solver}: median |ours/paper-1| {fmt('median_abs_rel_diff_vs_paper', '.0%')}, "
                         f"max {fmt('max_abs_rel_diff_vs_paper', '.0%')}; slope {fmt('slope_pa_per_deg', '.0f')} "
                         f"Pa/deg (paper {fmt('paper_slope_pa_per_deg', '.0f')}), R2 {fmt('r2_linear', '.2f')}")
        if "median_abs_sph_over_vof_minus_1" in entry:
            lines.append(f"  {v0:7s} median |SPH/VOF-1| {entry['median_abs_sph_over_vof_minus_1']:.0%} "
                         f"(paper: {entry['paper_median_abs_sph_over_flow3d_minus_1']:.0%})")
    ev = summary.get("angle_reading_evidence", {})
    if ev.get("why"):
        lines.append(f"  the evidence supports reading the paper's angles {ev['supported_reading']}: {ev['why']}")
    t = summary.get("targets", {})
    if t:
        missed = [k for k, v in t["groups"].items() if not all(x for n, x in v.items() if n.endswith("met"))]
        lines.append("  targets: all met" if t["all_met"] else f"  targets missed in: {', '.join(missed)}")
    air = summary.get("air", {})
    if air.get("cases_with_air"):
        ranges = ", ".join(f"{k} {lo / 1e3:.0f}-{hi / 1e3:.0f} kPa"
                           for k, (lo, hi) in air.get("first_pocket_max_pressure_pa", {}).items())
        lines.append(f"  trapped air in {air['cases_with_air']} cases (air_pockets.csv): the first pocket's largest "
                     f"gauge pressure {ranges}")
    return "\n".join(lines)
