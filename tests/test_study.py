"""The speed-accuracy study, the fidelity presets and the end-time rule."""

import json

import h5py
import numpy as np
import pandas as pd
import pytest

from wallimpact import config as C
from wallimpact.end_time import StopRule
from wallimpact.runner import run_case
from wallimpact.study import expand_study, run_study, study_report

TINY_STUDY = {
    "name": "tiny",
    "fidelity": "smoke",
    "scene": {"length": 0.5},
    "run": {"t_end": 0.04},
    "study": {
        "solvers": ["sph", "vof"],
        "scenes": [{"angle_deg": 0, "v0": 4}, {"angle_deg": -45, "v0": 4}],
        "refine": {"sph.d0": [0.08, 0.04, 0.02], "vof.dx": [0.08, 0.04, 0.02]},
        "vary": {"fluid.c0": [120], "sph.cfl": [0.125]},
    },
}


def test_expand_study_one_choice_at_a_time_and_shared_cases_run_once():
    name, cases, rows = expand_study(TINY_STUDY)
    assert name == "tiny"
    # Per scene: SPH base (= d0 0.04 of the ladder) + 2 more levels + c0 + cfl; VOF base + 2 levels + c0.
    assert len(cases) == 2 * (5 + 4)
    assert len(rows) == 2 * (6 + 5)  # the base and its ladder level are two rows of one case
    sph_cfl = [r for r in rows if r.key == "sph.cfl"]
    assert {r.solver for r in sph_cfl} == {"sph"}  # a key of the SPH section is not varied for VOF
    by_id = {c.id: c for c in cases}
    fine = [r for r in rows if r.solver == "sph" and r.key == "sph.d0" and r.value == 0.02][0]
    cfg = by_id[fine.case].config
    assert cfg.sph.d0 == 0.02 and cfg.probes.spacing <= 0.02  # probes refined with the particles
    assert cfg.fluid.c0 == 60.0  # the rest of the base (the smoke preset) is kept


def test_a_preset_varied_for_one_solver_only():
    tree = json.loads(json.dumps(TINY_STUDY))
    tree["study"]["vary"] = {"vof.fidelity": ["standard"], "fidelity": ["fast"]}
    _, cases, rows = expand_study(tree)
    by_id = {c.id: c for c in cases}
    presets = [r for r in rows if r.group == "fidelity"]
    # every solver gets `fast`, only VOF gets `standard`; both in the one preset group
    assert sorted((r.solver, r.value) for r in presets if r.scene == "a+0_v4") == \
        [("sph", "fast"), ("vof", "fast"), ("vof", "standard")]
    std = [by_id[r.case].config for r in presets if r.value == "standard"]
    assert all(c.solver == "vof" and c.vof.dx == 0.01 and c.fluid.c0 == 240.0 for c in std)
    assert all(c.run.t_end == 0.04 for c in std)  # the file's explicit keys still win over the preset
    # each row names the preset its case is: the base's own (smoke here), the varied ones, else none
    assert {r.preset for r in rows if r.group == "base"} == {"smoke"}
    assert all(r.preset == r.value for r in presets)
    assert {r.preset for r in rows if r.group not in ("base", "fidelity")} == {""}
    custom = json.loads(json.dumps(tree))
    custom.pop("fidelity")
    assert {r.preset for r in expand_study(custom)[2] if r.group == "base"} == {""}  # no preset, none named


@pytest.mark.parametrize("study, key", [
    ({"refine": {"sph.d0": [0.04, 0.02]}}, "study.refine.sph.d0"),
    ({"refine": {"scene.gap": [0.01, 0.02, 0.04]}}, "study.refine.scene.gap"),
    ({"vary": {"fluid.c0": [-1]}}, "study.vary.fluid.c0"),
    ({"scenes": [{"angle_deg": 60}]}, "study.scenes[0]"),
    ({"bogus": 1}, "study.bogus"),
    ({"vary": {"vof.fidelity": ["best"]}}, "study.vary.vof.fidelity"),
])
def test_bad_study_sections_are_one_line_naming_the_key(study, key):
    tree = json.loads(json.dumps(TINY_STUDY))
    tree["study"].update(study)
    with pytest.raises(C.ConfigError) as exc:
        expand_study(tree)
    assert str(exc.value).startswith(key) and "\n" not in str(exc.value)


