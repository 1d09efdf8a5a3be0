"""The sweep: expansion, ids and hashes, resume after a kill, failures, the Dask executor."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest
import yaml

from wallimpact.config import ConfigError
from wallimpact.sweep import case_id, expand, is_complete, run_sweep

ROOT = Path(__file__).parent.parent

TINY = {"name": "tiny", "solver": "sph", "scene": {"length": 0.5}, "fluid": {"c0": 40.0},
        "sph": {"d0": 0.05}, "probes": {"spacing": 0.02}, "run": {"t_end": 0.04, "sample_dt": 0.001}}


def test_table1_expands_to_the_papers_114_cases():
    tree = yaml.safe_load((ROOT / "configs" / "table1.yaml").read_text())
    name, cases = expand(tree)
    assert name == "table1" and len(cases) == 114
    assert len({c.id for c in cases}) == 114 and len({c.hash for c in cases}) == 114
    angles = sorted({c.config.scene.angle_deg for c in cases})
    assert angles == [float(a) for a in range(-45, 50, 5)]
    assert {c.config.scene.v0 for c in cases} == {2.0, 4.0, 6.0}
    assert {c.config.solver for c in cases} == {"sph", "vof"}
    # Ids and hashes are stable: the same input gives the same ones.
    _, again = expand(tree)
    assert [(c.id, c.hash) for c in cases] == [(c.id, c.hash) for c in again]
    assert cases[0].id == "sph_v2_a+45"


def test_case_ids_and_bad_sweeps():
    assert case_id({"solver": "vof", "scene.v0": 4.0, "scene.angle_deg": -30.0}) == "vof_v4_a-30"
    assert case_id({"sph.d0": 0.01}) == "d00.01"
    with pytest.raises(ConfigError, match="^sweep.scene.v0"):
        expand({**TINY, "sweep": {"scene.v0": 3}})
    with pytest.raises(ConfigError, match="scene.angle_deg: 90"):
        expand({**TINY, "sweep": {"scene.angle_deg": [0, 90]}})


def test_resume_skips_complete_reruns_changed_and_failed(tmp_path):
    tree = {**TINY, "sweep": {"scene.angle_deg": [30, -30]}}
    s1 = run_sweep(tree, out=tmp_path, jobs=1, echo=lambda m: None)
    assert s1["n_complete"] == 2 and s1["n_skipped"] == 0
    s2 = run_sweep(tree, out=tmp_path, jobs=1, echo=lambda m: None)
    assert s2["n_skipped"] == 2
    # A changed config changes the hash: the case reruns.
    s3 = run_sweep(tree, out=tmp_path, jobs=1, overrides={"run.t_end": 0.03}, echo=lambda m: None)
    assert s3["n_skipped"] == 0 and s3["n_complete"] == 2
    before = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "tiny" / "cases").glob("*.h5")}
    s4 = run_sweep(tree, out=tmp_path, jobs=1, force=True, overrides={"run.t_end": 0.03}, echo=lambda m: None)
    assert s4["n_skipped"] == 0
    after = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "tiny" / "cases").glob("*.h5")}
    assert set(after) == set(before) and all(after[k] > before[k] for k in before)  # really rerun


def test_a_failing_case_does_not_stop_the_others(tmp_path):
    tree = {**TINY, "run": {**TINY["run"], "max_density_error": 0.05},
            "sweep": {"scene.v0": [0.5, 8.0]}}  # 8 m/s at c0 = 40 m/s compresses far beyond 5%
    status = run_sweep(tree, out=tmp_path, jobs=2, echo=lambda m: None)
    assert status["n_failed"] == 1 and status["n_complete"] == 1
    assert "numerical failure" in status["failed"]["v8"]
    log = (tmp_path / "tiny" / "sweep.log").read_text()
    assert '"event": "failed"' in log and '"case": "v8"' in log
    assert not (tmp_path / "tiny" / "cases" / "v8.h5").exists()


def test_killed_sweep_resumes_and_partial_file_is_not_taken_as_complete(tmp_path):
    """Kill -9 a sweep while its second case runs; the first stays complete, the second's
    temporary file is never taken for a result, and the rerun completes what is missing."""
    tree = {**TINY, "run": {**TINY["run"], "t_end": 0.3}, "sweep": {"scene.angle_deg": [0, 10, 20]}}
    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump(tree))
    cases = tmp_path / "out" / "tiny" / "cases"
    proc = subprocess.Popen([sys.executable, "-m", "wallimpact", "sweep", str(cfg), "--out", str(tmp_path / "out"),
                             "--jobs", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not (cases / "a+0.h5").exists():
        time.sleep(0.05)
    while time.time() < deadline and not list(cases.glob(".a+10.h5.tmp-*")):
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (cases / "a+0.h5").exists()
    assert not (cases / "a+10.h5").exists()
    _, expanded = expand(tree)
    assert is_complete(cases / "a+0.h5", expanded[0].hash)
    status = run_sweep(tree, out=tmp_path / "out", jobs=1, echo=lambda m: None)
    assert status["n_skipped"] == 1 and status["n_complete"] == 3
    assert not list(cases.glob(".*tmp*"))


def test_dask_executor_gives_the_same_files(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    tree = {**TINY, "sweep": {"scene.angle_deg": [20, -20]}}
    local = run_sweep(tree, out=tmp_path / "local", jobs=1, echo=lambda m: None)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
        remote = run_sweep(tree, out=tmp_path / "dask", executor="dask", scheduler=lc.scheduler_address,
                           echo=lambda m: None)
    assert local["n_complete"] == remote["n_complete"] == 2
    for name in ("a+20.h5", "a-20.h5"):
        with h5py.File(tmp_path / "local" / "tiny" / "cases" / name) as a, \
                h5py.File(tmp_path / "dask" / "tiny" / "cases" / name) as b:
            assert a.attrs["config_hash"] == b.attrs["config_hash"]
            for key in ("peak_pressure_pa", "peak_force_n_per_m", "impulse_n_s_per_m", "n_steps"):
                assert a.attrs[key] == b.attrs[key]
            assert (a["wall/pressure"][:] == b["wall/pressure"][:]).all()


def test_run_one_skips_a_case_another_process_completed(tmp_path):
    from wallimpact.sweep import run_one

    tree = {**TINY, "sweep": {"scene.angle_deg": [0]}}
    run_sweep(tree, out=tmp_path, jobs=1, echo=lambda m: None)
    _, (case,) = expand(tree)
    path = tmp_path / "tiny" / "cases" / f"{case.id}.h5"
    mtime = path.stat().st_mtime_ns
    res = run_one(case.config.as_dict(), str(path))
    assert res["status"] == "complete" and res.get("skipped") and path.stat().st_mtime_ns == mtime
