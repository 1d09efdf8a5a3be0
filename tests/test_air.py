"""Trapped air (wallimpact.air and the solvers' pockets): a sealed pocket is an adiabatic spring.

The checks: a liquid column between two sealed pockets oscillates at the frequency of that
mass-spring system and keeps its air; a liquid piston compresses a pocket to the pressure its
kinetic energy buys (p V^gamma constant); a pocket vents when the liquid uncovers an opening; the
tracker's bookkeeping (sealing, splitting, merging, venting, a pocket too small to hold air) on
synthetic regions; the paper's scene at +45 deg, 6 m/s with air; and alpha <= 0 untouched (no pocket
can seal there, so `auto` runs no air model and the results are those without it, to the bit: the
regression tier's alpha = -45 deg cases and the hash).
"""

import h5py
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from wallimpact import config as C
from wallimpact.air import PocketTracker
from wallimpact.runner import build_case, run_case

P_ATM, GAMMA = 101325.0, 1.4


def _channel(solver, fluid_box, velocity, walls, probe, c0, h, t_end, p_atm=P_ATM):
    return {"name": "air", "solver": solver,
            "scene": {"kind": "custom", "gravity": 0.0, "fluid": [{"box": fluid_box, "velocity": velocity}],
                      "walls": walls, "probes": [probe]},
            "fluid": {"c0": c0}, "sph": {"d0": h, "wall_slip": "free_slip"}, "vof": {"dx": h},
            "air": {"model": "adiabatic", "p_atm": p_atm, "gamma": GAMMA},
            "run": {"t_end": t_end, "sample_dt": 5e-4}}


def _records(path):
    with h5py.File(path) as f:
        a = f["air"]
        return ({k: a[k][:] for k in ("time", "record_pocket_id", "volume", "pressure")},
                {k: a[k][:] for k in ("pocket_id", "t_sealed", "t_ended", "how_ended", "v_sealed", "v_atm")},
                f["wall/time"][:], f["wall/pressure_mean"][:])


@pytest.mark.parametrize("solver", ["vof", "sph"])
def test_a_column_between_two_pockets_oscillates_at_the_mass_spring_frequency(solver, tmp_path):
    """A liquid column L = 0.5 m long, 0.1 m high, between two sealed pockets of l = 0.2 m each in a
    closed channel (no gravity), starting at 0.5 m/s: the pockets are two adiabatic springs,
    omega^2 = gamma p_atm / (rho0 L) (1/l1 + 1/l2), a period of 0.118 s.  c0 = 100 m/s makes the
    column rigid on that time scale (its acoustic period 2 L/c0 = 10 ms).  The right pocket starts at
    0 gauge (sealed at p_atm) and is compressed first: one period later its pressure has crossed zero
    twice; that time is within 3% of the period (later the interface the air accelerates is
    Rayleigh-Taylor unstable, and the signal roughens; measured 0.117 s); the swing is the one the
    column's kinetic energy buys; each pocket keeps its air
    (p V^gamma = p_atm V0^gamma within 1%); the end wall reads the pocket's pressure.
    The SPH is held to the period (measured 0.116 s) and the
    invariant; its swing is not within 5% (+7741 / -3759 Pa: the liquid next to the expanding
    pocket is in tension; docs/trapped-air.md, Limits), so neither the swing nor the wall's reading
    of it is asserted for it."""
    L, l1, l2, H = 0.5, 0.2, 0.2, 0.1
    loop = [[-l1, H], [-l1, 0.0], [L + l2, 0.0], [L + l2, H], [-l1, H]]
    tree = _channel(solver, [0.0, 0.0, L, H], [0.5, 0.0], [loop], [[L + l2, 0.0], [L + l2, H]], c0=100.0, h=0.005,
                    t_end=0.2)
    run_case(C.resolve(tree), out_dir=None, path=tmp_path / "c.h5", progress=False)
    rec, pockets, tw, pw = _records(tmp_path / "c.h5")
    assert set(pockets["how_ended"]) <= {b"live", b"merged"} and pockets["t_sealed"][:2].tolist() == [0.0, 0.0]
    right = 2  # the regions are numbered along x: the left pocket is sealed first
    t, p, vol, pid = rec["time"], rec["pressure"], rec["volume"], rec["record_pocket_id"]
    m = pid == right
    up = t[m][1:][(p[m][:-1] < 0) & (p[m][1:] >= 0)]
    down = t[m][1:][(p[m][:-1] > 0) & (p[m][1:] <= 0)]
    crossings = np.sort(np.concatenate([up, down]))
    period = crossings[1] if len(crossings) > 1 else np.nan
    omega = np.sqrt(GAMMA * P_ATM / (1000.0 * L) * (1 / l1 + 1 / l2))
    assert period == pytest.approx(2 * np.pi / omega, rel=0.03), crossings
    for k in (1, 2):
        sel = pid == k
        invariant = (p[sel] + P_ATM) * vol[sel] ** GAMMA / (P_ATM * (H * l1) ** GAMMA)
        assert np.abs(invariant - 1).max() < 0.01
    if solver == "sph":
        return
    # the swing: the column stops when its kinetic energy is in the two springs (the adiabats, not
    # their linearisation): the right pocket's first maximum and minimum within 5% (measured 7273 Pa
    # against 7048, -6285 against -6298: the column's own acoustic ringing, period 2 L / c0 = 10 ms,
    # rides on the swing by a few per cent)
    def spring(s):
        return P_ATM * ((l2 / (l2 - s)) ** GAMMA - (l1 / (l1 + s)) ** GAMMA) * H
    x = brentq(lambda x: quad(spring, 0.0, x)[0] - 0.5 * 1000.0 * L * H * 0.5 ** 2, 1e-6, 0.5 * l2)
    first = t[m] < period
    assert p[m][first].max() == pytest.approx(P_ATM * ((l2 / (l2 - x)) ** GAMMA - 1), rel=0.05)
    assert p[m][first].min() == pytest.approx(P_ATM * ((l2 / (l2 + x)) ** GAMMA - 1), rel=0.05)
    # the end wall (the probe) is dry inside the right pocket: it reads the pocket's pressure (its
    # interval mean against the pocket's value at the interval's start: the median within 1% of the
    # amplitude, the worst within 5%, where the pressure changes fastest)
    wall = np.interp(t[m], tw + 2.5e-4, pw.mean(axis=1))
    amplitude = np.abs(p[m]).max()
    assert np.median(np.abs(wall - p[m])) < 0.01 * amplitude and np.abs(wall - p[m]).max() < 0.05 * amplitude


