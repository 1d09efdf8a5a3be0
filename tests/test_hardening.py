"""What a user meets when things go wrong: interrupts and kills, bad input, damaged files.

Each test reproduces a way a run, a sweep or a report used to fail a user (a traceback, a
silent surprise, lost work) and checks the one-line answer, the exit status and the files.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from wallimpact import config as C
from wallimpact.cli import main
from wallimpact.sweep import expand, is_complete, run_sweep

# A small SPH case that runs long enough to be interrupted (~10 s on one core).
LONG = ["--fidelity", "smoke", "--set", "run.t_end=30", "--set", "scene.length=1"]
TINY = {"name": "tiny", "fidelity": "smoke", "scene": {"length": 0.5}, "run": {"t_end": 0.02}}


def _cli(*args):
    r = CliRunner().invoke(main, [str(a) for a in args])
    return r.exit_code, r.output


def _one_error_line(output, fragment):
    lines = [ln for ln in output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], output
    return lines[0]


def _start(args, tmp_path):
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    return subprocess.Popen([sys.executable, "-m", "wallimpact", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)


def _wait_for(predicate, timeout=120.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return False


# --- interrupts and kills ---------------------------------------------------------------------
@pytest.mark.parametrize("sig, code, checkpoint", [(signal.SIGINT, 130, True), (signal.SIGTERM, 143, True),
                                                   (signal.SIGTERM, 143, False)])
def test_a_signal_stops_a_run_between_steps_and_writes_only_its_checkpoint(tmp_path, sig, code, checkpoint):
    out = tmp_path / "out"
    proc = _start(["run", "--out", out, *LONG, *([] if checkpoint else ["--set", "run.checkpoint_every=0"])],
                  tmp_path)
    assert _wait_for(lambda: list(out.glob(".*.tmp-*")))  # stepping: the temporary file is open
    time.sleep(1.0)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == code
    last = [ln for ln in err.splitlines() if ln.strip()][-1]
    assert last.startswith(f"error: interrupted ({signal.Signals(sig).name}) at t = ") and ", step " in last
    assert "Traceback" not in err and "SystemError" not in err
    if checkpoint:  # no result, no temporary file: the restart file only
        ckpts = list(out.iterdir())
        assert len(ckpts) == 1 and ckpts[0].name.startswith("wall_impact_sph_a+0_v2.") and ckpts[0].suffix == ".ckpt"
        assert last.endswith(f"; no result written; checkpoint {ckpts[0]}: the same command goes on from it")
    else:
        assert last.endswith("; nothing written") and not list(out.iterdir())


def test_an_interrupted_run_goes_on_from_its_checkpoint_to_the_uninterrupted_result(tmp_path):
    """SIGTERM a ~5 s run after a second of stepping; the same command (on the same single
    thread) resumes it, says so, removes the checkpoint and writes the result an uninterrupted
    run writes, to the bit (its datasets' checksum)."""
    args = ["--fidelity", "smoke", "--set", "run.t_end=1", "--set", "scene.length=1", "--threads", "1"]
    out = tmp_path / "out"
    proc = _start(["run", "--out", out, *args], tmp_path)
    assert _wait_for(lambda: list(out.glob(".*.tmp-*")))
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=30)
    assert proc.returncode == 143 and len(list(out.glob("*.ckpt"))) == 1
    code, shown = _cli("show", next(out.glob("*.ckpt")))
    assert code == 0 and "checkpoint of sph on wall_impact (angle +0 deg, v0 2 m/s)" in shown
    assert "written on 1 thread(s)" in shown and "this code can go on from it" in shown
    code, output = _cli("run", "--out", out, *args)
    assert code == 0, output
    assert "resuming from checkpoint wall_impact_sph_a+0_v2." in output and ".ckpt at t = " in output
    assert "round-off" not in output  # the same thread count: no caveat
    assert not list(out.glob("*.ckpt"))
    code, fresh_out = _cli("run", "--out", tmp_path / "fresh", *args)
    assert code == 0 and "resuming" not in fresh_out
    name = "wall_impact_sph_a+0_v2.h5"
    with h5py.File(out / name) as a, h5py.File(tmp_path / "fresh" / name) as b:
        assert a.attrs["n_resumes"] == 1 and 0 < a.attrs["resumed_from_s"] < 1 and b.attrs["n_resumes"] == 0
        assert a.attrs["data_sha256"] == b.attrs["data_sha256"]
        assert a.attrs["n_steps"] == b.attrs["n_steps"]


