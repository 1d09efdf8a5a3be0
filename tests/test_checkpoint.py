"""Restart files (wallimpact.checkpoint): a case interrupted and resumed writes the result of a case
run straight through, to the bit; a checkpoint that is not this case's, or not this code's, or not
whole, is not used; the state tree keeps types, values and shared references."""

import math
import signal

import h5py
import numpy as np
import pytest

from wallimpact import checkpoint, interrupts, runner
from wallimpact import config as C
from wallimpact.air import Pocket, PocketTracker
from wallimpact.simulation import EveryStep, TimeInterval

P_ATM = 101325.0


def _paper(solver, angle, v0, **vof):
    tree = {"name": "ck", "solver": solver, "fidelity": "smoke", "scene": {"angle_deg": angle, "v0": v0},
            "run": {"t_end": 0.12 if solver == "sph" else 0.2, "snapshot_dt": 0.02}}
    if vof:
        tree["vof"] = vof
    return tree


def _channel_vof():
    """The two-pocket channel of test_air, coarse: both pockets sealed from the start."""
    L, l1, l2, H = 0.5, 0.2, 0.2, 0.1
    loop = [[-l1, H], [-l1, 0.0], [L + l2, 0.0], [L + l2, H], [-l1, H]]
    return {"name": "ck", "solver": "vof",
            "scene": {"kind": "custom", "gravity": 0.0, "fluid": [{"box": [0.0, 0.0, L, H], "velocity": [0.5, 0.0]}],
                      "walls": [loop], "probes": [[[L + l2, 0.0], [L + l2, H]]]},
            "fluid": {"c0": 100.0}, "vof": {"dx": 0.02}, "air": {"model": "adiabatic", "p_atm": P_ATM},
            "run": {"t_end": 0.08, "sample_dt": 5e-4, "snapshot_dt": 0.02}}


CASES = {
    "sph, paper scene +45 deg 6 m/s, air": _paper("sph", 45.0, 6.0),
    "vof explicit, channel, two pockets": _channel_vof(),
    "vof split, paper scene +45 deg 2 m/s": _paper("vof", 45.0, 2.0, pressure="split"),
    "vof implicit, paper scene 0 deg 2 m/s": _paper("vof", 0.0, 2.0, pressure="implicit"),
}


def _interrupt_at(monkeypatch, step):
    """Make run_case's run loop receive SIGTERM after ``step`` steps (as a signal would arrive)."""
    original = runner.make_simulation

    def make(*args, **kwargs):
        sim = original(*args, **kwargs)

        def inject(s, t, dt):
            if s.solver.n_steps == step:
                interrupts._pending = signal.SIGTERM
        sim.add_callback(inject, EveryStep(), name="inject")
        return sim
    monkeypatch.setattr(runner, "make_simulation", make)


@pytest.mark.parametrize("which", list(CASES))
def test_an_interrupted_and_resumed_case_writes_the_uninterrupted_result_to_the_bit(which, tmp_path, monkeypatch):
    cfg = C.resolve(CASES[which])
    straight = runner.run_case(cfg, path=tmp_path / "a.h5", progress=False)
    if "air" in which:
        assert straight["air_pockets_sealed"] >= 1  # the pockets' bookkeeping is part of what resumes
    half = straight["n_steps"] // 2
    with monkeypatch.context() as m:
        _interrupt_at(m, half)
        with pytest.raises(interrupts.Interrupted) as exc:
            runner.run_case(cfg, path=tmp_path / "b.h5", progress=False)
    interrupts._pending = None
    ckpt = checkpoint.checkpoint_path(tmp_path / "b.h5", cfg.hash())
    assert ckpt.name == f"b.{cfg.hash()[:8]}.ckpt"
    assert exc.value.checkpoint == ckpt and exc.value.step == half + 1  # the step under way is taken
    assert not (tmp_path / "b.h5").exists() and ckpt.exists()
    notes = []
    resumed = runner.run_case(cfg, path=tmp_path / "b.h5", progress=False, notify=notes.append)
    assert len(notes) == 1 and notes[0].startswith(f"resuming from checkpoint {ckpt.name} at t = ") \
        and f"step {half + 1} " in notes[0]
    assert not ckpt.exists()  # the result is in place
    assert resumed["n_resumes"] == 1 and 0 < resumed["resumed_from_s"] < resumed["t_end_s"]
    with h5py.File(tmp_path / "a.h5") as a, h5py.File(tmp_path / "b.h5") as b:
        assert a.attrs["data_sha256"] == b.attrs["data_sha256"]  # every dataset, snapshots included
        assert a.attrs["n_snapshots"] == b.attrs["n_snapshots"] >= 3
    for key, value in straight.items():
        if key in ("wall_time_s", "cpu_time_s", "timers_s", "output", "xdmf", "file_size_bytes", "n_resumes"):
            continue
        if isinstance(value, float) and math.isnan(value):
            assert math.isnan(resumed[key]), key
        else:
            assert resumed[key] == value, key