def test_tiny_study_end_to_end(tmp_path):
    # (its coarsest SPH level, d0 = 0.08 m, has 6 particles across h0: below the sanity check, on purpose)
    status = run_study(TINY_STUDY, out=tmp_path, jobs=1, echo=lambda m: None, checks=False)
    assert status["n_failed"] == 0 and status["n_complete"] == 18
    root = tmp_path / "tiny"
    summary = study_report(root, echo=lambda m: None)
    df = pd.read_csv(root / "study.csv")
    # The reference of each scene and solver is its finest level, and every row's error is its
    # value over the reference's, less one (recomputed here from the rows' own values).
    for _, g in df.groupby(["solver", "scene"]):
        ref = g[(g.group == "refine") & (g.value.astype(float) == 0.02)]
        assert len(ref) == 1 and (g.reference_case == ref.case.iloc[0]).all()
        for q, short in (("peak_force_n_per_m", "peak_force"), ("impulse_n_s_per_m", "impulse")):
            assert np.allclose(g[f"err_{short}"], g[q] / ref[q].iloc[0] - 1.0, rtol=1e-12, atol=1e-15)
    # Costs are recorded and finer runs cost more elements.
    sph = df[(df.solver == "sph") & (df.group == "refine")].sort_values("value")
    assert (np.diff(sph.groupby("value").elements.first().to_numpy()) < 0).all()
    assert df.wall_time_s.gt(0).all() and df.n_steps.gt(0).all()
    gt = pd.read_csv(root / "gci.csv")
    assert set(gt.quantity) == {"peak_pressure", "quasi_static_peak", "quasi_static_scaled", "peak_force", "impulse"}
    assert len(gt) == 2 * 2 * 5  # solvers x scenes x quantities, one trio each
    # every GCI row is the GCI procedure applied to the three levels it names
    from wallimpact.uncertainty import gci
    for _, r in gt.iterrows():
        res = gci([r.h_fine, r.h_medium, r.h_coarse], [r.phi_fine, r.phi_medium, r.phi_coarse])
        assert res.gci_fine == pytest.approx(r.gci_fine, rel=1e-12, nan_ok=True)
    for f in ("pareto_sph.png", "pareto_vof.png", "convergence_sph.png", "convergence_vof.png",
              "end_time_rule.csv", "study_summary.json"):
        assert (root / f).stat().st_size > 0
    assert summary["n_complete"] == 18
    # The window table: at the runs' own probes.qs_window it is their recorded quasi-static peak,
    # and its error is against the paper's Table 1 value of the counterpart method, its angles
    # read as the reports read them (mirrored: our -45 deg is the paper's +45 deg column).
    from wallimpact.paper import paper_table
    qw = pd.read_csv(root / "qs_windows.csv")
    assert len(qw) == len(df) * 5 and set(qw.window_s) == {0.005, 0.01, 0.02, 0.04, 0.08}
    from wallimpact.study import qs_window_table
    own = qs_window_table(df, root, windows=(C.FIDELITY["smoke"]["probes.qs_window"],))
    assert len(own) == len(df) and np.allclose(own.qs_peak_pa, df.quasi_static_peak_pa, rtol=1e-6)
    t1 = paper_table()
    f3d = t1[(t1.solver == "Flow3D") & (t1.v0_m_s == 4) & (t1.angle_deg == 45)].max_pressure_pa.item()
    row = qw[(qw.solver == "vof") & (qw.scene == "a-45_v4")].iloc[0]
    assert row.paper_pa == f3d and row.err_vs_table1 == pytest.approx(row.qs_peak_pa / f3d - 1.0)
    assert set(summary["quasi_static_window_vs_table1"]) == {"sph", "vof"}
    # The end-time replay: every rule once per case, grouped by the rule asked for (the smoke
    # preset's 0.1 s window lengthens the hold each case used, not the rule it is listed under).
    from wallimpact.end_time import END_TIME_RULES
    etr = pd.read_csv(root / "end_time_rule.csv")
    assert len(etr) == 18 * len(END_TIME_RULES) and etr.groupby("case").size().eq(len(END_TIME_RULES)).all()
    assert set(zip(etr.stop_fraction, etr.stop_hold_s)) == set(END_TIME_RULES)
    assert (etr.stop_hold_used_s >= etr.stop_hold_s).all() and (etr.stop_hold_used_s >= 0.1).all()
    assert [(r["stop_fraction"], r["stop_hold_s"]) for r in summary["end_time_rule"]] == sorted(END_TIME_RULES)
    # Resumable: a second run finds every case complete.
    again = run_study(TINY_STUDY, out=tmp_path, jobs=1, echo=lambda m: None, checks=False)
    assert again["n_skipped"] == 18