def test_a_killed_run_leaves_a_temporary_file_the_next_run_removes(tmp_path):
    out = tmp_path / "out"
    proc = _start(["run", "--out", out, *LONG], tmp_path)
    assert _wait_for(lambda: list(out.glob(".*.tmp-*")))
    proc.kill()
    proc.wait()
    stale = list(out.glob(".*.tmp-*"))
    assert len(stale) == 1
    code, output = _cli("run", "--out", out, "--fidelity", "smoke", "--set", "run.t_end=0.01", "--set",
                        "scene.length=0.5", "-q")
    assert code == 0, output
    assert not stale[0].exists() and len(list(out.glob("*.h5"))) == 1


def _sweep_config(tmp_path, t_end=30.0, n=4):
    tree = {**TINY, "run": {"t_end": t_end}, "sweep": {"scene.angle_deg": [0, 10, 20, 30][:n]}}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(tree))
    return path


def _worker_pids(cases: Path) -> set[int]:
    return {int(p.name.rsplit("-", 1)[-1]) for p in cases.glob(".*.tmp-*")}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (exited, not yet reaped by its parent) is gone for our purpose
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def test_ctrl_c_stops_a_sweep_and_its_workers_and_counts_the_complete_cases(tmp_path):
    cfg = _sweep_config(tmp_path)
    cases = tmp_path / "out" / "tiny" / "cases"
    proc = _start(["sweep", cfg, "--out", tmp_path / "out", "--jobs", "2", "--no-report"], tmp_path)
    assert _wait_for(lambda: len(_worker_pids(cases)) == 2)  # both workers built their case
    workers = _worker_pids(cases)
    time.sleep(1.0)  # and stepping: a case stopped before its first step has no checkpoint to write
    t0 = time.time()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert time.time() - t0 < 5.0  # within ~2 s, plus the interpreter's exit
    assert proc.returncode == 130
    last = [ln for ln in err.splitlines() if ln.strip()][-1]
    assert last == "error: sweep interrupted (SIGINT): 0 of 4 cases complete; run the same command again to resume"
    assert _wait_for(lambda: not any(_alive(p) for p in workers), timeout=5)
    assert not list(cases.glob(".*.tmp-*"))
    assert len(list(cases.glob("*.ckpt"))) == 2  # each running case stopped on its checkpoint


def test_a_sweep_workers_signal_handler_never_escalates_and_the_clis_does(monkeypatch):
    """A batch system's SIGTERM to the whole job and then the parent's to each worker must not cut
    the worker's checkpoint short; at the terminal, a second Ctrl-C stops at once."""
    from wallimpact import interrupts
    monkeypatch.setattr(interrupts, "_pending", None)
    interrupts.request_stop(signal.SIGTERM, None)
    interrupts.request_stop(signal.SIGHUP, None)
    assert interrupts.pending() == signal.SIGTERM
    with pytest.raises(interrupts.Interrupted):
        interrupts.record_signal(signal.SIGINT, None)


def test_workers_of_a_killed_sweep_do_not_outlive_it(tmp_path):
    cfg = _sweep_config(tmp_path)
    cases = tmp_path / "out" / "tiny" / "cases"
    proc = _start(["sweep", cfg, "--out", tmp_path / "out", "--jobs", "2", "--no-report"], tmp_path)
    assert _wait_for(lambda: len(_worker_pids(cases)) == 2)
    workers = _worker_pids(cases)
    proc.kill()
    proc.wait()
    assert _wait_for(lambda: not any(_alive(p) for p in workers), timeout=10)


