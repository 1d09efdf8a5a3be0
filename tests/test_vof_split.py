"""The split-explicit step of the VOF solver (vof.pressure = split, wallimpact/vof/kernels/acoustic.py):
the acoustic substeps keep the water hammer, the tank at rest, the mass, the interface's shape and
the paper scene's extremes of the explicit step, in fewer advective steps.  (That the results do
not depend on the threads, and its stability at +-45 deg and 6 m/s: the parametrized tests of
test_vof_solver.)"""

import numpy as np
import pytest

from wallimpact import config as C

from .scenes import hammer, tank
from .test_vof_solver import _liquid_speed, _run

SPLIT = {"vof.pressure": "split"}


def _hammer(over):
    cfg = C.resolve(hammer(solver="vof", t_end=0.09), {"vof.dx": 0.01, **over})
    solver, rec, _ = _run(cfg)
    res = rec.result(0.005)["series"]
    t = res["time"]
    return solver, res["pressure_mean"][(t > 0.01) & (t < 0.085)].mean(), rec


@pytest.mark.parametrize("substeps", [1, 8, 32])
def test_split_water_hammer_keeps_the_explicit_plateau(substeps):
    """The 1D column of test_vof_solver (rho0 c0 v = 4000 Pa; the explicit plateau is 4009.5 Pa)
    with 1, 8 and 32 acoustic substeps per advective step: the plateau mean is the explicit one
    within 0.01% (measured: 1e-9, 3e-6 and 4e-8 relative: in the liquid the substeps are the
    explicit step's acoustics, and the mass fluxes of a full donor are the geometric ones), in
    about 1/substeps of the explicit step count (32 is held back by the flow Courant limit of
    0.05: 0.05 dx / (0.2 m/s) is 10 explicit steps of 0.5 dx / (20.2 m/s)), and the mass is
    conserved to round-off; the wall is recorded at every substep (the state at the start, then
    one sample per substep), and the samples' time weights add up to the simulated time."""
    explicit, ref, _ = _hammer({})
    solver, plateau, rec = _hammer({**SPLIT, "vof.substeps": substeps})
    assert abs(plateau / ref - 1) < 1e-4
    assert solver.n_steps <= explicit.n_steps / min(substeps, 10) * 1.1
    assert solver.n_substeps >= explicit.n_steps  # never above the explicit step's acoustic limit
    assert solver.diagnostics()["mass"] == pytest.approx(100.0, rel=1e-12)
    # the wall is sampled at every acoustic substep, as the explicit step's at every step
    assert rec.n_records == solver.n_substeps + 1
    assert rec.w_sum.sum() == pytest.approx(solver.time, rel=1e-12)


@pytest.mark.parametrize("depth", [0.5, 0.515])
def test_split_tank_at_rest_is_hydrostatic(depth):
    """The tank of test_vof_solver (H on a face, or the top cell 3/4 full; c0 = 30 m/s, dx = 0.02 m,
    1 s) with 16 substeps: the floor pressure is rho0 g H within 1% and the liquid stays below
    1 mm/s (both to round-off, measured: the hydrostatic state is a discrete equilibrium of the
    substeps too: the slow tendency is gravity, which the pressure gradient balances)."""
    cfg = C.resolve(tank(solver="vof", c0=30.0, t_end=1.0, depth=depth), {"vof.dx": 0.02, **SPLIT, "vof.substeps": 16})
    solver, rec, speeds = _run(cfg, every=_liquid_speed)
    floor = rec.result(0.005)["series"]["pressure_mean"].mean(axis=1)
    assert np.all(np.abs(floor / (1000.0 * 9.81 * depth) - 1) < 0.01)
    assert max(speeds) < 1e-3
    assert solver.n_steps * 10 < solver.n_substeps


