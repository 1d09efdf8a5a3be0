"""Reports from a synthetic set of case files reproduce known numbers (no solver runs)."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from wallimpact.output import CaseWriter
from wallimpact.paper import paper_table
from wallimpact.report import linear_fit, make_report


def _fake_case(root, solver, v0, angle, plateau, peak, dt=1e-3, nt=400, name=None):
    """A complete case file whose wall carries a plateau of ``plateau`` Pa from 0.02 s to the end of
    the record at every point (so that every windowed definition reads ``plateau``) and an
    instantaneous peak ``peak``, through the package's own writer."""
    import yaml
    t = np.arange(nt) * dt
    p = np.where(t[:, None] >= 0.02, plateau, 0.0) * np.ones((1, 5))
    force = p.sum(axis=1) * 0.1
    cfg = {"solver": solver, "scene": {"kind": "wall_impact", "angle_deg": float(angle), "v0": float(v0), "h0": 0.5},
           "fluid": {"rho0": 1000.0, "c0": 120.0}, "run": {"sample_dt": dt}, "probes": {"qs_window": 0.04},
           "sph": {"d0": 0.02}, "vof": {"dx": 0.02}}
    w = CaseWriter(root / "cases" / f"{name or f'{solver}_v{v0:g}_a{angle:+g}'}.h5")
    attrs = {"solver": solver, "angle_deg": float(angle), "v0": float(v0), "peak_pressure_pa": peak,
             "peak_time_s": 0.01, "peak_position_m": 0.1, "quasi_static_peak_pa": plateau, "peak_force_n_per_m": 1.0,
             "impulse_n_s_per_m": 2.0, "n_steps": 10, "wall_time_s": 1.0, "cpu_time_s": 1.0,
             "config_hash": f"{solver}{v0}{angle}", "n_particles" if solver == "sph" else "n_cells": 100,
             "config_yaml": yaml.safe_dump(cfg)}
    w.finish(attrs, {"wall": {"s": np.arange(5) * 0.1, "time": t, "pressure": p, "pressure_mean": p,
                              "pressure_instant": p, "force": force, "force_mean": force, "force_instant": force}})


def _paper_cases(root, reading, factor=1.1, peak_factor=10.0):
    """114 fake cases: ours = factor x the paper's same-method value at our angle under ``reading``."""
    sign = {"text": 1.0, "mirrored": -1.0}[reading]
    for _, r in paper_table().iterrows():
        solver = "sph" if r.solver == "SPH" else "vof"
        _fake_case(root, solver, r.v0_m_s, sign * r.angle_deg + 0.0, factor * r.max_pressure_pa,
                   peak_factor * factor * r.max_pressure_pa)


def test_every_windowed_definition_reads_a_plateau():
    """On a plateau every definition built on the interval means reads the plateau's height."""
    import tempfile
    from pathlib import Path

    import h5py

    from wallimpact.peaks import sensor_values
    with tempfile.TemporaryDirectory() as tmp:
        _fake_case(Path(tmp), "vof", 4.0, 0.0, 5e4, 6e4)
        with h5py.File(next(Path(tmp, "cases").glob("*.h5"))) as f:
            v = sensor_values(f)
    for key in ("quasi_static_peak_pa", "qs_scaled_pa", "sampled_peak_pa", "window_mean_peak_pa", "footprint_peak_pa",
                "impact_stage_pa"):
        assert v[key] == pytest.approx(5e4, rel=1e-12), key
    assert v["contact_time_s"] == pytest.approx(0.02)


