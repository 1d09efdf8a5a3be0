"""The sweep runner: a config's ``sweep:`` section expanded into cases, run resumably.

``sweep:`` maps config paths to lists, e.g. ``scene.angle_deg: [45, 40, ...]``,
``scene.v0: [2, 4, 6]``, ``solver: [sph, vof]``; the cases are their product.  Each case
has a stable id built from its swept values and the hash of its resolved config; its
result is ``<out>/<name>/cases/<id>.h5``.  A case is *complete* when that file exists,
says ``status = complete`` and carries the same config hash: re-running a sweep skips
complete cases and reruns missing, failed or changed ones, so an interrupted sweep
resumes where it stopped.  Files are only ever renamed into place when complete (see
:mod:`wallimpact.output`), so a partial file is never mistaken for a result.

Cases run in parallel in worker processes (local) or on a Dask cluster; the solver
never knows it is part of a sweep.
"""

from __future__ import annotations

import contextlib
import copy
import fnmatch
import itertools
import json
import math
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path

from . import interrupts
from .checkpoint import checkpoint_path
from .config import Config, ConfigError, _set_dotted, resolve
from .files import remove_stale_temporaries, write_json
from .output import verify

SHORT = {"solver": "", "scene.angle_deg": "a", "scene.v0": "v"}


@dataclass(frozen=True)
class Case:
    """One point of a sweep."""

    id: str
    params: dict  # swept key -> value
    config: Config

    @property
    def hash(self) -> str:
        return self.config.hash()


def _slug(key: str, value) -> str:
    if key in SHORT:
        prefix = SHORT[key]
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            text = f"{value:+g}" if key == "scene.angle_deg" else f"{value:g}"
        else:
            text = str(value)
        return prefix + text
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return f"{key.split('.')[-1]}{text}"


def case_id(params: dict) -> str:
    """Stable, filesystem-safe id from the swept values, e.g. ``sph_a+45_v2``."""
    raw = "_".join(_slug(k, v) for k, v in params.items())
    return re.sub(r"[^A-Za-z0-9_.+-]", "-", raw) or "case"


def expand(tree: dict, overrides: dict | None = None) -> tuple[str, list[Case]]:
    """The sweep's name and its cases, each validated (errors name the sweep key)."""
    tree = copy.deepcopy(tree)
    sweep = tree.pop("sweep", None) or {}
    if not isinstance(sweep, dict):
        raise ConfigError(f"sweep: {sweep!r} is not allowed; expected a mapping of config paths to lists")
    for key, values in sweep.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"sweep.{key}: {values!r} is not allowed; expected a non-empty list of values")
    for key in overrides or {}:
        if key in sweep:
            raise ConfigError(f"--set {key}: is not allowed; the config's sweep: section sweeps {key} "
                              f"over {sweep[key]}; change the list there or remove it from the sweep")
    base = resolve(tree, overrides)  # validates everything that is not swept
    keys = list(sweep)
    cases, seen = [], set()
    for combo in itertools.product(*(sweep[k] for k in keys)):
        params = dict(zip(keys, combo))
        case_tree = base.as_dict()
        for k, v in params.items():
            _set_dotted(case_tree, k, v)
        try:
            cfg = resolve(case_tree)
        except ConfigError as exc:
            raise ConfigError(f"sweep case {params}: {exc}") from None
        cid = case_id(params)
        if cid in seen:
            raise ConfigError(f"sweep: two cases share the id {cid!r}; make the swept values distinct")
        seen.add(cid)
        cases.append(Case(cid, params, cfg))
    return base.name, cases


def is_complete(path: Path, config_hash: str) -> bool:
    """A result file is complete when it opens, says complete, matches the config hash and its
    datasets match the checksum stored when it was written (output.verify)."""
    return Path(path).exists() and verify(path, config_hash) is None