def test_stop_rule_fires_after_the_hold_and_never_on_a_steady_load():
    dt, window = 0.001, 0.01
    t = np.arange(0, 0.5, dt)
    force = np.where(t < 0.1, 1.0, 0.05)  # a load that ends at 0.1 s
    rule = StopRule(0.3, 0.05, window, dt)
    fired = next(k for k, f in enumerate(force) if rule.update(float(f)))
    # the median drops at 0.1 s; the rule waits hold = 0.05 s, and sees the interval window/2 late
    assert rule.fired_at == pytest.approx(0.15, abs=2 * dt)
    assert fired * dt == pytest.approx(0.15 + window / 2, abs=2 * dt)
    steady = StopRule(0.3, 0.05, window, dt)
    assert not any(steady.update(1.0) for _ in t)
    off = StopRule(0.0, 0.05, window, dt)
    assert not any(off.update(float(f)) for f in force)


def test_run_stops_by_the_end_time_rule_and_says_so(tmp_path):
    # A short block (0.2 m at 2 m/s) is spent long before t_end = 1 s.
    cfg = C.resolve({"fidelity": "smoke", "scene": {"length": 0.2, "v0": 2.0},
                     "run": {"t_end": 1.0, "stop_fraction": 0.2, "stop_hold": 0.1}})
    s = run_case(cfg, out_dir=tmp_path, progress=False)
    assert s["stopped_by"] == "end-time rule" and s["t_end_s"] < 0.9
    with h5py.File(s["output"]) as f:
        n = f["wall/time"].shape[0]
        assert f.attrs["status"] == "complete" and n * cfg.run.sample_dt == pytest.approx(s["t_end_s"], abs=2e-3)
        assert f["wall/force_mean"][:].max() > 0


def test_fidelity_presets_sit_below_explicit_keys():
    fast = C.resolve({"fidelity": "fast"})
    assert (fast.sph.d0, fast.vof.dx, fast.fluid.c0) == (0.02, 0.02, 120.0)
    assert C.resolve({"fidelity": "fast", "sph": {"d0": 0.01}}).sph.d0 == 0.01  # an explicit key wins
    paper = C.resolve({"fidelity": "fast"}, {"fidelity": "paper"})  # --fidelity over the file's
    assert (paper.sph.d0, paper.fluid.c0) == (0.005, 1400.0)
    # The preset's name is not part of the result's identity: its values are.
    tree = {}
    for key, v in C.FIDELITY["fast"].items():
        tree.setdefault(key.split(".")[0], {})[key.split(".")[1]] = v
    assert C.resolve(tree).hash() == fast.hash() and C.resolve({}).hash() != fast.hash()
    with pytest.raises(C.ConfigError, match="^fidelity: 'best' is not allowed"):
        C.resolve({"fidelity": "best"})


