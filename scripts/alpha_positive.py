"""The α > 0 half of reported sweeps: SPH against VOF, and each solver against the paper.

    python scripts/alpha_positive.py results/table1 results/table1_air

For each folder (a sweep's report: table1_long.csv, table1_vs_paper.csv, air_pockets.csv if any),
over the cases at α > 0: the median |SPH/VOF - 1| per v0 of every peak definition, matched case
by case (and of the first pocket's largest pressure, with air); per solver and v0, the median
|ours/paper - 1| of the impact-stage peak against the paper's same method and its slope with the
angle (least squares, Pa/deg), the paper's angles read mirrored (the reports' default).  Reads
the reports' CSV files only; it runs nothing.  docs/trapped-air.md quotes its output.
"""

import sys
from pathlib import Path

import numpy as np
import pandas as pd

PEAKS = {"impact-stage": "impact_stage_pa", "window mean": "window_mean_peak_pa",
         "quasi-static": "quasi_static_peak_pa", "instantaneous": "peak_pressure_pa",
         "peak force": "peak_force_n_per_m", "impulse": "impulse_n_s_per_m"}


def sph_over_vof(long: pd.DataFrame, columns: dict) -> pd.DataFrame:
    """Median |SPH/VOF - 1| per v0 (rows) and quantity (columns), cases matched by angle and v0."""
    key = ["angle_deg", "v0"]
    s = long[long.solver == "sph"].set_index(key)
    v = long[long.solver == "vof"].set_index(key)
    both = s.index.intersection(v.index)
    out = {name: (s.loc[both, col] / v.loc[both, col] - 1).abs().groupby(level="v0").median()
           for name, col in columns.items() if col in s and col in v}
    return pd.DataFrame(out)


def against_paper(vs_paper: pd.DataFrame) -> pd.DataFrame:
    d = vs_paper[(vs_paper.definition == "impact_stage") & (vs_paper.reading == "mirrored")
                 & (vs_paper.angle_deg > 0)]
    rows = []
    for (solver, v0), g in d.groupby(["solver", "v0"]):
        rows.append({"solver": solver, "v0": v0,
                     "median_abs_vs_paper": (g.ratio_to_paper_same_method - 1).abs().median(),
                     "slope_pa_per_deg": np.polyfit(g.angle_deg, g.ours_pa, 1)[0],
                     "paper_slope_pa_per_deg": np.polyfit(g.angle_deg, g.paper_same_method_pa, 1)[0]})
    return pd.DataFrame(rows)


def main(folders):
    pd.set_option("display.width", 160)
    for folder in map(Path, folders):
        long = pd.read_csv(folder / "table1_long.csv")
        long = long[long.angle_deg > 0]
        print(f"== {folder}: {len(long)} cases at alpha > 0")
        print("median |SPH/VOF - 1|:")
        table = sph_over_vof(long, PEAKS)
        pockets = folder / "air_pockets.csv"
        if pockets.exists():
            air = pd.read_csv(pockets)
            table["pocket's largest"] = sph_over_vof(air[air.angle_deg > 0], {"p": "max_pressure_pa"})["p"]
        print(table.round(3).to_string())
        print("impact-stage peak against the paper (mirrored):")
        print(against_paper(pd.read_csv(folder / "table1_vs_paper.csv")).round(3).to_string(index=False))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