@pytest.mark.parametrize("solver", ["vof", "sph"])
@pytest.mark.parametrize(("v", "dx", "c0", "rel"), [(2.0, 0.005, 100.0, 0.02), (6.0, 0.01, 100.0, 0.02),
                                                   (6.0, 0.01, 1400.0, 0.05)])
def test_a_liquid_piston_compresses_a_pocket_to_the_energy_balance(solver, v, dx, c0, rel, tmp_path):
    """A column L = 0.3 m long, 0.1 m high, open behind (gauge 0), moving at v into a closed
    channel end with a sealed pocket l = 0.2 m long: the column stops when its kinetic energy has
    gone into the air, 1/2 rho0 L H v^2 = int_Vmin^V0 p dV with p = p_atm ((V0/V)^gamma - 1), which
    fixes the largest pressure (34.6 kPa at 2 m/s, 151 kPa at 6 m/s).  Within 2% (measured: 2 m/s
    0.997 of it at 0.005 m, 1.041 at 0.01 m, where the pocket is 20 cells long and the ringing of the
    column's front cells is a larger part of its smaller pressure; 4 m/s 0.990 at 0.01 m; 6 m/s 0.997
    at 0.01 m, 0.991 at 0.005 m; c0 = 100 m/s keeps the column rigid on the pocket's time scale).
    At the paper's c0 = 1400 m/s within 5% (measured 1.019 at 6 m/s, 1.04 at 2 and 4 m/s: the
    acoustic ringing of the column's front is larger against the pocket's pressure).  p V^gamma =
    p_atm V0^gamma within 1% throughout.  SPH (free-slip walls): 1.005 at 2 m/s, 0.988 at 6 m/s,
    1.017 at c0 = 1400 m/s; its pocket's volume at sealing, measured from the particles, is within
    0.2% of the geometric V0, and p V^gamma within 0.3% of p_atm V0^gamma."""
    L, l, H = 0.3, 0.2, 0.1
    walls = [[[-0.6, 0.0], [L + l, 0.0], [L + l, H], [-0.6, H]]]  # open at x = -0.6, closed at x = L + l
    tree = _channel(solver, [0.0, 0.0, L, H], [v, 0.0], walls, [[L + l, 0.0], [L + l, H]], c0=c0, h=dx,
                    t_end=0.04)
    run_case(C.resolve(tree), out_dir=None, path=tmp_path / "p.h5", progress=False)
    rec, pockets, _, _ = _records(tmp_path / "p.h5")
    assert pockets["pocket_id"].tolist() == [1] and pockets["how_ended"][0] == b"live"
    p, vol = rec["pressure"], rec["volume"]
    v0 = H * l
    def work(vm):
        return P_ATM * (v0 ** GAMMA * (vm ** (1 - GAMMA) - v0 ** (1 - GAMMA)) / (GAMMA - 1) - (v0 - vm))
    v_min = brentq(lambda vm: work(vm) - 0.5 * 1000.0 * L * H * v * v, 1e-3 * v0, v0)
    p_max = P_ATM * ((v0 / v_min) ** GAMMA - 1)
    assert p.max() == pytest.approx(p_max, rel=rel)
    assert np.abs((p + P_ATM) * vol ** GAMMA / (P_ATM * v0 ** GAMMA) - 1).max() < 0.01