@pytest.mark.parametrize("reading", ["text", "mirrored"])
def test_report_reproduces_known_ratios_under_both_readings(tmp_path, reading):
    """Cases made 1.1 x the paper's values under one reading of its angle axis: under that reading
    the report finds 10% everywhere, the paper's slope x 1.1, its R^2, a correlation of 1, and
    names that reading as the one the evidence supports; under the other reading the errors are
    larger and the correlation lower."""
    _paper_cases(tmp_path, reading)
    (tmp_path / "cases" / "sph_v9_a+0.h5").write_bytes(b"not an hdf5 file")  # named as skipped
    messages = []
    summary = make_report(tmp_path, definition="impact_stage", reading=reading, echo=messages.append)
    assert summary["n_cases"] == 114
    assert [s["file"] for s in summary["skipped_files"]] == ["sph_v9_a+0.h5"]
    assert any("skipped sph_v9_a+0.h5" in m for m in messages)
    for v0 in (2, 4, 6):
        e = summary["agreement"][f"v0={v0}"]
        for solver in ("sph", "vof"):
            g = e[solver]  # (the pressure maps are stored as float32: 7 digits)
            assert g["median_abs_rel_diff_vs_paper"] == pytest.approx(0.1, abs=1e-6)
            assert g["max_abs_rel_diff_vs_paper"] == pytest.approx(0.1, abs=1e-6)
            assert g["slope_pa_per_deg"] == pytest.approx(1.1 * g["paper_slope_pa_per_deg"], rel=1e-6)
            assert g["r2_linear"] == pytest.approx(g["paper_r2_linear"], abs=1e-6)
            assert g["correlation_with_paper"] == pytest.approx(1.0, abs=1e-6)
            assert g["slope_sign_agrees"] is True
        # SPH/VOF of ours equals the paper's SPH/Flow3D ratio, so their medians agree.
        assert e["median_abs_sph_over_vof_minus_1"] == pytest.approx(e["paper_median_abs_sph_over_flow3d_minus_1"],
                                                                     abs=1e-6)
    # the paper's own spread quoted in the issue: median SPH-vs-Flow3D 7%, 15%, 14%
    a = summary["agreement"]
    assert [round(a[f"v0={v}"]["paper_median_abs_sph_over_flow3d_minus_1"], 2) for v in (2, 4, 6)] == [0.07, 0.15, 0.14]
    ev = summary["angle_reading_evidence"]
    assert ev["supported_reading"] == reading
    other = "text" if reading == "mirrored" else "mirrored"
    assert ev["readings"][other]["correlation_max"] < 0 < ev["readings"][reading]["correlation_min"]
    # the targets: 10% error, the paper's own R^2 (0.93-0.98), but the solvers 7-15% apart as the paper's
    t = summary["targets"]["groups"]
    assert all(t[f"v0={v} {s}"]["median_error_met"] and t[f"v0={v} {s}"]["r2_met"] for v in (2, 4, 6)
               for s in ("sph", "vof"))
    for v in (2, 4, 6):
        assert t[f"v0={v} sph_vs_vof"]["met"] == (a[f"v0={v}"]["paper_median_abs_sph_over_flow3d_minus_1"] <= 0.15)
    other_e = summary["agreement_other_reading"][other]["v0=4"]["vof"]["median_abs_rel_diff_vs_paper"]
    assert other_e > 0.1
    wide = pd.read_csv(tmp_path / "table1.csv")
    assert list(wide.columns[:4]) == ["solver", "v0", "+45", "+40"] and len(wide) == 6
    vs = pd.read_csv(tmp_path / "table1_vs_paper.csv")
    assert set(vs.reading) == {"text", "mirrored"}
    assert np.allclose(vs[vs.reading == reading].ratio_to_paper_same_method, 1.1, rtol=1e-6)
    fig = pd.read_csv(tmp_path / "figure7.csv")
    assert set(fig.series) == {"wallimpact_sph", "wallimpact_vof", "paper_SPH", "paper_Flow3D"}
    # the paper's markers stand at our angle under the reading: 1.1 x the marker at every angle
    ours = fig[fig.series == "wallimpact_vof"].set_index(["v0", "angle_deg"]).pressure_pa
    marks = fig[fig.series == "paper_Flow3D"].set_index(["v0", "angle_deg"]).pressure_pa
    assert np.allclose(ours.sort_index(), 1.1 * marks.sort_index(), rtol=1e-6)
    assert (tmp_path / "figure7.png").stat().st_size > 0 and (tmp_path / "figure7.pdf").stat().st_size > 0
    sensors = pd.read_csv(tmp_path / "sensor_definitions.csv")
    assert set(sensors.reading) == {"text", "mirrored"} and "impact_stage" in set(sensors.definition)
    saved = json.loads((tmp_path / "summary.json").read_text())  # strict JSON: NaN would not parse
    assert saved["definition"] == "impact_stage" and saved["reading"] == reading
    # The instantaneous definition compares the peak attribute: 10 x.
    s2 = make_report(tmp_path, definition="instantaneous", reading=reading, echo=lambda m: None)
    assert s2["agreement"]["v0=2"]["sph"]["median_abs_rel_diff_vs_paper"] == pytest.approx(10.0, rel=1e-9)