def run_one(config_tree: dict, path: str, threads: int | None = None, force: bool = False) -> dict:
    """Run one case in this process (the unit of work sent to a worker or a Dask cluster).

    Unless ``force``, a case that another sweep process completed meanwhile is not rerun."""
    if threads is not None:
        import numba
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    from .errors import SimulationError
    from .runner import run_case
    t0 = time.perf_counter()
    notes: list[str] = []
    try:
        cfg = resolve(config_tree)
        if not force and is_complete(Path(path), cfg.hash()):  # another sweep process finished it meanwhile
            from .output import read_summary
            return {"status": "complete", "summary": read_summary(path), "wall_time_s": 0.0, "skipped": True}
        summary = run_case(cfg, out_dir=None, path=path, progress=False, resume=not force, notify=notes.append)
        summary.pop("scene_decisions", None)
        return {"status": "complete", "summary": summary, "wall_time_s": time.perf_counter() - t0, "notes": notes}
    except SimulationError as exc:
        return {"status": "failed", "error": str(exc), "wall_time_s": time.perf_counter() - t0, "notes": notes}
    except Exception as exc:  # noqa: BLE001 - one failing case must not stop the sweep
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}", "wall_time_s": time.perf_counter() - t0,
                "notes": notes}


def _worker_init(threads: int, parent: int):
    """A sweep worker: its Numba threads; Ctrl-C at the terminal is the parent's to handle (the
    parent stops the workers itself); and it ends when the parent is gone, however the parent
    died (a SIGKILLed sweep must not leave idle workers behind)."""
    import signal
    import threading
    os.environ["NUMBA_NUM_THREADS"] = str(threads)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # SIGTERM (the parent stopping the sweep, or a batch system the whole job) and SIGHUP are a
    # request the run loop honours between two steps: the running case writes its checkpoint and
    # stops; a repeated signal changes nothing (the parent's SIGKILL after STOP_GRACE_S does)
    for sig in (signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if sig is not None:
            signal.signal(sig, interrupts.request_stop)
    try:  # Linux: the kernel sends SIGTERM when the parent dies
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass

    def watch():  # elsewhere: poll for the parent
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)
    threading.Thread(target=watch, daemon=True).start()


@contextlib.contextmanager
def directory_lock(root: Path):
    """One sweep at a time in a results folder: an exclusive lock on ``root/.lock`` (released by the
    kernel when the holder exits, however it exits, so a lock is never stale), with the holder's
    PID written in it for the message a second sweep gets."""
    import fcntl
    path = root / ".lock"
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
            raise ConfigError(f"--out: {str(root)!r} is in use by another sweep or study (PID {holder}); wait for "
                              "it to finish, or write to another --out") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock


class SweepLog:
    """Append-only JSON-lines log of the sweep's events (results/<name>/sweep.log)."""

    def __init__(self, path: Path):
        self.path = path

    def write(self, **event):
        event["time"] = time.strftime("%Y-%m-%dT%H:%M:%S")
        with open(self.path, "a") as f:
            f.write(json.dumps(event) + "\n")


class SweepProgress:
    """cases done / running / failed and an ETA from the finished cases' mean wall time."""

    def __init__(self, total: int, jobs: int, enabled: bool | None = None, stream=None):
        import sys
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.total, self.jobs = total, jobs
        self.done = self.failed = self.running = 0
        self.t0 = time.perf_counter()

    def show(self):
        if not self.enabled:
            return
        finished = self.done + self.failed
        elapsed = time.perf_counter() - self.t0
        eta = "?"
        if finished:
            left = self.total - finished
            seconds = elapsed / finished * left
            eta = f"{int(seconds // 60)}m{int(seconds % 60):02d}s"
        self.stream.write(f"\r  cases: {self.done} done, {self.running} running, {self.failed} failed, "
                          f"{self.total - finished - self.running} waiting of {self.total}; ETA {eta}   ")
        self.stream.flush()

    def close(self):
        if self.enabled:
            self.stream.write("\n")


def prepare_dir(out: Path, name: str) -> Path:
    """results/<name>/cases, with stale temporary files of dead processes removed."""
    root = out / name
    cases = root / "cases"
    cases.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(cases)
    return root


def run_sweep(tree: dict, out: str | Path = "results", jobs: int | None = None, force: bool = False,
              executor: str = "local", scheduler: str | None = None, overrides: dict | None = None,
              progress: bool | None = None, echo=print, only: tuple[str, ...] = (), checks: bool = True) -> dict:
    """Run every case of a sweep that is not already complete (or only those whose id matches
    one of the glob patterns ``only``); return the sweep's status."""
    name, cases = expand(tree, overrides)
    return run_cases(name, cases, out=out, jobs=jobs, force=force, executor=executor, scheduler=scheduler,
                     progress=progress, echo=echo, only=only, checks=checks)