def test_uncertainty_comes_from_the_nearest_study_scene_at_the_same_resolution(tmp_path):
    from wallimpact.report import attach_uncertainty
    g = pd.DataFrame([
        {"solver": "sph", "scene": "a+45_v2", "angle_deg": 45, "v0": 2, "quantity": "quasi_static_peak",
         "h_fine": 0.01, "h_medium": 0.02, "gci_fine": 0.05, "gci_medium": 0.2},
        {"solver": "sph", "scene": "a-45_v2", "angle_deg": -45, "v0": 2, "quantity": "quasi_static_peak",
         "h_fine": 0.01, "h_medium": 0.02, "gci_fine": 0.07, "gci_medium": 0.4},
    ])
    path = tmp_path / "gci.csv"
    g.to_csv(path, index=False)
    cases = pd.DataFrame([
        {"solver": "sph", "angle_deg": 40.0, "v0": 4.0, "resolution_m": 0.02},   # nearest: +45, medium
        {"solver": "sph", "angle_deg": -30.0, "v0": 2.0, "resolution_m": 0.01},  # nearest: -45, fine
        {"solver": "vof", "angle_deg": 40.0, "v0": 4.0, "resolution_m": 0.02},   # no VOF rows
        {"solver": "sph", "angle_deg": 40.0, "v0": 4.0, "resolution_m": 0.005},  # a level not studied
    ])
    out = attach_uncertainty(cases, path)
    np.testing.assert_array_equal(out.gci_quasi_static_peak.to_numpy()[:2], [0.2, 0.07])
    assert out.gci_quasi_static_peak.iloc[2:].isna().all()
    assert list(out.gci_scene) == ["a+45_v2", "a-45_v2", "", ""]


def test_uncertainty_of_a_level_in_two_triplets_comes_from_the_finer_one(tmp_path):
    """A four-level ladder 0.04 / 0.02 / 0.01 / 0.005: dx = 0.01 is the fine level of the
    coarse triplet and the medium level of the fine one; the fine triplet's GCI is used,
    whatever the order of the rows in gci.csv."""
    from wallimpact.report import attach_uncertainty
    rows = [
        {"solver": "vof", "scene": "a+0_v2", "angle_deg": 0, "v0": 2, "quantity": "impulse",
         "h_fine": 0.005, "h_medium": 0.01, "gci_fine": 0.01, "gci_medium": 0.03},
        {"solver": "vof", "scene": "a+0_v2", "angle_deg": 0, "v0": 2, "quantity": "impulse",
         "h_fine": 0.01, "h_medium": 0.02, "gci_fine": 0.08, "gci_medium": 0.2},
    ]
    cases = pd.DataFrame([{"solver": "vof", "angle_deg": 0.0, "v0": 2.0, "resolution_m": 0.01},
                          {"solver": "vof", "angle_deg": 0.0, "v0": 2.0, "resolution_m": 0.02}])
    for order in (rows, rows[::-1]):
        path = tmp_path / "gci.csv"
        pd.DataFrame(order).to_csv(path, index=False)
        out = attach_uncertainty(cases, path)
        np.testing.assert_array_equal(out.gci_impulse.to_numpy(), [0.03, 0.2])


def test_uncertainty_of_a_replicated_level_is_that_of_one_run(tmp_path):
    """A gci.csv row with replicas gives a case at its level u_single (the GCI of the means plus the
    level's spread), not the single runs' GCI; a row without them (empty u_single) its GCI."""
    from wallimpact.report import attach_uncertainty
    rows = [{"solver": "sph", "scene": "a+25_v2", "angle_deg": 25, "v0": 2, "quantity": "impact_stage",
             "h_fine": 0.005, "h_medium": 0.01, "gci_fine": 0.5, "gci_medium": 0.4, "u_single_fine": 0.57,
             "u_single_medium": 0.49},
            {"solver": "sph", "scene": "a+25_v2", "angle_deg": 25, "v0": 2, "quantity": "impulse",
             "h_fine": 0.005, "h_medium": 0.01, "gci_fine": 0.01, "gci_medium": 0.04, "u_single_fine": np.nan,
             "u_single_medium": np.nan}]
    path = tmp_path / "gci.csv"
    pd.DataFrame(rows).to_csv(path, index=False)
    cases = pd.DataFrame([{"solver": "sph", "angle_deg": 25.0, "v0": 2.0, "resolution_m": 0.01},
                          {"solver": "sph", "angle_deg": 25.0, "v0": 2.0, "resolution_m": 0.005}])
    out = attach_uncertainty(cases, path)
    np.testing.assert_array_equal(out.gci_impact_stage.to_numpy(), [0.49, 0.57])
    np.testing.assert_array_equal(out.gci_impulse.to_numpy(), [0.04, 0.01])