def test_velocity_exponent_and_sensitivity_tables(tmp_path):
    """ours = 1.1 x the paper: our exponent of p ~ v0^b equals the paper's at every angle; the
    sensitivity table holds every (k, T) of its grid, and where the stage is long enough for a
    window to lie on the plateau (T >= k/2) the error is the 10% put in."""
    _paper_cases(tmp_path, "mirrored")
    make_report(tmp_path, definition="impact_stage", reading="mirrored", echo=lambda m: None)
    vs = pd.read_csv(tmp_path / "velocity_scaling.csv")
    g = vs[vs.definition == "impact_stage"]
    assert len(g) == 38 and np.allclose(g.exponent, g.paper_exponent_mirrored, atol=1e-6)
    sens = pd.read_csv(tmp_path / "impact_stage_sensitivity.csv")
    from wallimpact.report import SENSITIVITY_K, SENSITIVITY_T
    assert len(sens) == 2 * len(SENSITIVITY_K) * len(SENSITIVITY_T)
    # where the stage is at least half a window long, its last window lies wholly on the plateau
    full = sens[(sens.n_cases == 57) & (sens["T"] >= sens.k / 2)]
    assert len(full) > 0 and np.allclose(full.median_abs_rel_diff_vs_paper, 0.1, atol=1e-6)


def test_a_report_of_other_cases_goes_beside_the_committed_one(tmp_path):
    """A one-case smoke report in a folder that holds a full report does not replace it: it goes to
    report-<fingerprint>/, unless force."""
    _paper_cases(tmp_path, "mirrored")
    make_report(tmp_path, echo=lambda m: None)
    before = (tmp_path / "summary.json").read_text()
    for f in (tmp_path / "cases").glob("*.h5"):
        if f.name != "vof_v2_a+0.h5":
            f.unlink()
    messages = []
    s = make_report(tmp_path, echo=messages.append)
    assert (tmp_path / "summary.json").read_text() == before
    assert s["folder"] != str(tmp_path) and (tmp_path / Path(s["folder"]).name / "summary.json").exists()
    assert any("other cases" in m for m in messages)
    s = make_report(tmp_path, echo=lambda m: None, force=True)
    assert s["folder"] == str(tmp_path) and json.loads((tmp_path / "summary.json").read_text())["n_cases"] == 1


def test_linear_fit_exact_line():
    x = np.arange(-45, 50, 5.0)
    slope, r2 = linear_fit(x, 3.0 - 2.0 * x)
    assert abs(slope + 2.0) < 1e-12 and abs(r2 - 1.0) < 1e-12


def test_quasi_static_scaled_filters_a_collapse_pulse_at_the_paper_sound_speed(tmp_path):
    """At c0 = 1400 m/s, 10 h0/c0 is 3.6 ms; a 12 ms, 200 kPa pulse (the collapse of cavitated
    liquid) on a slow 10 kPa load survives a 5 ms running median but not the 40 ms floor of
    quasi_static_scaled, which keeps the load's top to 1% (the median of a window centred on a
    smooth peak is the value a quarter window away: exp(-(10 ms / 100 ms)^2) = 0.990)."""
    import h5py
    import yaml

    from wallimpact.peaks import QS_MIN_WINDOW_S, sensor_values
    dt = 1e-4
    t = np.arange(3000) * dt
    load = 1e4 * np.exp(-((t - 0.15) / 0.1) ** 2)
    p = np.repeat(load[:, None], 4, axis=1)
    p[600:720, 2] += 2e5  # 12 ms at one point
    for c0, window in ((1400.0, QS_MIN_WINDOW_S), (120.0, 10 * 0.5 / 120.0)):
        cfg = {"scene": {"kind": "wall_impact", "h0": 0.5}, "fluid": {"c0": c0}, "probes": {"qs_window": 0.005},
               "run": {"sample_dt": dt}}
        path = tmp_path / f"c{c0:g}.h5"
        with h5py.File(path, "w") as f:
            f.attrs["config_yaml"] = yaml.safe_dump(cfg)
            g = f.create_group("wall")
            g["time"], g["pressure_mean"], g["pressure_instant"], g["s"] = t, p, p, np.arange(4) * 0.1
        with h5py.File(path, "r") as f:
            v = sensor_values(f)
        assert v["qs_scaled_window_s"] == window
        assert 0.985e4 < v["qs_scaled_pa"] <= 1e4
        assert v["quasi_static_peak_pa"] > 2e5  # the raw definition (5 ms) from the series, not an attribute
    from wallimpact.peaks import quasi_static_peak
    assert quasi_static_peak(p, dt, 0.005)[0] > 2e5  # the probes.qs_window = 5 ms median keeps the pulse


