"""The trapped air of a sweep's cases, from their files alone: a table and a figure.

For every case whose file has an ``/air`` group (``air.model`` adiabatic, or auto where a pocket
can seal; wallimpact.air), ``air_pockets.csv`` gives the first pocket the block seals (the one
under the overhang at alpha > 0): when it sealed and with what volume, its largest gauge pressure
and smallest volume, how and when it ended (live at the end of the run, vented, merged, vapour,
gone), and how many pockets the run sealed in all.  ``air_pressure.png`` draws that pocket's
gauge pressure against the time since first contact, one panel per v0, one line per angle.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pandas as pd

from .air import first_sealed
from .files import read_attrs, save_figure, write_csv

COLUMNS = ["case", "solver", "angle_deg", "v0", "pockets_sealed", "t_sealed_s", "v_sealed_m2",
           "max_pressure_pa", "min_volume_m2", "how_ended", "t_ended_s", "max_pressure_any_pa"]


def first_pocket(f) -> dict | None:
    """The first pocket sealed in an open result file (the lowest id on a tie): its row of
    air_pockets.csv, with its id; None without pockets."""
    a = f["air"]
    ids = a["pocket_id"][:]
    k = first_sealed(ids, a["t_sealed"][:])
    if k < 0:
        return None
    return {"id": int(ids[k]), "t_sealed_s": float(a["t_sealed"][k]), "v_sealed_m2": float(a["v_sealed"][k]),
            "max_pressure_pa": float(a["max_pressure"][k]), "min_volume_m2": float(a["min_volume"][k]),
            "how_ended": a["how_ended"][k].decode(), "t_ended_s": float(a["t_ended"][k]),
            "max_pressure_any_pa": float(np.max(a["max_pressure"][:]))}


def fill_first_pocket(f, attrs: dict) -> dict:
    """``attrs`` (a result file's summary) with air_first_pocket_max_pa taken from the file's /air/
    table where the summary lacks it (files written before the summary had it)."""
    if "air_first_pocket_max_pa" not in attrs and "air" in f:
        first = first_pocket(f)
        attrs["air_first_pocket_max_pa"] = first["max_pressure_pa"] if first else float("nan")
    return attrs


def air_table(root: str | Path, case_names) -> tuple[pd.DataFrame, dict]:
    """(one row per case with an /air group, {case: (time since contact, pressure) of its first
    pocket}); cases without air are left out."""
    rows, series = [], {}
    for name in case_names:
        path = Path(root, "cases", f"{name}.h5")
        with h5py.File(path, "r") as f:
            if "air" not in f:
                continue
            attrs = read_attrs(f)
            first = first_pocket(f)
            row = {"case": name, "solver": attrs.get("solver"), "angle_deg": attrs.get("angle_deg", np.nan),
                   "v0": attrs.get("v0", np.nan), "pockets_sealed": int(attrs.get("air_pockets_sealed", 0))}
            if first is not None:
                row.update({k: v for k, v in first.items() if k != "id"})
                a = f["air"]
                mine = a["record_pocket_id"][:] == first["id"]
                contact = attrs.get("contact_time_s", np.nan)
                t0 = contact if np.isfinite(contact) else first["t_sealed_s"]
                series[name] = (a["time"][:][mine] - t0, a["pressure"][:][mine])
            rows.append(row)
    return pd.DataFrame(rows, columns=COLUMNS), series


def air_figure(table: pd.DataFrame, series: dict, path: Path) -> Path | None:
    """The first pocket's gauge pressure against the time since contact: one panel per solver
    (rows) and v0 (columns), one line per wall angle; the panels of one v0 share their axes."""
    if table.empty or not series:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    v0s = sorted(table.v0.dropna().unique()) or [np.nan]
    solvers = sorted(table.solver.dropna().unique()) or [None]
    fig, axes = plt.subplots(len(solvers), len(v0s), figsize=(4.2 * len(v0s), 3.0 * len(solvers) + 0.6),
                             squeeze=False, sharex="col", sharey="col")
    cmap = plt.get_cmap("viridis")
    angles = sorted(table.angle_deg.dropna().unique())
    for i, solver in enumerate(solvers):
        for ax, v0 in zip(axes[i], v0s):
            rows = table if solver is None else table[table.solver == solver]
            rows = rows[rows.v0 == v0] if np.isfinite(v0) else rows
            for _, r in rows.sort_values("angle_deg").iterrows():
                if r.case not in series:
                    continue
                t, p = series[r.case]
                if np.isfinite(r.angle_deg):  # the paper's scene: one colour per wall angle
                    colour, label = cmap(angles.index(r.angle_deg) / max(len(angles) - 1, 1)), f"{r.angle_deg:+g}°"
                else:  # a custom scene
                    colour, label = "0.3", r.case
                ax.plot(t * 1e3, p / 1e3, color=colour, lw=1.0, label=label)
            ax.axhline(0.0, color="0.6", lw=0.5)
            where = f"v0 = {v0:g} m/s" if np.isfinite(v0) else "custom scene"
            ax.set_title(where if solver is None else f"{str(solver).upper()}, {where}", fontsize=9)
            if i == len(solvers) - 1:
                ax.set_xlabel("time since first contact [ms]")
        axes[i][0].set_ylabel("pocket gauge pressure [kPa]")
    axes[0][-1].legend(fontsize=7, ncol=2, title="wall angle", title_fontsize=7)
    fig.suptitle("The pocket the block seals under the overhang (adiabatic air)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return path


def write_air_report(root: str | Path, out: Path, case_names) -> pd.DataFrame:
    """air_pockets.csv and air_pressure.png under ``out`` when any case has air; the table."""
    table, series = air_table(root, case_names)
    if not table.empty:
        write_csv(table, out / "air_pockets.csv", index=False)
        air_figure(table, series, out / "air_pressure.png")
    return table