def test_uncertainty_comes_from_a_study_of_the_same_air_model_and_the_later_file_at_a_tie(tmp_path):
    """Two gci.csv files with the same scene: a study without air (written before the air model:
    no air_model column) and one with air.  A case with air takes the air study's value whatever
    the files' order; a case without air the other's; at a tie of the same air model the later
    file's scene wins."""
    from wallimpact.report import attach_uncertainty
    row = {"solver": "vof", "quantity": "impact_stage", "h_fine": 0.005, "h_medium": 0.01}
    pd.DataFrame([{**row, "scene": "a+45_v2", "angle_deg": 45, "v0": 2, "gci_fine": 0.1, "gci_medium": 0.33},
                  {**row, "scene": "a+0_v2", "angle_deg": 0, "v0": 2, "gci_fine": 0.01, "gci_medium": 0.02}]
                 ).to_csv(tmp_path / "no_air.csv", index=False)
    pd.DataFrame([{**row, "scene": "a+45_v2", "angle_deg": 45, "v0": 2, "air_model": "adiabatic",
                   "gci_fine": 0.03, "gci_medium": 0.08}]).to_csv(tmp_path / "air.csv", index=False)
    pd.DataFrame([{**row, "scene": "a+45_v2", "angle_deg": 45, "v0": 2, "air_model": "none",
                   "gci_fine": 0.2, "gci_medium": 0.5}]).to_csv(tmp_path / "no_air_again.csv", index=False)
    cases = pd.DataFrame([{"solver": "vof", "angle_deg": 45.0, "v0": 4.0, "resolution_m": 0.01,
                           "air_model": "adiabatic"},
                          {"solver": "vof", "angle_deg": 45.0, "v0": 2.0, "resolution_m": 0.01, "air_model": "none"},
                          {"solver": "vof", "angle_deg": -10.0, "v0": 2.0, "resolution_m": 0.01, "air_model": "none"}])
    for files in (["no_air.csv", "air.csv"], ["air.csv", "no_air.csv"]):
        out = attach_uncertainty(cases, [tmp_path / f for f in files])
        np.testing.assert_array_equal(out.gci_impact_stage.to_numpy(), [0.08, 0.33, 0.02])
    out = attach_uncertainty(cases, [tmp_path / "no_air.csv", tmp_path / "no_air_again.csv"])
    np.testing.assert_array_equal(out.gci_impact_stage.to_numpy()[1:], [0.5, 0.02])
    assert np.isnan(out.gci_impact_stage.iloc[0])  # no study with air


def test_uncertainty_skips_a_custom_scene_and_refuses_a_file_that_is_not_a_gci_table(tmp_path):
    """A custom scene's case (no angle, no v0) has no nearest study scene: NaN, not an error.  A
    file that is not a study's gci.csv (another CSV, an empty file) is one ConfigError naming it."""
    from wallimpact.report import attach_uncertainty
    path = tmp_path / "gci.csv"
    pd.DataFrame([{"solver": "vof", "scene": "a+0_v2", "angle_deg": 0, "v0": 2, "quantity": "impulse",
                   "h_fine": 0.01, "h_medium": 0.02, "gci_fine": 0.08, "gci_medium": 0.2}]).to_csv(path, index=False)
    cases = pd.DataFrame([{"solver": "vof", "angle_deg": np.nan, "v0": np.nan, "resolution_m": 0.01},
                          {"solver": "vof", "angle_deg": 5.0, "v0": 2.0, "resolution_m": 0.01}])
    out = attach_uncertainty(cases, path)
    assert np.isnan(out.gci_impulse.iloc[0]) and out.gci_scene.iloc[0] == "" and out.gci_impulse.iloc[1] == 0.08
    (tmp_path / "other.csv").write_text("case,solver\nx,vof\n")
    (tmp_path / "empty.csv").write_text("")
    for name, why in (("other.csv", "it has no column scene, angle_deg"), ("empty.csv", "EmptyDataError"),
                      ("missing.csv", "expected a study's gci.csv file$")):
        with pytest.raises(C.ConfigError, match=f"^--uncertainty: '.*{name}' is not allowed; .*{why}"):
            attach_uncertainty(cases, [path, tmp_path / name])