@pytest.mark.parametrize("solver", ["vof", "sph"])
def test_a_pocket_vents_when_the_liquid_uncovers_an_opening(solver, tmp_path):
    """A column moving left at 1 m/s in a channel whose top wall stops at x = 0.3 m seals the pocket at
    the closed right end until its right face passes the end of the top wall (t = 0.5 s): then the
    pocket vents and the end wall's pressure returns to 0.  (p_atm = 100 Pa, so that the pocket's
    suction does not stop the column.  After the vent, films of liquid the column leaves at the top
    wall's end seal small regions for a few milliseconds at a time: their gauge pressure stays below
    10% of that p_atm.)  Measured: VOF within 0.03 s, SPH 0.480 s."""
    H = 0.1
    walls = [[[-0.8, 0.0], [1.0, 0.0], [1.0, H], [0.3, H]]]  # floor, closed right end, a top wall over x > 0.3
    tree = _channel(solver, [0.3, 0.0, 0.8, H], [-1.0, 0.0], walls, [[1.0, 0.0], [1.0, H]], c0=50.0, h=0.01,
                    t_end=0.6, p_atm=100.0)
    run_case(C.resolve(tree), out_dir=None, path=tmp_path / "v.h5", progress=False)
    rec, pockets, tw, pw = _records(tmp_path / "v.h5")
    first = np.argmin(pockets["pocket_id"])
    assert pockets["t_sealed"][first] == 0.0 and pockets["how_ended"][first] == b"vented"
    assert pockets["t_ended"][first] == pytest.approx(0.5, abs=0.03)
    late = tw > pockets["t_ended"][first] + 0.01
    assert np.abs(pw[late]).max() < 10.0
    assert np.abs(pw[(tw > 0.3) & (tw < 0.45)]).max() > 30.0  # before the vent the expanding pocket pulled


