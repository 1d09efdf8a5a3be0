"""Two sweeps case by case: what a change of model or setting does to every peak definition.

``wallimpact compare BASE OTHER`` reads the two sweeps' ``table1_long.csv`` (written by the
report in each folder, so nothing is re-run and nothing is re-read from the HDF5 files; a report
that went to ``report-<fingerprint>/`` is compared by naming that folder), pairs the cases of the
same solver, angle and v0 (a sweep with two cases of one — another setting swept too — is
refused), and writes one row per pair: the ratio OTHER / BASE of each peak definition, the impulse
and the peak force (NaN where BASE's value is 0).  Cases only one of the two sweeps has are left out
and counted.  The summary gives the median ratios per solver and v0, and per solver and sign of the
angle; where BASE carries its grid-convergence uncertainty (the ``gci_*`` columns of a sweep run with
``--uncertainty``) it also counts, per quantity, the cases whose ratio is within that band or 2%,
whichever is larger (``<quantity>_within_band``): the equal-accuracy test of a faster method against
BASE.  ``--spread DIR`` (repeatable) names reported sweeps of BASE's own method with one setting
moved (configs/vof_paper_cfl045.yaml and vof_paper_cfl055.yaml: the explicit VOF step at a time
step 10% shorter and longer): a case's spread is the largest |DIR / BASE - 1| over them, how far
the reference moves by itself under a change that should not matter, and the cases that have one
are also counted within max(GCI, 2%, spread) (``<quantity>_within_band_with_spread``).  A case
whose spread is itself within the GCI band or 2% is one the reference reproduces at that band
(``<quantity>_reproducible``): there the band alone is the test, and the summary counts those cases
and how many of them the other sweep meets; where the spread is wider, a band the reference itself
misses under an immaterial change cannot tell a faster method's error from that sensitivity.
Typical use: the alpha > 0 half of Table 1 with trapped air against the same cases without it
(``configs/table1_air.yaml`` against ``configs/table1.yaml``), or the VOF at the paper's c0 against
c0 = 120 m/s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .files import write_csv

KEY = ["solver", "angle_deg", "v0"]
QUANTITIES = {"impact_stage": "impact_stage_pa", "window_mean": "window_mean_peak_pa",
              "quasi_static": "quasi_static_peak_pa", "quasi_static_scaled": "qs_scaled_pa",
              "instantaneous": "peak_pressure_pa", "sampled": "sampled_peak_pa", "footprint": "footprint_peak_pa",
              "peak_force": "peak_force_n_per_m", "impulse": "impulse_n_s_per_m"}
# BASE's grid-convergence index of each quantity (report.py, from the study's nearest scene)
GCI = {"impact_stage": "gci_impact_stage", "quasi_static": "gci_quasi_static_peak",
       "quasi_static_scaled": "gci_quasi_static_scaled", "instantaneous": "gci_peak_pressure",
       "peak_force": "gci_peak_force", "impulse": "gci_impulse"}
BAND_FLOOR = 0.02  # the band of a quantity whose GCI is smaller: 2%


def _table(root: Path, label: str) -> pd.DataFrame:
    path = Path(root) / "table1_long.csv"
    head = f"{label}: {str(root)!r} is not allowed; expected a reported sweep's folder"
    if not path.is_file():
        raise FileNotFoundError(f"{head} (it has no table1_long.csv: `wallimpact report {root}` writes it)")
    try:
        t = pd.read_csv(path)
    except (OSError, UnicodeDecodeError, ValueError) as exc:  # pandas' empty/parse errors are ValueErrors
        raise ValueError(f"{head} (its table1_long.csv: {type(exc).__name__}: {exc})") from None
    missing = [c for c in KEY + ["case"] if c not in t.columns]
    if missing:
        raise ValueError(f"{head} (its table1_long.csv has no column {', '.join(missing)})")
    dup = t[t.duplicated(KEY, keep=False)]
    if not dup.empty:
        r = dup.iloc[0]
        raise ValueError(f"{label}: {str(root)!r} is not allowed; expected one case per solver, angle and v0 "
                         f"({len(dup)} cases share one, e.g. {r.solver} at {r.angle_deg:+g} deg, {r.v0:g} m/s: "
                         f"{', '.join(dup[(dup[KEY] == r[KEY]).all(axis=1)].case)})")
    return t


def _spreads(base: pd.DataFrame, spreads, cols: list[str]) -> pd.DataFrame:
    """Per case of BASE that every sweep of ``spreads`` has: the largest |spread / BASE - 1| of
    each quantity (column ``<name>_spread``; NaN where a spread sweep lacks the quantity or BASE is
    0); an empty frame without spreads."""
    if not spreads:
        return pd.DataFrame(columns=KEY)
    m = base[KEY + cols]
    names = {n: c for n, c in QUANTITIES.items() if c in cols}
    out = None
    for d in spreads:
        t = _table(Path(d), "--spread").reindex(columns=KEY + cols)  # a quantity it lacks: NaN
        j = m.merge(t, on=KEY, suffixes=("", "_s"))
        dev = j[KEY].assign(**{f"{n}_spread": (j[f"{c}_s"] / j[c].replace(0.0, np.nan) - 1.0).abs()
                               for n, c in names.items()})
        if out is None:
            out = dev
            continue
        out = out.merge(dev, on=KEY, suffixes=("", "_n"))
        for n in names:  # np.maximum keeps a NaN: a spread needs every sweep
            out[f"{n}_spread"] = np.maximum(out[f"{n}_spread"], out.pop(f"{n}_spread_n"))
    return out


def compare_sweeps(base: str | Path, other: str | Path, spreads=()) -> tuple[pd.DataFrame, dict]:
    """(one row per case the two sweeps share: the quantities of both and their ratios,
    a summary: per solver and v0 the median ratio of each quantity, and the unmatched counts).
    ``spreads``: folders of BASE's method with a setting moved (module docstring)."""
    a, b = _table(Path(base), "BASE"), _table(Path(other), "OTHER")
    cols = [c for c in QUANTITIES.values() if c in a.columns and c in b.columns]
    gcis = [GCI[n] for n, c in QUANTITIES.items() if c in cols and GCI.get(n) in a.columns]
    m = a[KEY + ["case"] + cols + gcis].merge(b[KEY + ["case"] + cols], on=KEY, suffixes=("_base", "_other"))
    spread = _spreads(a, spreads, cols)
    if spreads:
        m = m.merge(spread, on=KEY, how="left")
    for name, col in QUANTITIES.items():
        if col in cols:
            m[f"{name}_ratio"] = m[f"{col}_other"] / m[f"{col}_base"].replace(0.0, np.nan)
    band, band_spread, spread_median = {}, {}, {}
    for name, col in QUANTITIES.items():
        if col in cols and GCI.get(name) in gcis:
            limit = m[GCI[name]].clip(lower=BAND_FLOOR)
            dev = (m[f"{name}_ratio"] - 1.0).abs()
            ok = dev <= limit
            m[f"{name}_within_band"] = ok
            known = m[GCI[name]].notna() & m[f"{name}_ratio"].notna()
            band[name] = {"within": int((ok & known).sum()), "of": int(known.sum())}
            if f"{name}_spread" in m.columns:
                sp = m[f"{name}_spread"]
                has = known & sp.notna()
                ok2 = dev <= np.maximum(limit, sp.fillna(0.0))
                m[f"{name}_within_band_with_spread"] = ok2.where(has)
                # where the reference reproduces itself within the band, the band alone is the test
                repro = has & (sp <= limit)
                m[f"{name}_reproducible"] = repro.where(has)
                band_spread[name] = {"within": int((ok2 & has).sum()), "of": int(has.sum()),
                                     "within_gci_band_alone": int((ok & has).sum()),
                                     "reproducible": int(repro.sum()),
                                     "within_gci_band_where_reproducible": int((ok & repro).sum())}
                spread_median[name] = float(sp[has].median()) if has.any() else float("nan")
    m = m.sort_values(KEY).reset_index(drop=True)
    ratios = [f"{n}_ratio" for n, c in QUANTITIES.items() if c in cols]
    medians = {f"{s} v0={v:g}": {r[:-6]: float(g[r].median()) for r in ratios}
               for (s, v), g in m.groupby(["solver", "v0"])}
    sign = np.where(m["angle_deg"] > 0, "alpha>0", "alpha<=0")
    by_sign = {f"{s} {k}": {r[:-6]: float(g[r].median()) for r in ratios}
               for (s, k), g in m.groupby([m["solver"], sign])}
    summary = {"base": str(base), "other": str(other), "n_pairs": int(len(m)),
               "only_in_base": int(len(a) - len(m)), "only_in_other": int(len(b) - len(m)),
               "median_ratio_other_over_base": medians, "median_ratio_by_sign_of_alpha": by_sign,
               "within_gci_band_or_2pct": band}
    if spreads:
        summary.update({"spreads": [str(d) for d in spreads], "median_spread": spread_median,
                        "within_gci_band_2pct_or_spread": band_spread})
    return m, summary