def test_preset_choice_is_the_cheapest_within_tolerance_of_the_paper_run_on_every_scene():
    """A brute-force reference: rows with known ratios to the paper preset's values."""
    from wallimpact.study import PRESET_QUANTITIES, QUANTITIES, preset_choice
    rows = []
    # (preset, cpu s, ratio to the paper value on scene 1, on scene 2)
    for preset, cpu, r1, r2 in [("paper", 900.0, 1.0, 1.0), ("standard", 80.0, 1.04, 0.97),
                                ("fast", 20.0, 1.02, 1.06), ("smoke", 1.0, 1.5, 0.5)]:
        for scene, r in (("s1", r1), ("s2", r2)):
            row = {"solver": "vof", "scene": scene, "group": "fidelity", "value": preset, "complete": True,
                   "cpu_time_s": cpu, "case": f"{preset}_{scene}", "preset": preset}
            for short in QUANTITIES.values():
                row[f"err_vs_paper_{short}"] = r - 1.0
            rows.append(row)
    df = pd.DataFrame(rows)
    pc = preset_choice(df, tol=0.05)["vof"]
    assert pc["presets"]["fast"]["max_abs_err_vs_paper_impulse"] == pytest.approx(0.06)
    assert pc["presets"]["standard"]["within_tol"] and not pc["presets"]["fast"]["within_tol"]
    assert not pc["presets"]["paper"]["within_tol"]  # the reference does not choose itself
    assert pc["cheapest_within_tolerance"] == "standard"
    assert set(pc["quantities"]) == set(PRESET_QUANTITIES)
    # one quantity out of tolerance on one scene is enough to rule a preset out
    df.loc[(df.value == "standard") & (df.scene == "s2"), "err_vs_paper_quasi_static_scaled"] = 0.08
    assert preset_choice(df, tol=0.05)["vof"]["cheapest_within_tolerance"] is None
    # a preset whose scenes lack a paper run cannot be judged
    df2 = df[~((df.value == "paper") & (df.scene == "s2"))]
    assert preset_choice(df2, tol=0.2)["vof"]["presets"]["fast"]["within_tol"] is False
    # the study's base, when it is a preset, is judged with the varied ones (rows name their preset)
    df3 = df.assign(preset=df.value.astype(str))
    df3.loc[df3.preset == "fast", ["group", "value"]] = ["base", None]
    df3.loc[(df3.preset == "standard") & (df3.scene == "s2"), "err_vs_paper_quasi_static_scaled"] = -0.03
    for short in QUANTITIES.values():  # fast within 1% everywhere: now the cheapest within tolerance
        df3.loc[df3.preset == "fast", f"err_vs_paper_{short}"] = 0.01
    pc3 = preset_choice(df3, tol=0.05)["vof"]
    assert set(pc3["presets"]) == {"paper", "standard", "fast", "smoke"}
    assert pc3["cheapest_within_tolerance"] == "fast"
    # the same case seen twice (as the base and as a varied preset) counts once in the cost
    df3.loc[df3.preset == "fast", "cpu_time_s"] = [10.0, 30.0]  # scenes s1, s2
    dup = pd.concat([df3, df3[(df3.preset == "fast") & (df3.scene == "s1")].assign(group="fidelity", value="fast")])
    assert preset_choice(dup, tol=0.05)["vof"]["presets"]["fast"]["median_cpu_time_s"] == 20.0  # not 10
    assert preset_choice(dup, tol=0.05)["vof"]["presets"]["fast"]["n_scenes"] == 2


