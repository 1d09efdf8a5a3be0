"""Stability at the edges of the study (part 4): alpha = +-45 deg, v0 = 6 m/s, the coarsest and
the finest affordable resolution, the CFL number at its stated limit; and a long run.

Each run must finish without a SimulationError (which is how a NaN, a collapsed time step or
a density excursion is reported), with no SPH particle through a wall, the liquid mass
conserved (VOF: to 1e-6, what left the domain counted; SPH particle masses never change), F in
[0, 1] in every VOF snapshot, and the density bounded by the guard.
"""

import h5py
import numpy as np
import pytest

from wallimpact import config as C
from wallimpact.runner import run_case

LIMIT = {"sph": 0.8, "vof": 0.6}  # the schema's upper bounds: the measured stability limits
# (resolution [m], block length [m], t_end [s]): the coarsest over the paper's whole block, the
# finest this machine affords in a test over a shorter block and the first impact.
LEVELS = {"coarsest": (0.04, 4.0, 0.3), "finest": (0.01, 0.5, 0.1)}


def _check_case(s, path, solver, guard):
    assert s["stopped_by"] == "run.t_end"
    if solver == "sph":
        assert s["n_in_walls_max"] == 0
    else:
        assert abs(s["mass_relative_change"]) < 1e-6
        with h5py.File(path) as f:
            for snap in f["snapshots"].values():
                F = snap["F"][:]
                assert np.isfinite(F).all() and F.min() >= 0.0 and F.max() <= 1.0
                assert np.isfinite(snap["p"][:]).all()
    assert s["max_density_error"] < guard
    assert np.isfinite(s["peak_pressure_pa"]) and s["peak_pressure_pa"] > 0


@pytest.mark.parametrize("level", list(LEVELS))
@pytest.mark.parametrize("angle", [45.0, -45.0])
@pytest.mark.parametrize("solver", ["sph", "vof"])
def test_extremes_at_the_cfl_limit(solver, angle, level, tmp_path):
    h, length, t_end = LEVELS[level]
    # At +45 deg the block is crushed into the wall's foot (SPH) and the trapped void implodes
    # (VOF: no air, a cavity at p = 0): the closing jets reach ~50 m/s, Mach 0.4 at this c0, and
    # two such jets meeting compress the liquid by up to 2 u/c0 ~ 0.8 (measured: SPH up to 0.35;
    # VOF 0.30 at dx = 0.04 m, 0.49 at 0.01 m with cfl 0.5, 0.64 at the limit 0.6: the air-free
    # collapse sharpens with the grid).  The guard is 0.9 there for the VOF solver, 0.5 for the
    # SPH solver, and 0.2 at -45 deg (measured below 0.16).
    guard = (0.9 if solver == "vof" else 0.5) if angle > 0 else 0.2
    key = "sph.d0" if solver == "sph" else "vof.dx"
    cfg = C.resolve({"solver": solver, "scene": {"angle_deg": angle, "v0": 6.0, "length": length},
                     "fluid": {"c0": 120.0}, "probes": {"spacing": h},
                     "run": {"t_end": t_end, "sample_dt": 0.001, "snapshot_dt": t_end / 4,
                             "max_density_error": guard}},
                    {key: h, f"{solver}.cfl": LIMIT[solver]})
    s = run_case(cfg, out_dir=tmp_path, progress=False)
    _check_case(s, s["output"], solver, guard)


@pytest.mark.parametrize("solver", ["sph", "vof"])
def test_long_run_the_whole_block_passes(solver, tmp_path):
    """The whole 4 m block at 2 m/s, 2 s (the time it takes to pass), coarse: stays stable, and
    the liquid has mostly run up the wall or fallen off the floor's rear end by the end."""
    cfg = C.resolve({"solver": solver, "fidelity": "smoke", "scene": {"angle_deg": 0.0, "v0": 2.0},
                     "run": {"t_end": 2.0, "snapshot_dt": 0.5}})
    s = run_case(cfg, out_dir=tmp_path, progress=False)
    _check_case(s, s["output"], solver, cfg.run.max_density_error)
    assert s["t_end_s"] == pytest.approx(2.0)
    assert s["impulse_n_s_per_m"] > 0


@pytest.mark.parametrize("solver", ["sph", "vof"])
def test_density_failure_names_where_the_liquid_is(solver):
    """A density excursion is reported with the element that carries it: one element of a water
    column compressed to 1.5 rho0 by hand trips the guard, and the message names that element's
    position and density ratio (the column's others are at rho0: no gravity)."""
    import re

    from wallimpact import solvers
    from wallimpact.errors import SimulationError
    from wallimpact.probes import build_probes
    from wallimpact.runner import make_simulation
    from wallimpact.scene import build

    from .scenes import hammer

    cfg = C.resolve(hammer(solver=solver), {"vof.dx": 0.01})
    scene = build(cfg)
    solver_obj = solvers.get(solver).build(scene, cfg, build_probes(scene, 0.01))
    sim = make_simulation(cfg, solver_obj)
    if solver == "sph":
        from wallimpact.sph.kernels import FLUID
        from wallimpact.sph.solver import LOGR, X, Y
        k = int(np.flatnonzero(solver_obj.kind == FLUID)[37])
        solver_obj.state[LOGR, k] = np.log(1.5)
        solver_obj._limits = (*solver_obj._limits[:2], 0.5, solver_obj._limits[3])
        where = (solver_obj.state[X, k], solver_obj.state[Y, k])
    else:
        i, j = 90, 10  # inside the column: x = 0.395 m, y = 0.045 m
        assert solver_obj.held[i, j] == 1
        solver_obj.rho[i, j] = 1.5 * solver_obj.rho0
        solver_obj._err = 0.5
        where = (solver_obj.grid.xc[i], solver_obj.grid.yc[j])
    with pytest.raises(SimulationError) as exc:
        sim.check_health()
    number = r"([-\d.e]+)"
    m = re.search(rf"at the (cell|particle) \(x, y\) = \({number}, {number}\) m, rho/rho0 = {number}", str(exc.value))
    assert m, str(exc.value)
    assert abs(float(m.group(2)) - where[0]) < 1e-3 and abs(float(m.group(3)) - where[1]) < 1e-3
    assert float(m.group(4)) == pytest.approx(1.5, abs=1e-3)