def check_comparison(base: str | Path, other: str | Path, spreads=()) -> tuple[pd.DataFrame, dict]:
    """The comparison, or one ValueError / FileNotFoundError line naming BASE, OTHER or --spread."""
    table, summary = compare_sweeps(base, other, spreads)
    if table.empty:
        raise ValueError(f"OTHER: {str(other)!r} is not allowed; expected a sweep with a case of the same solver, "
                         f"angle and v0 as one of BASE {str(base)!r} (they share none)")
    return table, summary


def write_comparison(table: pd.DataFrame, summary: dict, out: str | Path) -> dict:
    write_csv(table, Path(out), index=False)
    summary["file"] = str(out)
    return summary


def format_comparison(summary: dict) -> str:
    lines = [f"{summary['n_pairs']} cases in both ({summary['only_in_base']} only in {summary['base']}, "
             f"{summary['only_in_other']} only in {summary['other']}); median ratio other / base:"]
    for group, med in list(summary["median_ratio_other_over_base"].items()) + list(
            summary.get("median_ratio_by_sign_of_alpha", {}).items()):
        lines.append(f"  {group:13s} " + ", ".join(f"{k} {v:.3f}" for k, v in med.items()))
    band = summary.get("within_gci_band_or_2pct") or {}
    if band:
        lines.append("within base's GCI band or 2%: "
                     + ", ".join(f"{k} {v['within']}/{v['of']}" for k, v in band.items()))
    for name, v in (summary.get("within_gci_band_2pct_or_spread") or {}).items():
        lines.append(f"  with the spread of {', '.join(summary['spreads'])}: {name} {v['within']}/{v['of']} "
                     f"within max(GCI, 2%, spread) ({v['within_gci_band_alone']} within the GCI band or 2%; "
                     f"median spread {100 * summary['median_spread'][name]:.1f}%); of the "
                     f"{v['reproducible']} whose spread is within the GCI band or 2%, "
                     f"{v['within_gci_band_where_reproducible']} within that band")
    lines.append(f"  every case: {summary['file']}")
    return "\n".join(lines)