def test_split_translation_of_a_square_keeps_its_shape():
    """The square of test_vof_solver carried at (1, 0.5) m/s for 0.2 s, dx = 0.01 m, c0 = 20 m/s:
    with the split step its L1 shape error stays below the explicit step's bound of 3% at the
    default flow Courant limit of 0.05 (measured 2.0%; the explicit step 1.1%; 1.2% at 0.02 and
    3.6% at 0.1: within an advective step the donors' PLIC strips are those of its start, with no
    corner transport, so the error grows with the distance the interface moves in a step), and
    its mass is conserved to round-off."""
    tree = {"name": "square", "solver": "vof",
            "scene": {"kind": "custom", "gravity": 0.0,
                      "fluid": [{"box": [0.1, 0.1, 0.3, 0.3], "velocity": [1.0, 0.5]}],
                      "walls": [[[0.0, -0.05], [0.7, -0.05]]],
                      "probes": [[[0.0, -0.05], [0.7, -0.05]]]},
            "fluid": {"c0": 20.0, "nu": 0.0}, "vof": {"dx": 0.01, "pressure": "split", "substeps": 256},
            "run": {"t_end": 0.2, "sample_dt": 0.01}}
    solver, _, _ = _run(C.resolve(tree))
    g = solver.grid
    x0e, y0e = 0.1 + 1.0 * solver.time, 0.1 + 0.5 * solver.time
    xa = g.x0 + np.arange(g.nx) * g.dx
    ya = g.y0 + np.arange(g.ny) * g.dx
    wx = np.clip(np.minimum(xa + g.dx, x0e + 0.2) - np.maximum(xa, x0e), 0, None)
    wy = np.clip(np.minimum(ya + g.dx, y0e + 0.2) - np.maximum(ya, y0e), 0, None)
    err = np.abs(solver.F - np.outer(wx, wy) / g.dx ** 2).sum() * g.dx ** 2 / 0.04
    assert err < 0.03
    assert solver.F.min() >= 0.0 and solver.F.max() <= 1.0
    assert abs(solver.diagnostics()["mass"] / solver.mass0 - 1) < 1e-12


def test_split_keys_stay_out_of_other_cases_hashes():
    """vof.substeps and vof.flow_cfl only matter to the split step: an explicit or implicit case's
    hash does not change with them (results stored before they existed stay valid), while
    choosing split, or changing them under it, gives a new case; the implicit step's keys stay
    out of a split case's hash."""
    base = {"solver": "vof", "scene": {"angle_deg": 0.0, "v0": 2.0}}
    explicit = C.resolve(base).hash()
    assert C.resolve(base, {"vof.substeps": 4, "vof.flow_cfl": 0.2}).hash() == explicit
    implicit = C.resolve(base, {"vof.pressure": "implicit"}).hash()
    assert C.resolve(base, {"vof.pressure": "implicit", "vof.substeps": 4}).hash() == implicit
    split = C.resolve(base, SPLIT).hash()
    assert len({explicit, implicit, split}) == 3
    assert C.resolve(base, {**SPLIT, "vof.substeps": 4}).hash() != split
    assert C.resolve(base, {**SPLIT, "vof.flow_cfl": 0.2}).hash() != split
    assert C.resolve(base, {**SPLIT, "vof.theta": 1.0}).hash() == split


def test_split_has_no_air_pockets():
    """Only the explicit step models trapped air (the two-pocket swing of test_air.py lost its
    period with the pocket's pressure held over 16 substeps): air.model = adiabatic with split is
    refused in one line naming the key, and auto means no air there, so a split case at
    alpha > 0 has the hash of one with air.model = none."""
    base = {"solver": "vof", "scene": {"angle_deg": 30.0, "v0": 2.0}, "vof": {"pressure": "split"}}
    with pytest.raises(C.ConfigError, match=r"air\.model.*adiabatic.*vof\.pressure = split"):
        C.resolve(base, {"air.model": "adiabatic"})
    assert C.resolve(base).hash() == C.resolve(base, {"air.model": "none"}).hash()