def _interrupted_checkpoint(tmp_path, monkeypatch, tree):
    cfg = C.resolve(tree)
    with monkeypatch.context() as m:
        _interrupt_at(m, 50)
        with pytest.raises(interrupts.Interrupted):
            runner.run_case(cfg, path=tmp_path / "c.h5", progress=False)
    interrupts._pending = None
    return checkpoint.checkpoint_path(tmp_path / "c.h5", cfg.hash())


def _tiny():
    return {"name": "ck", "fidelity": "smoke", "scene": {"length": 0.5}, "run": {"t_end": 0.05}}


@pytest.mark.parametrize("spoil, why", [
    ("config", "of another configuration (hash "),
    ("code", "written by other code (wallimpact "),
    ("truncated", "not a readable HDF5 file"),
    ("state", "its solver state is not that of t = "),
])
def test_a_checkpoint_of_another_case_or_code_or_a_damaged_one_is_not_used(tmp_path, monkeypatch, spoil, why):
    ckpt = _interrupted_checkpoint(tmp_path, monkeypatch, _tiny())
    tree = _tiny()
    if spoil == "config":  # another configuration's checkpoint under this one's name (renamed by hand)
        tree["fluid"] = {"nu": 2e-6}
        ckpt = ckpt.rename(checkpoint.checkpoint_path(tmp_path / "c.h5", C.resolve(tree).hash()))
    elif spoil == "code":
        monkeypatch.setattr(checkpoint, "_fingerprint", "0123456789abcdef")
    elif spoil == "truncated":
        data = ckpt.read_bytes()
        ckpt.write_bytes(data[: len(data) // 2])
    else:  # whole, of this case and code, but its solver's step count is not the one recorded
        with h5py.File(ckpt, "r+") as f:
            f.attrs["n_steps"] = 7
    notes = []
    summary = runner.run_case(C.resolve(tree), path=tmp_path / "c.h5", progress=False, notify=notes.append)
    assert len(notes) == 1 and notes[0].startswith(f"checkpoint {ckpt.name} not used (") and why in notes[0] \
        and notes[0].endswith("; starting from t = 0"), notes
    assert summary["n_resumes"] == 0 and "resumed_from_s" not in summary and not ckpt.exists()
    runner.run_case(C.resolve(tree), path=tmp_path / "d.h5", progress=False)
    with h5py.File(tmp_path / "c.h5") as a, h5py.File(tmp_path / "d.h5") as b:
        assert a.attrs["data_sha256"] == b.attrs["data_sha256"]  # no trace of the unused checkpoint
    assert not list(tmp_path.glob(".*.tmp-*"))  # nor of the case built for the restore


def test_another_configurations_checkpoint_under_the_same_result_name_is_left_alone(tmp_path, monkeypatch):
    """One case at two settings written to one name (`wallimpact run` into results/runs): each has
    its own checkpoint; a run of one neither reads nor removes the other's."""
    other = _interrupted_checkpoint(tmp_path, monkeypatch, _tiny())
    tree = {**_tiny(), "fluid": {"nu": 2e-6}}
    notes = []
    summary = runner.run_case(C.resolve(tree), path=tmp_path / "c.h5", progress=False, notify=notes.append)
    assert notes == [] and summary["n_resumes"] == 0
    assert other.exists() and checkpoint.check(other, C.resolve(_tiny()).hash())


def test_resume_false_starts_afresh_and_removes_the_checkpoint(tmp_path, monkeypatch):
    ckpt = _interrupted_checkpoint(tmp_path, monkeypatch, _tiny())
    notes = []
    summary = runner.run_case(C.resolve(_tiny()), path=tmp_path / "c.h5", progress=False, resume=False,
                              notify=notes.append)
    assert notes == [] and summary["n_resumes"] == 0 and not ckpt.exists()


def test_checkpoint_every_is_not_part_of_a_case_and_0_writes_none(tmp_path, monkeypatch):
    tree = _tiny()
    off = {**tree, "run": {**tree["run"], "checkpoint_every": 0.0}}
    assert C.resolve(tree).hash() == C.resolve(off).hash() == C.resolve(
        {**tree, "run": {**tree["run"], "checkpoint_every": 5.0}}).hash()
    with pytest.raises(C.ConfigError, match=r"run\.checkpoint_every"):
        C.resolve({**tree, "run": {**tree["run"], "checkpoint_every": -1.0}})
    assert not _interrupted_checkpoint(tmp_path, monkeypatch, off).exists()


def test_a_checkpoint_is_written_every_checkpoint_every_seconds_of_wall_time(tmp_path, monkeypatch):
    """With the wall clock moving 1 s a step and run.checkpoint_every = 10 s, a run of N steps
    writes a checkpoint about every 10 steps (and removes it at the end)."""
    clock = {"t": 0.0}
    monkeypatch.setattr(checkpoint.time, "monotonic", lambda: clock["t"])
    written = []
    original = checkpoint.Checkpointer.save

    def save(self):
        written.append(self.attrs()["n_steps"])
        return original(self)
    monkeypatch.setattr(checkpoint.Checkpointer, "save", save)
    cfg = C.resolve({**_tiny(), "run": {"t_end": 0.01, "checkpoint_every": 10.0}})
    original_make = runner.make_simulation

    def make(*args, **kwargs):
        sim = original_make(*args, **kwargs)
        sim.add_callback(lambda s, t, dt: clock.__setitem__("t", clock["t"] + 1.0), EveryStep(), name="clock")
        return sim
    monkeypatch.setattr(runner, "make_simulation", make)
    summary = runner.run_case(cfg, path=tmp_path / "c.h5", progress=False)
    assert written == list(range(10, summary["n_steps"], 10))
    assert not list(tmp_path.glob("*.ckpt"))


def test_a_second_signal_during_the_save_leaves_the_checkpoint_before_and_names_it(tmp_path, monkeypatch):
    """The first signal's save is cut short by a second (Ctrl-C twice): the temporary file goes, the
    periodic checkpoint of step 10 stands, the error names it, and the run goes on from it
    to the uninterrupted result."""
    cfg = C.resolve({**_tiny(), "run": {"t_end": 0.05, "checkpoint_every": 10.0}})
    straight = runner.run_case(cfg, path=tmp_path / "a.h5", progress=False)
    clock = {"t": 0.0}
    original_save = checkpoint.state_of

    def save(parts, path, attrs, snapshots=None):
        if attrs["n_steps"] == 16:  # the save the interrupt asked for: a second signal arrives
            raise interrupts.Interrupted(signal.SIGINT)
        return original_save(parts, path, attrs, snapshots)
    with monkeypatch.context() as m:
        m.setattr(checkpoint.time, "monotonic", lambda: clock["t"])
        m.setattr(checkpoint, "state_of", save)
        original_make = runner.make_simulation

        def make(*args, **kwargs):
            sim = original_make(*args, **kwargs)

            def tick(s, t, dt):
                clock["t"] += 1.0
                if s.solver.n_steps == 15:
                    interrupts._pending = signal.SIGTERM
            sim.add_callback(tick, EveryStep(), name="tick")
            return sim
        m.setattr(runner, "make_simulation", make)
        with pytest.raises(interrupts.Interrupted) as exc:
            runner.run_case(cfg, path=tmp_path / "b.h5", progress=False)
    interrupts._pending = None
    ckpt = checkpoint.checkpoint_path(tmp_path / "b.h5", cfg.hash())
    assert exc.value.checkpoint == ckpt and checkpoint.read_attrs(ckpt)["n_steps"] == 10
    assert not list(tmp_path.glob(".*.tmp-*"))
    resumed = runner.run_case(cfg, path=tmp_path / "b.h5", progress=False)
    assert resumed["resumed_from_s"] > 0 and resumed["n_steps"] == straight["n_steps"]
    with h5py.File(tmp_path / "a.h5") as a, h5py.File(tmp_path / "b.h5") as b:
        assert a.attrs["data_sha256"] == b.attrs["data_sha256"]


def test_a_checkpoint_the_disk_refuses_is_said_once_and_the_run_goes_on(tmp_path, monkeypatch):
    def full(*args, **kwargs):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(checkpoint, "state_of", full)
    notes = []
    cfg = C.resolve({**_tiny(), "run": {"t_end": 0.05, "checkpoint_every": 1e-9}})  # due at every step
    summary = runner.run_case(cfg, path=tmp_path / "c.h5", progress=False, notify=notes.append)
    name = checkpoint.checkpoint_path(tmp_path / "c.h5", cfg.hash()).name
    assert notes == [f"checkpoint {name} not written (No space left on device); the run goes on"]
    assert summary["n_steps"] > 10 and (tmp_path / "c.h5").exists()


# --- the state tree ---------------------------------------------------------------------------
def test_the_state_tree_keeps_types_values_and_shared_references(tmp_path):
    tracker = PocketTracker(P_ATM, 1.4, 1e-4)
    a = Pocket(3, 0.5, 0.125, volume=0.25, parents=(1, 2))
    b = Pocket(5, 0.25, 0.5, how_ended="vented", t_ended=0.75)
    tracker.live = {3: a}
    tracker.ended = [b]
    tracker.next_id, tracker.n_sealed = 6, 2
    sched = TimeInterval(0.5)
    sched.next = 1.5
    holder = TimeInterval(0.25)  # a plain wallimpact object carrying odd values as attributes
    holder.values = [1.0, np.float64(2.0), 3.5]
    holder.mixed = (float("-inf"), 0.0, 7)
    holder.empty, holder.none, holder.text = [], None, "vof"
    holder.arr = np.arange(6, dtype=np.int32).reshape(2, 3)
    holder.same = holder.arr  # one array under two names
    holder.slots = [a]  # the pocket also in the tracker
    holder.nested = {"x": [np.int64(4), 2], "y": {"deep": (1, 2.5)}}
    holder.flag = np.bool_(True)
    holder.zero_d = np.array(2.5)  # a 0-d array stays an array
    holder.single = np.float32(0.1)  # a NumPy scalar keeps its dtype
    holder.singles = [np.float32(0.1), 1.0]
    holder.fortran = np.asfortranarray(np.arange(6.0).reshape(2, 3))
    parts = {"a_holder": holder, "tracker": tracker, "sched": sched}
    path = checkpoint.state_of(parts, tmp_path / "s.ckpt", {"config_hash": "h"})
    fresh_tracker, fresh_sched, fresh_holder = PocketTracker(1.0, 1.0, 1.0), TimeInterval(0.5), TimeInterval(0.25)
    checkpoint.restore_into({"a_holder": fresh_holder, "tracker": fresh_tracker, "sched": fresh_sched}, path)
    assert fresh_sched.next == 1.5 and fresh_tracker.next_id == 6 and fresh_tracker.n_sealed == 2
    assert fresh_tracker.p_atm == P_ATM  # every field, nan (t_ended of a live one) and inf included:
    assert repr(fresh_tracker.live) == repr({3: a}) and repr(fresh_tracker.ended) == repr([b])
    assert fresh_tracker.live[3] is fresh_holder.slots[0]  # still one pocket under both names
    assert type(fresh_tracker.live[3].parents) is tuple and fresh_tracker.live[3].parents == (1, 2)
    h = fresh_holder
    assert h.values == [1.0, 2.0, 3.5] and [type(v) for v in h.values] == [float, np.float64, float]
    assert h.mixed == (float("-inf"), 0.0, 7) and type(h.mixed[2]) is int
    assert h.empty == [] and h.none is None and h.text == "vof" and h.flag is np.True_
    assert h.arr.dtype == np.int32 and np.array_equal(h.arr, np.arange(6).reshape(2, 3)) and h.same is h.arr
    assert h.nested == {"x": [4, 2], "y": {"deep": (1, 2.5)}} and type(h.nested["x"][0]) is np.int64
    assert isinstance(h.zero_d, np.ndarray) and h.zero_d.shape == () and h.zero_d == 2.5
    assert type(h.single) is np.float32 and h.single == np.float32(0.1)
    assert type(h.singles[0]) is np.float32 and h.singles[0] == np.float32(0.1) and type(h.singles[1]) is float
    assert h.fortran.flags.f_contiguous and np.array_equal(h.fortran, np.arange(6.0).reshape(2, 3))


def test_what_the_state_tree_cannot_hold_is_refused_naming_it(tmp_path):
    holder = TimeInterval(0.1)
    holder.func = print
    with pytest.raises(TypeError, match=r"/state/h/func: a builtins.builtin_function_or_method cannot be"):
        checkpoint.state_of({"h": holder}, tmp_path / "s.ckpt", {})
    from collections import namedtuple
    holder = TimeInterval(0.1)
    holder.pair = namedtuple("Pair", "a b")(1, 2)  # would come back a plain tuple
    with pytest.raises(TypeError, match=r"/state/h/pair: a .*Pair cannot be checkpointed"):
        checkpoint.state_of({"h": holder}, tmp_path / "s.ckpt", {})
    holder = TimeInterval(0.1)
    holder.a = np.zeros(10)
    holder.b = holder.a[2:5]  # a view: would come back as a second array
    with pytest.raises(TypeError, match=r"/state/h/a and /state/h/b share memory"):
        checkpoint.state_of({"h": holder}, tmp_path / "s.ckpt", {})
    assert not list(tmp_path.iterdir())  # nothing left, not even the temporary file


@pytest.mark.parametrize("cls", ["os.PathLike", "wallimpact_x.Thing", "wallimpact.checkpoint.Path",
                                 "wallimpact.__main__.main", "wallimpact.air.Pocket.__class__"])
def test_a_checkpoint_naming_a_class_outside_the_package_is_refused(tmp_path, cls):
    """Only a class defined in one of the package's modules is ever made: not another package's,
    not a name a module of ours imports (pathlib.Path), not the CLI's entry point."""
    path = checkpoint.state_of({"s": TimeInterval(0.1)}, tmp_path / "s.ckpt", {})
    with h5py.File(path, "r+") as f:
        f["state/s"].attrs["class"] = cls
    with pytest.raises(checkpoint.CheckpointError, match="not one of wallimpact's|which this code does not have"):
        checkpoint.restore_into({}, path)


def test_show_of_a_folder_lists_complete_damaged_in_progress_and_failed_cases(tmp_path, monkeypatch):
    import json

    from click.testing import CliRunner

    from wallimpact.cli import main
    cases = tmp_path / "sweep" / "cases"
    cases.mkdir(parents=True)
    cfg = C.resolve(_tiny())
    runner.run_case(cfg, path=cases / "a.h5", progress=False)
    damaged = cases / "b.h5"
    damaged.write_bytes((cases / "a.h5").read_bytes()[:4000])
    with monkeypatch.context() as m:
        _interrupt_at(m, 50)
        with pytest.raises(interrupts.Interrupted):
            runner.run_case(cfg, path=cases / "c.h5", progress=False)
    interrupts._pending = None
    (tmp_path / "sweep" / "sweep_status.json").write_text(json.dumps(
        {"n_cases": 4, "n_complete": 1, "failed": {"d": "numerical failure at t = 0.01 s (step 3): ..."}}))
    result = CliRunner().invoke(main, ["show", str(tmp_path / "sweep")])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0] == f"{tmp_path / 'sweep'}: 1 case file(s) complete, 1 damaged, 1 case(s) in progress"
    assert lines[1] == "  its last run (sweep_status.json): 1 of 4 cases complete, 1 failed"
    assert lines[2].startswith("  damaged     b: not a readable HDF5 file")
    assert lines[3].startswith(f"  in progress c.{cfg.hash()[:8]}.ckpt: t = ") and "of 0.05 s (" in lines[3] \
        and ", step 51, " in lines[3] and "not usable" not in lines[3]
    assert lines[4] == "  failed      d: numerical failure at t = 0.01 s (step 3): ..."
    as_json = json.loads(CliRunner().invoke(main, ["show", "--json", str(tmp_path / "sweep")]).output)
    assert as_json["complete"] == ["a"] and list(as_json["damaged"]) == ["b"] and \
        as_json["in_progress"][0]["n_steps"] == 51 and list(as_json["failed_last_run"]) == ["d"]


def test_a_sweep_interrupted_in_a_case_goes_on_from_its_checkpoint(tmp_path, monkeypatch):
    from wallimpact.sweep import run_sweep
    tree = {**_tiny(), "sweep": {"scene.angle_deg": [0, 10]}}
    straight = run_sweep(tree, out=tmp_path / "a", jobs=1, echo=lambda m: None, progress=False)
    assert straight["n_complete"] == 2
    with monkeypatch.context() as m:
        _interrupt_at(m, 50)
        with pytest.raises(interrupts.Interrupted):
            run_sweep(tree, out=tmp_path / "b", jobs=1, echo=lambda m: None, progress=False)
    interrupts._pending = None
    assert len(list((tmp_path / "b" / "ck" / "cases").glob("*.ckpt"))) == 1
    lines = []
    status = run_sweep(tree, out=tmp_path / "b", jobs=1, echo=lines.append, progress=False)
    assert status["n_complete"] == 2 and not list((tmp_path / "b" / "ck" / "cases").glob("*.ckpt"))
    assert lines[0].startswith("sweep ck: 2 cases, 0 already complete, 2 to run, 1 of them from a checkpoint (")
    assert any(ln.startswith("  case ") and ": resuming from checkpoint " in ln for ln in lines), lines
    for name in sorted(p.name for p in (tmp_path / "a" / "ck" / "cases").glob("*.h5")):
        with h5py.File(tmp_path / "a" / "ck" / "cases" / name) as a, \
                h5py.File(tmp_path / "b" / "ck" / "cases" / name) as b:
            assert a.attrs["data_sha256"] == b.attrs["data_sha256"], name