def test_a_second_sweep_into_the_same_folder_is_refused_and_a_dead_holder_is_no_lock(tmp_path):
    cfg = _sweep_config(tmp_path)
    out = tmp_path / "out"
    proc = _start(["sweep", cfg, "--out", out, "--jobs", "1", "--no-report"], tmp_path)
    assert _wait_for(lambda: _worker_pids(out / "tiny" / "cases"))
    code, output = _cli("sweep", cfg, "--out", out, "--jobs", "1", "--no-report")
    assert code == 2
    _one_error_line(output, f"is in use by another sweep or study (PID {proc.pid})")
    proc.kill()
    proc.wait()
    quick = _sweep_config(tmp_path, t_end=0.01, n=1)
    code, output = _cli("sweep", quick, "--out", out, "--jobs", "1", "--no-report")
    assert code == 0, output


# --- input that is silently wrong -------------------------------------------------------------
def test_numbers_in_every_yaml_spelling(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("run:\n  sample_dt: 1e-4\n  t_end: 3E-1\nvof:\n  tension: 1.0e9\nsph:\n  d0: .02\n")
    cfg = C.load(path, {"vof.tension": C.parse_set("vof.tension=1e+09")[1]})
    assert cfg.run.sample_dt == 1e-4 and cfg.run.t_end == 0.3 and cfg.vof.tension == 1e9 and cfg.sph.d0 == 0.02
    assert C.parse_set("run.sample_dt=2.5e-4") == ("run.sample_dt", 2.5e-4)
    assert C.parse_set("run.max_steps=10") == ("run.max_steps", 10)  # integers stay integers
    assert C.parse_set("name=1e5x")[1] == "1e5x"  # not a number


def test_the_command_line_fidelity_beats_the_file_and_set_beats_both(tmp_path):
    path = tmp_path / "my.yaml"
    path.write_text(C.defaults_yaml())  # wallimpact defaults > my.yaml: every key explicit
    _, cfg = __import__("wallimpact.cli.common", fromlist=["x"]).build_config(path, (), "smoke")
    assert cfg.sph.d0 == 0.04 and cfg.fluid.c0 == 60.0  # the smoke preset, not the file's paper values
    assert any("sph.d0 = 0.04 over the file's 0.005" in n for n in cfg.notes)
    _, cfg = __import__("wallimpact.cli.common", fromlist=["x"]).build_config(path, ("sph.d0=0.03",), "smoke")
    assert cfg.sph.d0 == 0.03  # --set is the last word
    tree = C.load_yaml(path)
    tree["fidelity"] = "smoke"  # the file's own preset sits below the file's keys
    assert C.resolve(tree).sph.d0 == 0.005


def test_a_key_given_twice_is_refused_with_both_lines(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("name: a\nsph:\n  d0: 0.02\n  cfl: 0.2\n  d0: 0.01\n")
    code, output = _cli("run", "--config", path, "--out", tmp_path / "o")
    assert code == 2 and not (tmp_path / "o").exists()
    _one_error_line(output, "key 'd0' is given twice, at lines 3 and 5")


@pytest.mark.parametrize("args, fragment", [
    (["--set", "sph.d0=0.1"], "sph.d0: 0.1 is not allowed; expected at most 0.0625 m, for 8 particles across"),
    (["--solver", "vof", "--set", "vof.dx=1"], "vof.dx: 1 is not allowed; expected at most 0.0625 m, for 8 cells"),
    (["--set", "scene.length=50", "--set", "sph.d0=1e-4"], "GiB available"),
    (["--fidelity", "smoke", "--set", "run.t_end=100", "--set", "run.sample_dt=1e-7"], "GiB of wall series"),
    (["--set", "sph.d0="], "sph.d0: an empty value is not allowed; expected a number in [0.0001, 1]"),
    (["--set", "scene.kind=custom", "--set", "scene.angle_deg=30"], "scene.angle_deg: 30.0 is not allowed"),
])
def test_runs_that_cannot_work_are_refused_before_anything_is_written(tmp_path, args, fragment):
    code, output = _cli("run", "--out", tmp_path / "o", *args)
    assert code == 2 and not (tmp_path / "o").exists()
    _one_error_line(output, fragment)


def test_no_checks_runs_a_coarse_case_and_the_banner_gives_the_cost(tmp_path):
    code, output = _cli("run", "--out", tmp_path / "o", "--fidelity", "smoke", "--set", "sph.d0=0.1",
                        "--set", "run.t_end=0.01", "--set", "scene.length=0.5", "--force")
    assert code == 0, output
    code, output = _cli("run", "--out", tmp_path / "o", "--fidelity", "smoke", "--set", "run.t_end=0.01",
                        "--set", "scene.length=0.5")
    assert code == 0 and "  cost: ~" in output and "steps of" in output and "particles" in output
    code, quiet = _cli("-q", "run", "--out", tmp_path / "o", "--fidelity", "smoke", "--set", "run.t_end=0.01",
                       "--set", "scene.length=0.5")
    assert code == 0 and "cost:" not in quiet and "wallimpact 0" not in quiet and "peak wall pressure" in quiet


def _custom(walls, fluid=((0.0, 0.0, 0.5, 0.3),), probes=(((0.5, 0.0), (0.5, 0.4)),)):
    return {"scene": {"kind": "custom", "walls": [list(map(list, w)) for w in walls],
                      "fluid": [{"box": list(b), "velocity": [0.0, 0.0]} for b in fluid],
                      "probes": [list(map(list, p)) for p in probes]},
            "sph": {"d0": 0.02}, "run": {"t_end": 0.01}}


TANK = ((0.0, 0.6), (0.0, 0.0), (0.5, 0.0), (0.5, 0.6))


@pytest.mark.parametrize("tree, fragment", [
    (_custom([((0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0))]), "scene.walls[0]: its segments 0 and 2 cross"),
    (_custom([((0.0, 0.0), (1.0, 0.0), (0.0, 0.0))]), "scene.walls[0]: it wall turns back on itself"),
    ({**_custom([TANK], fluid=((-0.45, 0.0, 0.05, 0.3),)), "scene": {**_custom([TANK])["scene"], "wall_thickness": 0.5,
                                                                    "fluid": [{"box": [-0.45, 0.0, 0.05, 0.3]}]}},
     "scene.fluid[0]: 90% of the box lies inside the solid of scene.walls[0]; expected at most 50%"),
    ({**_custom([TANK[::-1]]), "scene": {**_custom([TANK[::-1]])["scene"], "wall_thickness": 0.5}},
     "reversing the wall's points puts the solid on the other side"),
    (_custom([TANK], probes=(((0.25, 0.2), (0.3, 0.2)),)), "scene.probes[0]: its point"),
    (_custom([TANK], probes=(((0.5, 0.4), (0.5, 0.0)),)), "scene.probes[0]: the solid lies on the left"),
])
def test_broken_custom_geometry_is_one_line_naming_the_item(tmp_path, tree, fragment):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(tree))
    code, output = _cli("run", "--config", path, "--out", tmp_path / "o")
    assert code == 2 and not (tmp_path / "o").exists()
    _one_error_line(output, fragment)


def test_a_box_overlapping_a_wall_a_little_is_reported_and_a_raised_wall_says_why():
    from wallimpact.scene import build
    sc = build(C.resolve(_custom([TANK], fluid=((-0.04, 0.0, 0.5, 0.3),))))  # the 104-of-1250-particles case
    assert any("7% of scene.fluid[0] lies inside the solid of scene.walls[0]" in line for line in sc.describe())
    sc = build(C.resolve({"scene": {"wall_height": 0.1}}))
    assert any("scene.wall_height = 0.1 m raised to" in line for line in sc.describe())


def test_swept_keys_cannot_be_set_and_run_warns_of_a_sweep_section(tmp_path):
    cfg = _sweep_config(tmp_path, t_end=0.01, n=2)
    code, output = _cli("sweep", cfg, "--out", tmp_path / "o", "--set", "scene.angle_deg=5")
    assert code == 2 and not (tmp_path / "o").exists()
    _one_error_line(output, "--set scene.angle_deg: is not allowed; the config's sweep: section sweeps")
    code, output = _cli("run", "--config", cfg, "--out", tmp_path / "o")
    assert code == 0 and "warning: the config's sweep: section is not run by `wallimpact run`" in output
    code, output = _cli("sweep", tmp_path / "missing.yaml")
    assert code == 2 and output.startswith("error: CONFIG: ")


# --- files ------------------------------------------------------------------------------------
def test_a_run_with_another_configuration_does_not_overwrite_and_stale_sidecars_go(tmp_path):
    out = tmp_path / "o"
    base = ["run", "--out", out, "--fidelity", "smoke", "--set", "run.t_end=0.02", "--set", "scene.length=0.5", "-q",
            "--json"]
    code, first = _cli(*base, "--set", "run.snapshot_dt=0.01")
    assert code == 0
    s1 = json.loads(first.splitlines()[-1])
    assert s1["status"] == "complete" and Path(s1["output"]).with_suffix(".xdmf").exists()
    code, second = _cli(*base, "--set", "sph.d0=0.03")
    s2 = json.loads(second.splitlines()[-1])
    assert s2["output"] != s1["output"] and Path(s1["output"]).exists()  # both kept
    assert s2["output"].endswith(f"_{s2['config_hash'][:8]}.h5")
    code, third = _cli(*base, "--set", "run.snapshot_dt=0.01")  # the first configuration again: its own name
    assert json.loads(third.splitlines()[-1])["output"] == s1["output"]
    # a sidecar beside a case without snapshots (left by an older version) no longer matches: removed
    stale = Path(s2["output"]).with_suffix(".xdmf")
    stale.write_text(Path(s1["output"]).with_suffix(".xdmf").read_text())
    code, fourth = _cli(*base, "--set", "sph.d0=0.03")
    assert json.loads(fourth.splitlines()[-1])["output"] == s2["output"] and not stale.exists()


def test_a_damaged_file_is_not_taken_as_complete_and_the_report_names_it(tmp_path):
    tree = {**TINY, "sweep": {"scene.angle_deg": [0, 10]}}
    run_sweep(tree, out=tmp_path, jobs=1, echo=lambda m: None)
    _, cases = expand(tree)
    path = tmp_path / "tiny" / "cases" / f"{cases[0].id}.h5"
    assert is_complete(path, cases[0].hash)
    with h5py.File(path, "r+") as f:  # the data damaged, the attributes intact
        f["wall/pressure_mean"][0, 0] = 1e9
    assert not is_complete(path, cases[0].hash)
    from wallimpact.report import load_cases
    frame, skipped, _ = load_cases(tmp_path / "tiny")
    assert len(frame) == 1 and skipped[0]["file"] == path.name and "damaged" in skipped[0]["reason"]
    status = run_sweep(tree, out=tmp_path, jobs=1, echo=lambda m: None)
    assert status["n_skipped"] == 1 and is_complete(path, cases[0].hash)  # rerun
    assert json.loads((tmp_path / "tiny" / "sweep_status.json").read_text())["n_complete"] == 2


@pytest.mark.parametrize("make_out, fragment", [
    (lambda tmp: "/proc/wallimpact/out", "--out: '/proc/wallimpact/out' cannot be written"),
    (lambda tmp: (tmp / "afile").write_text("x") and tmp / "afile" / "sub", "cannot be written"),
])
def test_an_unwritable_out_is_one_line(tmp_path, make_out, fragment):
    out = make_out(tmp_path)
    code, output = _cli("run", "--out", out, "--fidelity", "smoke", "--set", "run.t_end=0.01")
    assert code == 2
    _one_error_line(output, fragment)
    cfg = _sweep_config(tmp_path, t_end=0.01, n=1)
    code, output = _cli("sweep", cfg, "--out", out)
    assert code == 2
    _one_error_line(output, fragment)


def test_plot_frames_and_show_answer_bad_files_and_names_in_one_line(tmp_path):
    out = tmp_path / "o"
    code, text = _cli("run", "--out", out, "--fidelity", "smoke", "--set", "run.t_end=0.02", "--set",
                      "scene.length=0.5", "--set", "run.snapshot_dt=0.01", "-q", "--json")
    case = json.loads(text.splitlines()[-1])["output"]
    code, output = _cli("frames", case, "--times", "0.01", "--out", tmp_path / "x.xyz")
    assert code == 2
    _one_error_line(output, "--out: ")
    code, output = _cli("frames", case, "--times", "0.01", "--out", tmp_path / "nodir" / "x.png")
    assert code == 2
    _one_error_line(output, "its folder")
    code, output = _cli("plot", case, "--out", tmp_path / "nodir" / "x.png")
    assert code == 2
    _one_error_line(output, "--out: ")
    code, output = _cli("frames", case, "--times", "5,-1")
    assert code == 2
    _one_error_line(output, "--times: 5 is not allowed; expected instants within the snapshots")
    code, output = _cli("show", case)
    assert code == 0 and "complete, datasets intact" in output and "peak wall pressure" in output
    code, output = _cli("show", case, "--json")
    assert code == 0 and json.loads(output)["status"] == "complete"


def test_the_eta_is_measured_after_the_first_second_of_stepping():
    """The first steps include compilation and cache loading: an ETA from them is wrong by 100x."""
    import io

    from wallimpact.progress import Progress
    clock = [0.0]
    bar = Progress(1.0, enabled=True, stream=io.StringIO(), delay=0.0, every=0.0, clock=lambda: clock[0])
    clock[0] = 10.0
    bar.update(0.001, 1)  # 10 s of compilation for the first step
    clock[0] = 12.0
    bar.update(0.101, 100)  # then 0.1 s of simulated time every 2 s
    clock[0] = 14.0
    bar.update(0.201, 200)
    assert bar.eta() == pytest.approx(2.0 * (1.0 - 0.201) / 0.1, rel=1e-9)


def test_summary_json_is_strict_json(tmp_path):
    from wallimpact.files import write_json
    write_json(tmp_path / "s.json", {"a": float("nan"), "b": [1.0, float("inf")], "c": np.float64(2.0)})
    assert json.loads((tmp_path / "s.json").read_text(), parse_constant=lambda c: pytest.fail(c)) == \
        {"a": None, "b": [1.0, None], "c": 2.0}


def test_the_implicit_acoustic_cfl_stops_at_its_measured_limit(tmp_path):
    code, output = _cli("run", "--out", tmp_path / "o", "--solver", "vof", "--set", "vof.pressure=implicit",
                        "--set", "vof.acoustic_cfl=100")
    assert code == 2
    _one_error_line(output, "vof.acoustic_cfl: 100 is not allowed; expected a number in (0, 4]")


# --- the config front door, property-based ----------------------------------------------------
hypothesis = pytest.importorskip("hypothesis")
st = hypothesis.strategies

_SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12), st.floats(allow_nan=True),
                     st.text(max_size=12), st.lists(st.floats(-5, 5), max_size=3))