def test_the_tracker_seals_splits_merges_vents_and_forgets_small_regions():
    """Synthetic regions, step by step, against the bookkeeping written out (wallimpact.air)."""
    tr = PocketTracker(P_ATM, GAMMA, min_volume=1e-3)
    one = np.array([True, False])
    # 1. a region that was atmosphere and is not any more: sealed, at p_atm
    ids, p = tr.update(0.0, np.array([1.0, 0.1]), one, np.array([0.0, 0.1]), np.zeros((2, 0)), [])
    assert ids.tolist() == [0, 1] and p[1] == 0.0 and tr.live[1].v_atm == pytest.approx(0.1)
    # 2. compressed to half: p_atm (2^gamma - 1)
    ids, p = tr.update(0.1, np.array([1.0, 0.05]), one, np.zeros(2), np.array([[0.0], [0.05]]), [1])
    assert p[1] == pytest.approx(P_ATM * (2 ** GAMMA - 1))
    # 3. split 3:1 (and a fragment too small to hold air): the air goes 3:1, the larger keeps the id
    ids, p = tr.update(0.2, np.array([1.0, 0.015, 0.045, 5e-4]), np.array([True, False, False, False]), np.zeros(4),
                       np.array([[0.0], [0.015], [0.045], [5e-4]]), [1])
    assert ids.tolist() == [0, 2, 1, -1]
    assert tr.live[1].v_atm == pytest.approx(0.075) and tr.live[2].v_atm == pytest.approx(0.025)
    # 4. they merge: the air adds up, the id of the larger part survives, the other ends "merged"
    ids, p = tr.update(0.3, np.array([1.0, 0.06]), one, np.zeros(2), np.array([[0.0, 0.0], [0.045, 0.015]]), [1, 2])
    assert ids.tolist() == [0, 1] and tr.live[1].v_atm == pytest.approx(0.1)
    assert [q.how_ended for q in tr.ended] == ["merged"]
    # 5. it reaches the atmosphere: vented
    ids, p = tr.update(0.4, np.array([1.06]), np.array([True]), np.zeros(1), np.array([[0.06]]), [1])
    assert not tr.live and tr.ended[-1].how_ended == "vented" and tr.ended[-1].t_ended == 0.4
    # 6. a void born inside the liquid (no atmosphere, no pocket before it) is vapour: no air
    ids, p = tr.update(0.5, np.array([1.0, 0.2]), one, np.zeros(2), np.zeros((2, 0)), [])
    assert ids.tolist() == [0, -1] and p[1] == 0.0
    # 7. a pocket, then a sliver of it in a cavitation void four times its size: the void is vapour at
    # p = 0 (not the sliver's air spread over it, near -p_atm), the sliver's air stays with the rest
    ids, p = tr.update(0.6, np.array([1.0, 0.1]), one, np.array([0.0, 0.1]), np.zeros((2, 0)), [])
    pid = ids[1]
    ids, p = tr.update(0.7, np.array([1.0, 0.09, 0.04]), np.array([True, False, False]), np.zeros(3),
                       np.array([[0.0], [0.09], [0.01]]), [pid])
    assert ids.tolist() == [0, pid, -1] and p[2] == 0.0
    assert tr.live[pid].v_atm == pytest.approx(0.1) and p[1] == pytest.approx(P_ATM * ((0.1 / 0.09) ** GAMMA - 1))
    # 8. the whole pocket swallowed by a larger cavitation void: it ends "vapour", the void at p = 0
    ids, p = tr.update(0.8, np.array([1.0, 0.3]), one, np.zeros(2), np.array([[0.0], [0.09]]), [pid])
    assert ids.tolist() == [0, -1] and p[1] == 0.0 and not tr.live and tr.ended[-1].how_ended == "vapour"
    # 9. most of a pocket into a cavitation void, a small part pinched off: the part keeps only its
    # own share of the air (0.01 of 0.1), not the whole pocket's in a tenth of the volume
    ids, p = tr.update(0.9, np.array([1.0, 0.1]), one, np.array([0.0, 0.1]), np.zeros((2, 0)), [])
    pid = ids[1]
    ids, p = tr.update(1.0, np.array([1.0, 0.01, 0.39]), np.array([True, False, False]), np.zeros(3),
                       np.array([[0.0], [0.01], [0.09]]), [pid])
    assert ids.tolist() == [0, pid, -1] and tr.live[pid].v_atm == pytest.approx(0.01) and p[1] == pytest.approx(0.0)
    # 10. a pocket vents most of itself while a region of the atmosphere seals with a sliver of it:
    # the new region is a new seal (new id, counted, sealed now), the old pocket ends "vented"
    ids, p = tr.update(1.1, np.array([1.0, 0.1]), one, np.array([0.0, 0.1]), np.zeros((2, 0)), [])
    old, n_sealed = ids[1], tr.n_sealed
    ids, p = tr.update(1.2, np.array([1.5, 0.5]), one, np.array([0.5, 0.495]), np.array([[0.095], [0.005]]), [old])
    new = ids[1]
    assert new not in (0, old) and tr.n_sealed == n_sealed + 1 and tr.live[new].t_sealed == 1.2
    assert tr.live[new].v_atm == pytest.approx(0.495 + 0.1 * 0.005 / 0.1)
    assert old not in tr.live and tr.ended[-1].id == old and tr.ended[-1].how_ended == "vented"
    # 11. two pockets P, Q redistributed: A holds 0.5 of P, B 0.3 of P and 0.2 of Q, C 0.25 of Q: the
    # largest part of each keeps its id (P -> A, Q -> C), B is a new pocket made of two parts, not a seal
    tr = PocketTracker(P_ATM, GAMMA, min_volume=1e-3)
    ids, _ = tr.update(0.0, np.array([1.0, 0.8, 0.45]), np.array([True, False, False]), np.array([0.0, 0.8, 0.45]),
                       np.zeros((3, 0)), [])
    P, Q = ids[1], ids[2]
    ids, _ = tr.update(0.1, np.array([1.0, 0.5, 0.5, 0.25]), np.array([True, False, False, False]), np.zeros(4),
                       np.array([[0.0, 0.0], [0.5, 0.0], [0.3, 0.2], [0.0, 0.25]]), [P, Q])
    assert ids[1] == P and ids[3] == Q and ids[2] not in (0, P, Q) and tr.n_sealed == 2
    assert tr.live[ids[2]].parents == (P, Q)
    assert sum(q.v_atm for q in tr.live.values()) == pytest.approx(1.25)  # the air is conserved