def check_cases(cases: list[Case]) -> None:
    """The sanity checks of every case (estimate.check), before anything is written; the error names
    the case."""
    from .estimate import check
    from .scene import build
    for case in cases:
        try:
            check(case.config, build(case.config))
        except ConfigError as exc:
            raise ConfigError(f"sweep case {case.id}: {exc}") from None


def select_cases(cases: list[Case], only: tuple[str, ...] = ()) -> list[Case]:
    """The cases whose id matches one of the glob patterns ``only`` (all of them if none is
    given); a pattern that matches no case is an error naming it."""
    if not only:
        return list(cases)
    for pat in only:
        if not isinstance(pat, str) or not any(fnmatch.fnmatchcase(c.id, pat) for c in cases):
            example = cases[0].id if cases else "none"
            raise ConfigError(f"--only: {pat!r} is not allowed; it matches no case (case ids look like {example!r})")
    return [c for c in cases if any(fnmatch.fnmatchcase(c.id, p) for p in only)]


def run_cases(name: str, cases: list[Case], out: str | Path = "results", jobs: int | None = None,
              force: bool = False, executor: str = "local", scheduler: str | None = None,
              progress: bool | None = None, echo=print, kind: str = "sweep", only: tuple[str, ...] = (),
              checks: bool = True, prepare=None) -> dict:
    """Run the cases (results in <out>/<name>/cases/<id>.h5) that are not already complete;
    with ``only`` (glob patterns of case ids), just the matching ones: the others are left as
    they are, and the status counts them as complete or not run.

    One sweep at a time writes into a folder (:func:`directory_lock`).  An interrupt
    (:mod:`wallimpact.interrupts`) stops the sweep within a second or so: the workers are
    stopped, each running case writing its checkpoint first (the next sweep goes on from it;
    ``force`` starts every case afresh), and Interrupted is raised with the status attached.
    ``prepare(root)`` runs once the folder is locked (the study writes its plan)."""
    selected = {c.id for c in select_cases(cases, only)}
    if checks:
        check_cases([c for c in cases if c.id in selected])
    root = Path(out) / name
    try:
        (root / "cases").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out: {str(out)!r} cannot be written ({exc.strerror or exc}); expected a folder this "
                          "user can write") from None
    with directory_lock(root):
        if prepare is not None:  # what the caller writes beside the cases, under the lock
            prepare(root)
        return _run_cases_locked(name, cases, selected, root, jobs, force, executor, scheduler, progress, echo,
                                 kind)