def test_overall_sensor_error_is_the_median_over_the_cases():
    """The summary's per-definition error is the median over all 114 cases of |ours/paper - 1|
    (brute force on random ratios), not a median of per-group medians."""
    from wallimpact.peaks import DEFINITIONS
    from wallimpact.report import overall_sensor_errors
    rng = np.random.default_rng(7)
    paper = paper_table()
    rows, ratios = [], {}
    for _, r in paper.iterrows():
        row = {"solver": "sph" if r.solver == "SPH" else "vof", "v0": float(r.v0_m_s), "angle_deg": float(r.angle_deg)}
        for name, (column, _) in DEFINITIONS.items():
            k = rng.lognormal(0.0, 0.8 if row["solver"] == "sph" else 0.3)  # the solvers differ in spread
            ratios.setdefault(name, []).append(k)
            row[column] = k * r.max_pressure_pa
        rows.append(row)
    got = overall_sensor_errors(pd.DataFrame(rows), reading="text")
    for name in DEFINITIONS:
        assert abs(got[name] - np.median(np.abs(np.array(ratios[name]) - 1.0))) < 1e-12
    assert list(got.index) == sorted(got.index, key=lambda n: got[n])  # best first


def test_compare_pairs_cases_and_refuses_ambiguous_or_missing_tables_writing_nothing(tmp_path):
    """`wallimpact compare` on synthetic reported sweeps: the ratios are OTHER / BASE case by case
    (NaN where BASE is 0); a sweep with two cases of one solver, angle and v0, a folder with no
    table, a table without a key column or empty, and two sweeps with no case in common are each
    refused in one line, and the --out folder is not created."""
    from click.testing import CliRunner

    from wallimpact.cli import main

    def table(name, rows):
        d = tmp_path / name
        d.mkdir()
        pd.DataFrame(rows).to_csv(d / "table1_long.csv", index=False)
        return d

    row = {"solver": "vof", "v0": 2.0, "impact_stage_pa": 100.0, "impulse_n_s_per_m": 10.0, "peak_force_n_per_m": 0.0}
    base = table("base", [{**row, "case": "a", "angle_deg": 0.0}, {**row, "case": "b", "angle_deg": 10.0}])
    other = table("other", [{**row, "case": "a", "angle_deg": 0.0, "impact_stage_pa": 150.0,
                             "peak_force_n_per_m": 5.0}])
    r = CliRunner().invoke(main, ["compare", str(base), str(other), "--out", str(tmp_path / "c.csv")])
    assert r.exit_code == 0, r.output
    c = pd.read_csv(tmp_path / "c.csv")
    assert len(c) == 1 and c.impact_stage_ratio[0] == 1.5 and c.impulse_ratio[0] == 1.0
    assert np.isnan(c.peak_force_ratio[0])
    twice = table("twice", [{**row, "case": "a1", "angle_deg": 0.0}, {**row, "case": "a2", "angle_deg": 0.0}])
    elsewhere = table("elsewhere", [{**row, "case": "z", "angle_deg": 30.0}])
    (tmp_path / "empty").mkdir()
    keyless = table("keyless", [{k: v for k, v in row.items() if k != "v0"} | {"case": "a", "angle_deg": 0.0}])
    (tmp_path / "blank").mkdir()
    (tmp_path / "blank" / "table1_long.csv").write_text("")
    for args, start in (([str(base), str(twice)], "error: OTHER: "),
                        ([str(tmp_path / "empty"), str(other)], "error: BASE: "),
                        ([str(base), str(elsewhere)], "error: OTHER: "),
                        ([str(keyless), str(other)], "error: BASE: "),
                        ([str(base), str(tmp_path / "blank")], "error: OTHER: ")):
        r = CliRunner().invoke(main, ["compare", *args, "--out", str(tmp_path / "new" / "c.csv")])
        assert r.exit_code == 2 and r.output.startswith(start) and len(r.output.strip().splitlines()) == 1, r.output
        assert not (tmp_path / "new").exists()