def test_auto_models_air_only_where_a_pocket_can_seal():
    """auto: no air model at alpha <= 0 (the case hash is the one without air, so stored results
    stay valid and the regression tier's alpha = -45 deg cases are unchanged to the bit); at alpha > 0
    and in custom scenes the adiabatic model."""
    for solver in ("vof", "sph"):
        for angle, active in ((-30.0, False), (0.0, False), (30.0, True)):
            cfg = C.resolve({"solver": solver, "fidelity": "smoke", "scene": {"angle_deg": angle, "length": 0.5}})
            assert C.air_active(cfg.as_dict()) is active
            _, _, built = build_case(cfg)
            assert (built.air is not None) is active
            none = C.resolve({"solver": solver, "fidelity": "smoke", "scene": {"angle_deg": angle, "length": 0.5},
                              "air": {"model": "none"}})
            assert (cfg.hash() == none.hash()) is (not active)


@pytest.mark.parametrize("solver", ["vof", "sph"])
def test_the_paper_scene_at_45_degrees_and_6_m_s_with_air(solver, tmp_path):
    """alpha = +45 deg, v0 = 6 m/s, c0 = 120 m/s, 0.02 m, 0.12 s: the pocket seals at first contact,
    holds (its largest gauge pressure below 10 atm), the liquid mass is conserved to 1e-6, F stays in
    [0, 1] (VOF; SPH: every particle finite, none through a wall), and the run is stable.  (At 0.04 m
    the 0.05 m wall is thinner than two cells: its cut cells are open on both of its sides, and the
    pocket leaks through them into the open air.)"""
    cfg = C.resolve({"solver": solver, "fidelity": "fast", "scene": {"angle_deg": 45.0, "v0": 6.0},
                     "run": {"t_end": 0.12, "sample_dt": 1e-3, "snapshot_dt": 0.04, "max_density_error": 0.5}})
    s = run_case(cfg, out_dir=tmp_path, progress=False)
    assert s["air_model"] == "adiabatic" and s["air_pockets_sealed"] >= 1
    assert s["air_first_sealed_s"] < 0.03 and 0 < s["air_max_pressure_pa"] < 10 * P_ATM
    assert abs(s["mass_relative_change"]) < 1e-6
    with h5py.File(s["output"]) as f:
        for snap in f["snapshots"].values():
            if solver == "vof":
                F = snap["F"][:]
                assert np.isfinite(F).all() and F.min() >= 0.0 and F.max() <= 1.0
            else:  # every particle's state finite, and none through a wall
                assert all(np.isfinite(snap[k][:]).all() for k in ("x", "y", "u", "v", "p"))
        assert f["diagnostics/n_in_walls"][:].max() == 0


def test_the_summary_names_the_first_pocket_and_a_study_reads_it_from_older_files(tmp_path):
    """The summary's air_first_pocket_max_pa is the largest gauge pressure of the first pocket sealed
    in the run's /air/ table (the one air_pockets.csv reports), never above the largest of any
    pocket; a study and `show` reading a result file written before the summary had that value take
    it from the same table."""
    import shutil

    from wallimpact.air_report import first_pocket
    from wallimpact.study import _case_attrs

    cfg = C.resolve({"solver": "vof", "fidelity": "fast", "scene": {"angle_deg": 45.0, "v0": 4.0, "length": 0.5},
                     "run": {"t_end": 0.05, "sample_dt": 1e-3}})
    s = run_case(cfg, out_dir=tmp_path, progress=False)
    with h5py.File(s["output"]) as f:
        first = first_pocket(f)
        t_sealed = f["air/t_sealed"][:]
    assert first is not None and first["t_sealed_s"] == t_sealed.min() == s["air_first_sealed_s"]
    assert s["air_first_pocket_max_pa"] == first["max_pressure_pa"] > 0
    assert s["air_first_pocket_max_pa"] <= s["air_max_pressure_pa"]
    old = tmp_path / "old.h5"
    shutil.copy(s["output"], old)
    with h5py.File(old, "a") as f:
        del f.attrs["air_first_pocket_max_pa"]
    assert _case_attrs(old)["air_first_pocket_max_pa"] == s["air_first_pocket_max_pa"]
    from click.testing import CliRunner

    from wallimpact.cli import main
    r = CliRunner().invoke(main, ["show", str(old)])
    assert r.exit_code == 0, r.output
    line = next(ln for ln in r.output.splitlines() if ln.startswith("trapped air"))
    assert float(line.split()[2]) == pytest.approx(s["air_first_pocket_max_pa"], abs=0.06)  # printed to 0.1 Pa
    assert "first pocket" in line