_KEYS = [f"{s}.{f.key}" if s else f.key for s, fs in C.SCHEMA.items() for f in fs] + ["nope", "sph.nope", "a.b.c"]


def _text_of(value) -> str:
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


@hypothesis.settings(max_examples=300, deadline=None, suppress_health_check=list(hypothesis.HealthCheck))
@hypothesis.given(st.dictionaries(st.sampled_from(_KEYS), _SCALARS, max_size=6),
                  st.lists(st.tuples(st.sampled_from(_KEYS), st.one_of(_SCALARS.map(_text_of), st.text(max_size=8))),
                           max_size=4))
def test_any_config_and_set_strings_end_in_a_config_or_one_config_error(tree_items, sets):
    """Generated config trees (dotted keys of every kind, values of every type) and --set strings:
    resolving gives a valid config or one ConfigError whose single line names a key, never another
    exception."""
    tree = {}
    for key, value in tree_items.items():
        try:
            C._set_dotted(tree, key, value)
        except C.ConfigError:
            pass
    try:
        overrides = dict(C.parse_set(f"{k}={v}") for k, v in sets)
        cfg = C.resolve(tree, overrides)
    except C.ConfigError as exc:
        text = str(exc)
        assert "\n" not in text and text.split(":")[0].strip() != ""
        return
    assert isinstance(cfg.hash(), str) and C.resolve(cfg.as_dict()).hash() == cfg.hash()