def test_compare_spread_widens_the_band_by_how_far_the_reference_moves_by_itself(tmp_path):
    """`wallimpact compare BASE OTHER --spread S1 --spread S2`: a case's spread is the largest
    |S / BASE - 1| over the spread sweeps (here 6% from S2, not S1's 3%), and a case is within
    max(GCI, 2%, spread): OTHER at +5% is outside a 1% GCI band but inside the 6% spread; a case
    that only one spread sweep has gets no spread (NaN) and is not counted, and so does a quantity
    that one spread sweep lacks; a spread folder with two cases of one key is refused in one line."""
    from click.testing import CliRunner

    from wallimpact.cli import main

    def table(name, rows):
        d = tmp_path / name
        d.mkdir()
        pd.DataFrame(rows).to_csv(d / "table1_long.csv", index=False)
        return d

    row = {"solver": "vof", "v0": 2.0, "impact_stage_pa": 100.0, "gci_impact_stage": 0.01}
    base = table("base", [{**row, "case": "a", "angle_deg": 0.0}, {**row, "case": "b", "angle_deg": 45.0}])
    other = table("other", [{**row, "case": "a", "angle_deg": 0.0, "impact_stage_pa": 105.0},
                            {**row, "case": "b", "angle_deg": 45.0, "impact_stage_pa": 105.0}])
    s1 = table("s1", [{**row, "case": "a", "angle_deg": 0.0, "impact_stage_pa": 97.0},
                      {**row, "case": "b", "angle_deg": 45.0, "impact_stage_pa": 120.0}])
    s2 = table("s2", [{**row, "case": "a", "angle_deg": 0.0, "impact_stage_pa": 106.0}])
    r = CliRunner().invoke(main, ["compare", str(base), str(other), "--spread", str(s1), "--spread", str(s2),
                                  "--out", str(tmp_path / "c.csv")])
    assert r.exit_code == 0, r.output
    c = pd.read_csv(tmp_path / "c.csv").set_index("case_base")
    assert abs(c.impact_stage_spread["a"] - 0.06) < 1e-12 and np.isnan(c.impact_stage_spread["b"])
    assert not c.impact_stage_within_band["a"] and c.impact_stage_within_band_with_spread["a"] == 1.0
    assert "impact_stage 1/1 within max(GCI, 2%, spread) (0 within the GCI band or 2%" in r.output
    # a spread sweep without the quantity gives it no spread at all (not the other sweeps' alone)
    bare = table("bare", [{"solver": "vof", "v0": 2.0, "case": "a", "angle_deg": 0.0},
                          {"solver": "vof", "v0": 2.0, "case": "b", "angle_deg": 45.0}])
    r = CliRunner().invoke(main, ["compare", str(base), str(other), "--spread", str(s1), "--spread", str(bare),
                                  "--out", str(tmp_path / "c2.csv")])
    assert r.exit_code == 0, r.output
    assert pd.read_csv(tmp_path / "c2.csv").impact_stage_spread.isna().all()
    assert "impact_stage 0/0 within max(GCI, 2%, spread)" in r.output
    twice = table("twice", [{**row, "case": "a1", "angle_deg": 0.0}, {**row, "case": "a2", "angle_deg": 0.0}])
    r = CliRunner().invoke(main, ["compare", str(base), str(other), "--spread", str(twice),
                                  "--out", str(tmp_path / "new" / "c.csv")])
    assert r.exit_code == 2 and r.output.startswith("error: --spread: ") and len(r.output.strip().splitlines()) == 1
    assert not (tmp_path / "new").exists()


def test_compare_applies_the_band_alone_where_the_reference_reproduces_itself(tmp_path):
    """`compare --spread`: a case whose spread (1%, 0.5%) is within its band (GCI 1% -> the 2% floor)
    is one the reference reproduces, and there the band alone decides: OTHER at +3% is a miss
    although a wider spread elsewhere would excuse it, +1% is a hit; a case whose spread is 10% is
    not reproducible at 2% and is not counted among them."""
    from wallimpact.compare import compare_sweeps

    def table(name, values):
        d = tmp_path / name
        d.mkdir()
        pd.DataFrame([{"solver": "vof", "v0": 2.0, "case": c, "angle_deg": a, "impact_stage_pa": v,
                       "gci_impact_stage": 0.01} for c, a, v in values]).to_csv(d / "table1_long.csv", index=False)
        return d

    base = table("base", [("a", 0.0, 100.0), ("b", 45.0, 100.0), ("c", -45.0, 100.0)])
    other = table("other", [("a", 0.0, 103.0), ("b", 45.0, 105.0), ("c", -45.0, 101.0)])
    s1 = table("s1", [("a", 0.0, 101.0), ("b", 45.0, 110.0), ("c", -45.0, 99.5)])
    m, summary = compare_sweeps(base, other, [s1])
    m = m.set_index("case_base")
    assert list(m.impact_stage_reproducible[["a", "b", "c"]]) == [True, False, True]
    s = summary["within_gci_band_2pct_or_spread"]["impact_stage"]
    assert (s["reproducible"], s["within_gci_band_where_reproducible"]) == (2, 1)
    assert (s["within"], s["of"]) == (2, 3)  # b within its 10% spread, a outside max(2%, 1%)