def test_a_sweep_with_air_reports_its_pockets_and_compares_with_one_without(tmp_path):
    """Two small VOF sweeps of the paper scene at +30 and +45 deg (a 0.5 m block, dx = 0.02 m, the
    first 0.05 s), with air.model adiabatic and none: the report of the first lists its pockets
    (air_pockets.csv: one row a case, the pocket sealed at first contact and compressed) and draws
    them, the second has none; `wallimpact compare` pairs the cases and its ratios are the two
    tables' values divided, case by case."""
    import pandas as pd
    import yaml
    from click.testing import CliRunner

    from wallimpact.cli import main

    def sweep(name, model):
        cfg = tmp_path / f"{name}.yaml"
        cfg.write_text(yaml.safe_dump({"name": name, "solver": "vof", "fidelity": "fast",
                                       "scene": {"length": 0.5, "v0": 4.0}, "vof": {"dx": 0.02},
                                       "air": {"model": model},
                                       "run": {"t_end": 0.05, "max_density_error": 0.9},
                                       "sweep": {"scene.angle_deg": [30, 45]}}))
        r = CliRunner().invoke(main, ["sweep", str(cfg), "--out", str(tmp_path), "--jobs", "1"])
        assert r.exit_code == 0, r.output
        return tmp_path / name

    with_air, without = sweep("with_air", "adiabatic"), sweep("without", "none")
    pockets = pd.read_csv(with_air / "air_pockets.csv")
    assert sorted(pockets.angle_deg) == [30.0, 45.0] and (pockets.max_pressure_pa > 1e3).all()
    assert (pockets.min_volume_m2 < pockets.v_sealed_m2).all() and (with_air / "air_pressure.png").stat().st_size > 0
    assert not (without / "air_pockets.csv").exists()
    r = CliRunner().invoke(main, ["compare", str(without), str(with_air)])
    assert r.exit_code == 0, r.output
    both = pd.read_csv(with_air / "compare_with_without.csv")
    a = pd.read_csv(without / "table1_long.csv").set_index("angle_deg")
    b = pd.read_csv(with_air / "table1_long.csv").set_index("angle_deg")
    assert len(both) == 2
    for _, row in both.iterrows():
        for name, col in (("impulse", "impulse_n_s_per_m"), ("instantaneous", "peak_pressure_pa")):
            assert row[f"{name}_ratio"] == pytest.approx(b[col][row.angle_deg] / a[col][row.angle_deg])
    r = CliRunner().invoke(main, ["compare", str(without), str(with_air), "--out", str(tmp_path / "x.txt")])
    assert r.exit_code == 2 and r.output.startswith("error: --out: ")