def test_only_runs_the_matching_cases_and_the_plan_stays_whole(tmp_path):
    import yaml
    from click.testing import CliRunner

    from wallimpact.cli import main
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(TINY_STUDY))
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["study", str(cfg), "--out", str(out), "--jobs", "1", "--only", "nothing_*"])
    assert r.exit_code == 2 and r.output.strip().startswith("error: --only: 'nothing_*' is not allowed")
    assert len(r.output.strip().splitlines()) == 1 and not out.exists()  # refused before anything is written
    r = CliRunner().invoke(main, ["study", str(cfg), "--out", str(out), "--jobs", "1", "--no-report",
                                  "--only", "vof_a+0_v4_*", "--no-checks"])  # its coarsest level is below the check
    assert r.exit_code == 0, r.output
    _, cases, rows = expand_study(TINY_STUDY)
    ran = sorted(p.stem for p in (out / "tiny" / "cases").glob("*.h5"))
    assert ran == sorted(c.id for c in cases if c.id.startswith("vof_a+0_v4_")) and len(ran) == 4
    plan = json.loads((out / "tiny" / "study_plan.json").read_text())
    assert len(plan["rows"]) == len(rows)  # the whole study's plan, not the selection's
    assert f"4 of {len(cases)} cases complete, 0 failed, {len(cases) - 4} not selected" in r.output
    summary = study_report(out / "tiny", echo=lambda m: None)  # a partial study reports what it has
    assert summary["n_complete"] == 4 and summary["n_cases"] == len(cases)


def test_replicas_rerun_every_ladder_level_with_one_setting_moved():
    """study.replicas: each level of the solver's ladder once more per value of the key (ids named
    by both settings); a value equal to the base's is the ladder run itself and adds nothing (no
    case, no row: the ensemble would count it twice); the other solver and the base are not
    replicated; bad sections are one line naming the key."""
    tree = json.loads(json.dumps(TINY_STUDY))
    tree["study"]["replicas"] = {"sph.cfl": [0.2, 0.25]}  # the smoke preset's sph.cfl is 0.25
    _, cases, rows = expand_study(tree)
    _, cases0, rows0 = expand_study(TINY_STUDY)
    reps = [r for r in rows if r.group == "replica"]
    assert len(reps) == 2 * 3 and {r.solver for r in reps} == {"sph"} and {r.replica for r in reps} == {"cfl-0.2"}
    assert len(cases) == len(cases0) + 2 * 3 and len(rows) == len(rows0) + 2 * 3
    by_id = {c.id: c for c in cases}
    ladder = {(r.scene, r.value): r.case for r in rows if r.group == "refine" and r.solver == "sph"}
    assert len(ladder) == 2 * 3
    for r in reps:
        cfg = by_id[r.case].config
        assert cfg.sph.d0 == r.value and cfg.probes.spacing <= r.value
        assert cfg.sph.cfl == 0.2 and r.case.endswith("_cfl-0.2") and r.case != ladder[(r.scene, r.value)]
    for study, key in (({"sph.d0": [0.01]}, "study.replicas.sph.d0"), ({"fluid.c0": [100]}, "study.replicas.fluid.c0"),
                       ({"sph.cfl": [0.2], "sph.delta": [0.2]}, "study.replicas.sph.delta"),
                       ({"sph.cfl": []}, "study.replicas.sph.cfl"), ({"sph.cfl": [-1]}, "study.replicas.sph.cfl")):
        bad = json.loads(json.dumps(TINY_STUDY))
        bad["study"]["replicas"] = study
        with pytest.raises(C.ConfigError) as exc:
            expand_study(bad)
        assert str(exc.value).startswith(key) and "\n" not in str(exc.value)
    no_ladder = json.loads(json.dumps(TINY_STUDY))
    no_ladder["study"]["refine"] = {"sph.d0": [0.08, 0.04, 0.02]}
    no_ladder["study"]["replicas"] = {"vof.cfl": [0.4]}
    with pytest.raises(C.ConfigError, match="^study.replicas.vof.cfl: .*no study.refine ladder"):
        expand_study(no_ladder)