def _run_cases_locked(name, cases, selected, root, jobs, force, executor, scheduler, progress, echo, kind) -> dict:
    root = prepare_dir(root.parent, name)
    log = SweepLog(root / "sweep.log")
    cores = os.cpu_count() or 1
    jobs = max(1, min(jobs or cores, len(cases)))
    threads = max(1, cores // jobs)  # Numba threads per case: jobs x threads <= cores
    env_threads = os.environ.get("NUMBA_NUM_THREADS", "")
    if env_threads.isdigit() and int(env_threads) > 0:
        threads = min(threads, int(env_threads))
    todo, skipped, not_run = [], [], []
    for case in cases:
        path = root / "cases" / f"{case.id}.h5"
        if case.id not in selected:
            (skipped if is_complete(path, case.hash) else not_run).append(case.id)
        elif not force and is_complete(path, case.hash):
            skipped.append(case.id)
        else:
            todo.append((case, path))
    n_resume = 0 if force else sum(checkpoint_path(p, c.hash).exists() for c, p in todo)
    echo(f"{kind} {name}: {len(cases)} cases, {len(skipped)} already complete, {len(todo)} to run"
         + (f", {n_resume} of them from a checkpoint" if n_resume else "")
         + (f", {len(not_run)} not selected by --only" if not_run else "")
         + f" ({executor}, {jobs} job(s) x {threads} thread(s))")
    log.write(event="start", name=name, cases=len(cases), skipped=len(skipped), to_run=len(todo), executor=executor,
              jobs=jobs, threads=threads)
    results = {cid: {"status": "complete", "skipped": True} for cid in skipped}
    bar = SweepProgress(len(todo), jobs, enabled=progress)

    def record(case, res):
        results[case.id] = res
        for line in res.get("notes", ()):
            echo(f"  case {case.id}: {line}")
        if res["status"] == "complete":
            bar.done += 1
            log.write(event="complete", case=case.id, hash=case.hash, wall_time_s=res["wall_time_s"],
                      peak_pressure_pa=res["summary"]["peak_pressure_pa"],
                      **({"resumed_from_s": res["summary"]["resumed_from_s"]}
                         if "resumed_from_s" in res.get("summary", {}) else {}))
        else:
            bar.failed += 1
            log.write(event="failed", case=case.id, hash=case.hash, error=res["error"])
            echo(f"  case {case.id} failed: {res['error']}")
        bar.running = min(bar.jobs, bar.total - bar.done - bar.failed)
        bar.show()

    def status_now():
        failed = {cid: r["error"] for cid, r in results.items() if r["status"] != "complete"}
        n_complete = sum(r["status"] == "complete" for r in results.values())
        return {"name": name, "n_cases": len(cases), "n_complete": n_complete, "n_failed": len(failed),
                "n_skipped": len(skipped), "n_not_run": len(not_run), "failed": failed, "root": str(root)}

    try:
        if not todo:
            pass
        elif executor == "dask":
            _run_dask(todo, scheduler, record, bar, force)
        else:
            _run_local(todo, jobs, threads, record, bar, force)
    except (KeyboardInterrupt, interrupts.Interrupted) as exc:
        bar.close()
        remove_stale_temporaries(root / "cases")  # of the workers just stopped
        status = status_now()
        log.write(event="interrupted", complete=status["n_complete"])
        if isinstance(exc, KeyboardInterrupt):
            exc = interrupts.Interrupted(2)
        exc.status = status
        raise exc from None
    bar.close()
    status = status_now()
    write_json(root / "sweep_status.json", status)
    log.write(event="end", complete=status["n_complete"], failed=status["n_failed"])
    return status


def _run_local(todo, jobs, threads, record, bar, force=False):
    if jobs == 1:  # in this process: the run loop honours an interrupt between two steps
        for case, path in todo:
            interrupts.check()
            bar.running = 1
            bar.show()
            record(case, run_one(case.config.as_dict(), str(path), threads, force))
        return
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    ctx = mp.get_context("spawn")  # fresh interpreters: Numba reads NUMBA_NUM_THREADS at import
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_worker_init,
                               initargs=(threads, os.getpid()))
    futures = {pool.submit(run_one, case.config.as_dict(), str(path), None, force): case for case, path in todo}
    bar.running = min(jobs, len(todo))
    bar.show()
    pending = set(futures)
    try:
        while pending:
            interrupts.check()
            done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for fut in done:
                try:
                    res = fut.result()
                except Exception as exc:  # noqa: BLE001 - a crashed worker fails its case only
                    res = {"status": "failed", "error": f"worker crashed: {exc}", "wall_time_s": math.nan}
                record(futures[fut], res)
    except BaseException:
        _stop_pool(pool)
        raise
    pool.shutdown(wait=True)


STOP_GRACE_S = 10.0  # what a worker gets to write its case's checkpoint (a 320,000-particle SPH case: ~1 s)


def _stop_pool(pool) -> None:
    """Cancel what has not started, stop the workers (SIGTERM, on which a running case writes its
    checkpoint; SIGKILL after STOP_GRACE_S) and wait for them: nothing of the sweep keeps running."""
    workers = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in workers:
        if proc.is_alive():
            proc.terminate()
    deadline = time.monotonic() + STOP_GRACE_S
    for proc in workers:
        proc.join(max(0.0, deadline - time.monotonic()))
        if proc.is_alive():
            proc.kill()
            proc.join(1.0)


def _run_dask(todo, scheduler, record, bar, force=False):
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise ConfigError("--executor: 'dask' is not available; install the extra: pip install wallimpact[dask]") \
            from None
    if not scheduler:
        raise ConfigError("--scheduler: missing; expected the address of a Dask scheduler, e.g. tcp://host:8786")
    with Client(scheduler) as client:
        futures = {client.submit(run_one, case.config.as_dict(), str(path.resolve()), 1, force, pure=False): case
                   for case, path in todo}
        bar.running = len(todo)
        try:
            queue = as_completed(list(futures))
            while not queue.is_empty():
                interrupts.check()
                for fut in queue.next_batch(block=False) or []:
                    try:
                        res = fut.result()
                    except Exception as exc:  # noqa: BLE001
                        res = {"status": "failed", "error": f"dask task failed: {exc}", "wall_time_s": math.nan}
                    record(futures[fut], res)
                time.sleep(0.2)
        except BaseException:
            client.cancel(list(futures))
            raise