def test_the_pockets_pressure_is_written_to_their_void_and_a_vented_void_returns_to_zero():
    """kernels.apply_pockets on a synthetic 6 x 3 grid: column 0 a pocket's void (id 5, 2 kPa), column
    2 the void of a pocket that has just vented (region of id 0, its cells still at 7 kPa), columns
    1 and 3-5 liquid (held, at their own pressure).  The pocket's void and the liquid within the
    band take 2 kPa in pv; the vented void is back at p = 0 (the equation of state does not visit
    a void cell beyond the liquid's rows, so nothing else resets it); the liquid's p is untouched.
    When the pocket then vents, its void and its band return to 0 (the call clears only the last
    pockets' box grown by the band: it fails if the box is not grown)."""
    from wallimpact.vof.kernels import apply_pockets
    nx, ny = 6, 3
    label = np.full((nx, ny), -1, dtype=np.int32)
    label[0, :], label[2, :] = 0, 1
    held = np.ones((nx, ny), dtype=np.int8)
    held[0, :] = held[2, :] = 0
    p = np.full((nx, ny), 500.0)
    p[0, :], p[2, :] = 1.0, 7000.0
    pv, prev, band = np.zeros((nx, ny)), np.zeros((nx, ny), dtype=np.int32), np.zeros((nx, ny), dtype=np.int8)
    pbox = np.array([0, 0, 0, 0, ny], dtype=np.int64)  # no pocket yet; every row to write
    apply_pockets(label, np.array([5, 0]), np.array([2000.0, 0.0]), 0, nx, 0, ny, held, np.ones((nx, ny), np.int8),
                  pv, p, prev, 1, band, pbox)
    assert (p[0] == 2000.0).all() and (p[2] == 0.0).all()
    assert (p[[1, 3, 4, 5]] == 500.0).all()
    assert (pv[0] == 2000.0).all() and (pv[1] == 2000.0).all() and (band[1] == 1).all()
    assert (pv[2:] == 0.0).all() and (band[2:] == 0).all()  # the band does not cross into another void
    assert (prev[0] == 5).all() and (prev[2] == 0).all() and (prev[1] == -1).all()
    assert list(pbox) == [0, 1, 0, ny, ny]  # the box of the pocket's cells, for the next labelling
    # the pocket vents (its column is the atmosphere's): its void and its band are cleared, though
    # the call clears only the last pockets' box grown by the band
    label[0, :] = 0
    apply_pockets(label, np.array([0, 0]), np.array([0.0, 0.0]), 0, nx, 0, ny, held, np.ones((nx, ny), np.int8),
                  pv, p, prev, 1, band, pbox)
    assert (pv == 0.0).all() and (band == 0).all() and (p[0] == 0.0).all() and (prev[0] == 0).all()
    assert list(pbox) == [0, 0, 0, 0, ny]


def test_a_report_of_a_custom_scene_with_air_lists_its_pocket(tmp_path):
    """A folder holding one custom scene's case with air (the piston of the energy-balance test, at
    2 m/s): the report lists its pocket under the custom scenes (no angle, no v0) and, given a
    study's gci.csv, leaves its uncertainty empty instead of failing (no study scene is near it)."""
    import json

    import pandas as pd
    from click.testing import CliRunner

    from wallimpact.cli import main
    L, l, H = 0.3, 0.2, 0.1
    walls = [[[-0.6, 0.0], [L + l, 0.0], [L + l, H], [-0.6, H]]]
    tree = _channel("vof", [0.0, 0.0, L, H], [2.0, 0.0], walls, [[L + l, 0.0], [L + l, H]], c0=100.0, h=0.01,
                    t_end=0.02)
    (tmp_path / "custom" / "cases").mkdir(parents=True)
    run_case(C.resolve(tree), out_dir=None, path=tmp_path / "custom" / "cases" / "piston.h5", progress=False)
    gci = tmp_path / "gci.csv"
    pd.DataFrame([{"solver": "vof", "scene": "a+45_v2", "angle_deg": 45, "v0": 2, "quantity": "impulse",
                   "h_fine": 0.01, "h_medium": 0.02, "gci_fine": 0.1, "gci_medium": 0.2}]).to_csv(gci, index=False)
    r = CliRunner().invoke(main, ["report", str(tmp_path / "custom"), "--uncertainty", str(gci)])
    assert r.exit_code == 0, r.output
    pockets = pd.read_csv(tmp_path / "custom" / "air_pockets.csv")
    assert len(pockets) == 1 and np.isnan(pockets.angle_deg[0]) and pockets.max_pressure_pa[0] > 1e4
    summary = json.loads((tmp_path / "custom" / "summary.json").read_text())
    assert list(summary["air"]["first_pocket_max_pressure_pa"]) == ["vof custom scenes"]
    assert pd.read_csv(tmp_path / "custom" / "table1_long.csv").gci_impulse.isna().all()


def _cup_grid():
    """A 12 x 14 grid: liquid in rows 0-5 everywhere (F = 1), an inverted cup of wall (columns 4
    and 8 from row 6 to 10, its ceiling row 10) whose inside (columns 5-7, rows 6-9) the liquid
    seals from below, so its pocket reaches 4 rows above the liquid; and two open cells walled in
    on all sides, dry slivers: (10, 12), and (6, 11) on the cup's ceiling, within the pocket's band."""
    nx, ny = 12, 14
    vol = np.ones((nx, ny))
    vol[4, 6:11] = vol[8, 6:11] = 0.0
    vol[4:9, 10] = 0.0
    vol[9:12, 11:14] = 0.0
    vol[10, 12] = 1.0
    vol[5, 11] = vol[7, 11] = vol[6, 12] = 0.0
    au = np.zeros((nx + 1, ny))
    au[1:nx] = (vol[:-1] > 0) & (vol[1:] > 0)
    av = np.zeros((nx, ny + 1))
    av[:, 1:ny] = (vol[:, :-1] > 0) & (vol[:, 1:] > 0)
    F = np.zeros((nx, ny))
    F[:, :6] = 1.0
    return vol, au, av, F