def test_gci_of_an_ensemble_is_the_gci_of_each_levels_mean():
    """gci_table on rows made up by hand: a ladder 0.04 / 0.02 / 0.01 with two replicas a level.
    Each level's mean and spread are those of its three runs, the GCI of the means is the GCI
    procedure on them, u_single_fine adds the fine spread to it, and within_spread compares the
    fine and medium means' difference with the spreads; a scene without replicas leaves them empty."""
    from wallimpact.study import QUANTITIES, gci_table
    from wallimpact.uncertainty import gci
    runs = {0.04: [130.0, 100.0, 115.0], 0.02: [108.0, 96.0, 102.0], 0.01: [101.0, 99.0, 100.0]}
    rows = []
    for scene, replicated in (("a+25_v2", True), ("a+45_v2", False)):
        for h, values in runs.items():
            for k, v in enumerate(values if replicated else values[:1]):
                rows.append({"case": f"{scene}_{h}_{k}", "solver": "sph", "scene": scene, "angle_deg": 25.0,
                             "v0": 2.0, "air_model": "adiabatic", "group": "refine" if k == 0 else "replica",
                             "key": "sph.d0", "value": h, "complete": True, **{q: v for q in QUANTITIES}})
    gt = gci_table(pd.DataFrame(rows))
    assert len(gt) == 2 * len(QUANTITIES)
    r = gt[(gt.scene == "a+25_v2") & (gt.quantity == "impulse")].iloc[0]
    means = [100.0, 102.0, 115.0]
    assert [r.phi_mean_fine, r.phi_mean_medium, r.phi_mean_coarse] == pytest.approx(means)
    assert [r.n_runs_fine, r.n_runs_medium, r.n_runs_coarse] == [3, 3, 3]
    assert [r.spread_fine, r.spread_medium, r.spread_coarse] == pytest.approx([0.01, 6 / 102, 15 / 115])
    ref = gci([0.01, 0.02, 0.04], means)
    assert r.gci_fine_mean == pytest.approx(ref.gci_fine) and r.convergence_mean == ref.convergence
    assert r.u_single_fine == pytest.approx(ref.gci_fine + 0.01)
    assert r.within_spread == (0.02 <= 6 / 102)  # the means 2% apart, the medium runs 5.9% around theirs
    from wallimpact.study import _ensemble_columns
    zero = _ensemble_columns([0.01, 0.02, 0.04], [np.zeros(2), np.array([1.0, 2.0]), np.array([2.0, 3.0])])
    assert np.isnan(zero["within_spread"]) and zero["phi_mean_fine"] == 0.0  # a zero mean: no ratio
    assert r.phi_fine == 101.0 and r.gci_fine == pytest.approx(gci([0.01, 0.02, 0.04], [101.0, 108.0, 130.0]).gci_fine)
    alone = gt[gt.scene == "a+45_v2"]
    assert alone.gci_fine_mean.isna().all() and alone.spread_fine.isna().all()


def test_a_study_with_replicas_reports_each_levels_ensemble(tmp_path):
    """End to end (SPH, one scene, smoke): the ladder's three levels and one replica each; gci.csv's
    means and spreads are those of each level's two runs in study.csv."""
    tree = json.loads(json.dumps(TINY_STUDY))
    tree["study"].update(solvers=["sph"], scenes=[{"angle_deg": 0, "v0": 4}], vary={},
                         replicas={"sph.cfl": [0.2]})
    status = run_study(tree, out=tmp_path, jobs=1, echo=lambda m: None, checks=False)
    assert status["n_failed"] == 0 and status["n_complete"] == 6
    root = tmp_path / "tiny"
    study_report(root, echo=lambda m: None)
    df = pd.read_csv(root / "study.csv")
    assert sorted(df[df.group == "replica"].setting) == ["d0-0.02_cfl-0.2", "d0-0.04_cfl-0.2", "d0-0.08_cfl-0.2"]
    gt = pd.read_csv(root / "gci.csv")
    r = gt[gt.quantity == "impulse"].iloc[0]
    for level, h in (("fine", 0.02), ("medium", 0.04), ("coarse", 0.08)):
        runs = df[df.value.astype(float) == h].drop_duplicates("case").impulse_n_s_per_m.to_numpy()
        assert len(runs) == 2 and r[f"n_runs_{level}"] == 2
        assert r[f"phi_mean_{level}"] == pytest.approx(runs.mean(), rel=1e-12)
        assert r[f"spread_{level}"] == pytest.approx(np.abs(runs / runs.mean() - 1).max(), rel=1e-9, abs=1e-15)
    assert (root / "convergence_sph.png").stat().st_size > 0