def test_the_labelling_box_gives_the_whole_grids_pockets_to_the_bit():
    """kernels.label_voids and apply_pockets on the cup grid, twice (the pocket seals, then the
    liquid rises a row into the cup and compresses it), once over the whole grid and once over
    the rows the solver labels: up to the first row above the liquid (rows 0-5, grown by 2) from
    which every open cell reaches the domain's edge through the rows above (open_air_rows: row 10,
    the cup's ceiling, not row 9, which would cut the pocket: the test fails with it).  The dry sliver is no region
    (dry_cavities).  The regions' volumes (but the atmosphere's, not summed in the box), the
    pockets, their pressures, the map, p, pv and the band are the same to the bit; a dry sliver
    is what the whole grid's labelling made of it, a void of no pocket (map -1, p 0, outside the
    band)."""
    from wallimpact.vof.kernels import apply_pockets, dry_cavities, label_voids, open_air_rows, open_masks
    vol, au, av, F = _cup_grid()
    nx, ny = vol.shape
    dry = dry_cavities(vol, au, av, F)
    assert dry[10, 12] and dry[6, 11] and dry.sum() == 2  # the cup's inside is not closed by walls alone
    vol = np.where(dry, -1.0, vol)
    ok = open_air_rows(vol, au, av)
    assert list(np.nonzero(ok)[0]) == [0, 1, 2, 3, 4, 5] + list(range(10, ny + 1))
    j_box = next(r for r in range(6 + 2 + 1, ny + 1) if ok[r])
    assert j_box == 10
    masks = open_masks(vol, au, av)
    runs = {}
    for name, j1 in (("grid", ny), ("box", j_box)):
        held = np.zeros((nx, ny), dtype=np.int8)
        prev, label = np.zeros((nx, ny), dtype=np.int32), np.full((nx, ny), -1, dtype=np.int32)
        parent = np.zeros(3 * ((nx * (ny + 1)) // 2 + nx + 1) + 2, dtype=np.int64)
        pv, p, band = np.zeros((nx, ny)), np.zeros((nx, ny)), np.zeros((nx, ny), dtype=np.int8)
        pbox = np.array([0, 0, 0, 0, ny], dtype=np.int64)
        tracker = PocketTracker(101325.0, 1.4, min_volume=1e-9)
        Fk = F.copy()
        out = []
        for step in range(2):
            if step == 1:
                Fk[5:8, 6] = 1.0  # the liquid rises into the cup
            slots = sorted(tracker.live)
            slot_of = np.full(tracker.next_id + 1, -1, dtype=np.int64)
            for s, pid in enumerate(slots):
                slot_of[pid] = s
            volume, atm, fa, ov = label_voids(held, *masks, vol, Fk, 0.1, 0, nx, 0, j1, prev, slot_of, len(slots),
                                              pbox, parent, label)
            ids, pr = tracker.update(0.1 * step, volume, atm, fa, ov[:, :len(slots)], slots)
            apply_pockets(label, ids, pr, 0, nx, 0, j1, held, masks[0], pv, p, prev, 2, band, pbox)
            out.append((volume[1:].copy(), fa[1:].copy(), ov.copy(), ids.copy(), pr.copy(), prev.copy(), pv.copy(),
                        p.copy(), band.copy()))
        runs[name] = out, tracker
    for a, b in zip(runs["grid"][0], runs["box"][0]):
        for x, y in zip(a, b):
            assert x.dtype == y.dtype and np.array_equal(x, y)
    (pocket,) = runs["box"][1].pockets()
    assert pocket.pressure > 0 and pocket.volume == pytest.approx(3 * 3 * 0.01)  # rows 7-9 of the cup
    prev, pv, p, band = runs["box"][0][-1][5:]
    assert prev[6, 11] == -1 and pv[6, 11] == 0.0 and p[6, 11] == 0.0 and band[6, 11] == 0
    assert band[6, 10] == 1 and pv[6, 10] == pocket.pressure  # the ceiling's wall cell is in the band
