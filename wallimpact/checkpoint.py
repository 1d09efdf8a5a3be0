"""Restart files: the whole state of a running case, so that a long run survives its process.

A case's checkpoint is one HDF5 file beside its result, ``<case>.<hash>.ckpt``, written under a
temporary name and renamed when complete (so a checkpoint on disk is always a whole one, and the
previous one stands until the next is in place).  It holds the state of every object the run
loop carries from one step to the next — the solver (its particles or cells, neighbour lists,
rates, air pockets, timers), the wall recorder, the diagnostics and air records, the schedules
of the callbacks and the stop criteria — and the snapshots written so far.  A run that finds a
checkpoint of the same configuration (its hash) and the same code (the package's sources and
the numerical libraries' versions, :func:`code_fingerprint`) goes on from it, and its result is
the one an uninterrupted run writes, to the bit, when it runs on as many Numba threads
(tests/test_checkpoint.py); on another thread count the parallel sums' order differs, and the
result agrees to round-off only.  A checkpoint of anything else is not used.

The state is stored as a tree that needs no code to be trusted to read it (no pickle): arrays
as datasets, Python scalars, strings and None as 0-d datasets, lists, tuples and dicts as
groups, dataclasses and the run loop's objects as groups of their attributes, each node tagged
with its kind.  An object reached twice (a pocket in a solver's slot list and in its tracker)
is stored once and referred to after, so that after a restart both names hold one object again.

:func:`state_of` and :func:`restore_into` are the two halves; an object restores into the
freshly built object of the same class in place, so the references the run loop's callbacks
hold to it stay valid.  Attributes named in a class's ``CHECKPOINT_STATIC`` (what its
constructor builds from the config alone: the scene, the probes, the grid) are not stored.
"""

from __future__ import annotations

import hashlib
import os
import time
from pathlib import Path

import h5py
import numpy as np

from . import __version__
from .files import temporary_path

FORMAT = 1
SUFFIX = ".ckpt"


class CheckpointError(ValueError):
    """A checkpoint that cannot be used (damaged, of another case or code); the message says why."""


def checkpoint_path(result: str | Path, config_hash: str) -> Path:
    """The checkpoint of the case of ``config_hash`` whose result is ``result``:
    ``<stem>.<hash[:8]>.ckpt`` beside it (two configurations under one result name, e.g. one case
    at two fidelities in ``results/runs``, never share or remove each other's)."""
    result = Path(result)
    return result.with_name(f"{result.stem}.{config_hash[:8]}{SUFFIX}")


_fingerprint: str | None = None


def host_cpu() -> str:
    """The CPU the kernels are compiled for (Numba's target): a resume on another one agrees with
    the uninterrupted run to round-off only (fast-math sums may vectorise differently)."""
    try:
        import llvmlite.binding as llvm
        return str(llvm.get_host_cpu_name())
    except Exception:  # noqa: BLE001 - informative only
        return "unknown"


def code_fingerprint() -> str:
    """sha256 (16 hex digits) of the package's Python sources and the versions of Python, NumPy,
    Numba, llvmlite and SciPy: a checkpoint is resumed only by the code that wrote it."""
    global _fingerprint
    if _fingerprint is None:
        import platform

        import llvmlite
        import numba
        import scipy
        digest = hashlib.sha256()
        digest.update(f"{__version__}|{platform.python_version()}|{np.__version__}|{numba.__version__}|"
                      f"{llvmlite.__version__}|{scipy.__version__}".encode())
        root = Path(__file__).resolve().parent
        for src in sorted(root.rglob("*.py")):
            digest.update(str(src.relative_to(root)).encode())
            digest.update(src.read_bytes())
        _fingerprint = digest.hexdigest()[:16]
    return _fingerprint


# --- the state tree ---------------------------------------------------------------------------
_SCALARS = {bool: "bool", int: "int", float: "float", str: "str"}
_LIST_ARRAYS = {"float": np.float64, "int": np.int64, "bool": np.bool_}
_LIST_NUMPY = (np.float64, np.int64, np.bool_)  # the NumPy scalars a list of numbers may hold as one dataset


def _number_kind(value) -> str | None:
    """"bool", "int" or "float" for a Python or NumPy number, None for anything else."""
    if isinstance(value, (bool, np.bool_)):
        return "bool"
    if isinstance(value, (int, np.integer)):
        return "int"
    if isinstance(value, (float, np.floating)):
        return "float"
    return None


def _dump(group: h5py.Group, name: str, value, memo: dict, arrays: list, where: str) -> None:
    """Write ``value`` as the node ``name`` of ``group`` (``where``: its path, for messages and
    references)."""
    scalar = value is None or isinstance(value, str) or _number_kind(value) is not None
    if not scalar and id(value) in memo:  # an array, container or object met before: a reference to it
        ds = group.create_dataset(name, data=memo[id(value)], dtype=h5py.string_dtype())
        ds.attrs["kind"] = "ref"
        return
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biufc":
            raise TypeError(f"{where}: an array of dtype {value.dtype} cannot be checkpointed (numbers only)")
        memo[id(value)] = where
        arrays.append((value, where))
        ds = group.create_dataset(name, data=value)
        ds.attrs["kind"] = "array"
        ds.attrs["fortran"] = bool(value.ndim > 1 and value.flags.f_contiguous and not value.flags.c_contiguous)
    elif value is None:
        ds = group.create_dataset(name, data=0)
        ds.attrs["kind"] = "none"
    elif isinstance(value, str):
        ds = group.create_dataset(name, data=value, dtype=h5py.string_dtype())
        ds.attrs["kind"] = "str"
    elif type(value) in _SCALARS:
        kind = _number_kind(value)
        ds = group.create_dataset(name, data=np.asarray(value, dtype=_LIST_ARRAYS[kind]))
        ds.attrs["kind"] = kind
    elif _number_kind(value) is not None:  # a NumPy scalar: its own dtype
        ds = group.create_dataset(name, data=np.asarray(value))
        ds.attrs["kind"] = "np_scalar"
    elif type(value) in (list, tuple):
        memo[id(value)] = where
        seq = "list" if type(value) is list else "tuple"
        kinds = {_number_kind(v) if type(v) in _SCALARS or type(v) in _LIST_NUMPY else None for v in value}
        if value and len(kinds) == 1 and None not in kinds:  # numbers of one kind: one dataset
            kind = kinds.pop()
            ds = group.create_dataset(name, data=np.asarray(value, dtype=_LIST_ARRAYS[kind]))
            ds.attrs["kind"] = f"{seq}_{kind}"
            ds.attrs["numpy_items"] = np.array([type(v) not in _SCALARS for v in value], dtype=bool)
            return
        sub = group.create_group(name)
        sub.attrs["kind"] = seq
        sub.attrs["length"] = len(value)
        for k, v in enumerate(value):
            _dump(sub, str(k), v, memo, arrays, f"{where}/{k}")
    elif type(value) is dict:
        memo[id(value)] = where
        keys = list(value)
        if not (all(type(k) is str for k in keys) or all(type(k) is int for k in keys)):
            raise TypeError(f"{where}: a dict's keys must be all str or all int to be checkpointed")
        bad = [k for k in keys if str(k) in ("", ".") or "/" in str(k)]
        if bad:
            raise TypeError(f"{where}: the dict key {bad[0]!r} cannot name an HDF5 node")
        sub = group.create_group(name)
        sub.attrs["kind"] = "dict"
        sub.attrs["int_keys"] = bool(keys) and type(keys[0]) is int
        sub.attrs["order"] = np.array([str(k) for k in keys], dtype=h5py.string_dtype())
        for k in keys:
            _dump(sub, str(k), value[k], memo, arrays, f"{where}/{k}")
    elif hasattr(value, "__dict__") and not isinstance(value, type) and _ours(type(value)):
        memo[id(value)] = where
        sub = group.create_group(name)
        sub.attrs["kind"] = "object"
        sub.attrs["class"] = _class_name(value)
        static = set(getattr(type(value), "CHECKPOINT_STATIC", ()))
        for key in sorted(vars(value)):
            if key not in static:
                _dump(sub, key, vars(value)[key], memo, arrays, f"{where}/{key}")
    else:
        raise TypeError(f"{where}: a {type(value).__module__}.{type(value).__name__} cannot be checkpointed; name "
                        "it in its class's CHECKPOINT_STATIC if the constructor rebuilds it")


def _check_no_views(arrays: list) -> None:
    """Two stored arrays that share memory would come back as two: refuse (a view of another
    attribute's array must be rebuilt by the code, not stored)."""
    for k, (a, wa) in enumerate(arrays):
        for b, wb in arrays[k + 1:]:
            if a.size and b.size and np.may_share_memory(a, b) and np.shares_memory(a, b):
                raise TypeError(f"{wa} and {wb} share memory: a checkpoint would restore them as two arrays")


def _ours(cls) -> bool:
    """Whether ``cls`` is a class of this package (the only ones a checkpoint stores or makes)."""
    module = getattr(cls, "__module__", "") or ""
    return (module == "wallimpact" or module.startswith("wallimpact.")) and "__main__" not in module.split(".")


def _class_name(value) -> str:
    return f"{type(value).__module__}.{type(value).__qualname__}"


def _load(node, memo: dict, where: str, into=None):
    """The value of ``node`` (restored into ``into`` in place when both are the same class's objects)."""
    kind = node.attrs["kind"]
    if kind == "ref":
        target = node.asstr()[()]
        if target not in memo:
            raise CheckpointError(f"checkpoint: {where} refers to {target}, which comes later or is missing")
        return memo[target]
    if kind == "array":
        value = np.asarray(node[...])  # a 0-d dataset too comes back an array
        if node.attrs.get("fortran", False):
            value = np.asfortranarray(value)
        memo[where] = value
        return value
    if kind == "none":
        return None
    if kind == "str":
        return node.asstr()[()]
    if kind in ("bool", "int", "float"):
        return {"bool": bool, "int": int, "float": float}[kind](node[()])
    if kind == "np_scalar":
        return node[()]
    if kind.startswith(("list_", "tuple_")):
        data = np.asarray(node[()])
        values = [d if m else d.item() for d, m in zip(data, node.attrs["numpy_items"])]
        value = values if kind.startswith("list_") else tuple(values)
        memo[where] = value
        return value
    if kind in ("list", "tuple"):
        items: list = []
        if kind == "list":
            memo[where] = items
        for k in range(int(node.attrs["length"])):
            items.append(_load(node[str(k)], memo, f"{where}/{k}"))
        if kind == "tuple":
            items = tuple(items)
            memo[where] = items
        return items
    if kind == "dict":
        out: dict = {}
        memo[where] = out
        int_keys = bool(node.attrs["int_keys"])
        for key in node.attrs["order"]:
            key = key.decode() if isinstance(key, bytes) else str(key)
            out[int(key) if int_keys else key] = _load(node[key], memo, f"{where}/{key}")
        return out
    if kind == "object":
        cls_name = node.attrs["class"]
        cls_name = cls_name.decode() if isinstance(cls_name, bytes) else str(cls_name)
        if into is None or _class_name(into) != cls_name:
            into = _new(cls_name, where)
        memo[where] = into
        for key in _ordered(node):
            current = getattr(into, key, None)
            object.__setattr__(into, key, _load(node[key], memo, f"{where}/{key}", into=current))
        return into
    raise CheckpointError(f"checkpoint: {where} has an unknown kind {kind!r}")


def _ordered(group) -> list[str]:
    """A group's children in the order they were written (sorted names, as :func:`_dump` writes an
    object's attributes), so a reference is read after what it refers to."""
    return sorted(group.keys())


def _new(cls_name: str, where: str):
    """A blank instance of a class defined in one of the package's own modules (never anything
    else: not a name a module imports, not the CLI's entry point)."""
    import importlib
    import sys
    module_name, _, qualname = cls_name.rpartition(".")
    if not (module_name == "wallimpact" or module_name.startswith("wallimpact.")) or \
            "__main__" in module_name.split(".") or "." in qualname:
        raise CheckpointError(f"checkpoint: {where} is of class {cls_name}, not one of wallimpact's")
    try:
        module = sys.modules.get(module_name) or importlib.import_module(module_name)
        cls = getattr(module, qualname)
    except (ImportError, AttributeError):
        raise CheckpointError(f"checkpoint: {where} is of class {cls_name}, which this code does not have") from None
    if not isinstance(cls, type) or cls.__module__ != module_name:
        raise CheckpointError(f"checkpoint: {where} is of class {cls_name}, not one of wallimpact's")
    return cls.__new__(cls)


def state_of(parts: dict, path: str | Path, attrs: dict, snapshots: h5py.File | None = None) -> Path:
    """Write ``parts`` (name -> object), ``attrs`` and the /snapshots group of the open case file
    ``snapshots`` (if any) into the checkpoint ``path``, atomically."""
    path = Path(path)
    tmp = temporary_path(path)
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["code_fingerprint"] = code_fingerprint()
            f.attrs["wallimpact_version"] = __version__
            for key, value in attrs.items():
                f.attrs[key] = value
            memo: dict = {}
            arrays: list = []
            state = f.create_group("state")
            for name in sorted(parts):
                _dump(state, name, parts[name], memo, arrays, f"/state/{name}")
            _check_no_views(arrays)
            if snapshots is not None and "snapshots" in snapshots:
                snapshots.file.flush()
                snapshots.copy(snapshots["snapshots"], f, "snapshots")
            f.attrs["status"] = "complete"
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def read_attrs(path: str | Path) -> dict:
    """The root attributes of a checkpoint; CheckpointError when it is not a readable, whole one."""
    try:
        with h5py.File(path, "r") as f:
            attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    except OSError as exc:
        raise CheckpointError(f"not a readable HDF5 file ({str(exc).split(';')[0][:80]})") from None
    if attrs.get("status") != "complete" or attrs.get("format") != FORMAT:
        raise CheckpointError(f"not a whole checkpoint of format {FORMAT}")
    return attrs


def check(path: str | Path, config_hash: str) -> dict:
    """The checkpoint's attributes when it can resume a case of ``config_hash`` with this code;
    CheckpointError saying why not otherwise."""
    attrs = read_attrs(path)
    if attrs.get("config_hash") != config_hash:
        raise CheckpointError(f"of another configuration (hash {attrs.get('config_hash')})")
    if attrs.get("code_fingerprint") != code_fingerprint():
        raise CheckpointError(f"written by other code (wallimpact {attrs.get('wallimpact_version')}, "
                              f"fingerprint {attrs.get('code_fingerprint')}, this code {code_fingerprint()})")
    return attrs


def restore_into(parts: dict, path: str | Path) -> None:
    """Restore each object of ``parts`` (name -> the freshly built object) in place from ``path``."""
    memo: dict = {}
    try:
        with h5py.File(path, "r") as f:
            state = f["state"]
            missing = sorted(set(parts) - set(state))
            if missing:
                raise CheckpointError(f"checkpoint: no state for {', '.join(missing)}")
            for name in sorted(state):
                if name in parts:
                    _load(state[name], memo, f"/state/{name}", into=parts[name])
                else:
                    _load(state[name], memo, f"/state/{name}")
    except (OSError, KeyError) as exc:
        raise CheckpointError(f"checkpoint: unreadable ({type(exc).__name__}: {str(exc)[:80]})") from None


def restore_snapshots(path: str | Path, dest: h5py.File) -> int:
    """Copy the checkpoint's snapshots into the open case file ``dest``; their number."""
    with h5py.File(path, "r") as f:
        if "snapshots" not in f:
            return 0
        f.copy(f["snapshots"], dest, "snapshots")
        return len(f["snapshots"])


class Checkpointer:
    """When a running case writes its checkpoint: every ``every_s`` seconds of wall-clock time
    (:meth:`due`), and when an interrupt is pending (the run loop asks).  ``parts()`` gives the
    objects to store, ``attrs()`` the root attributes (config hash, time, step ...),
    ``snapshots()`` the open case file whose snapshots go with them (or None)."""

    def __init__(self, path: str | Path, every_s: float, parts, attrs, snapshots=lambda: None, notify=print):
        self.path, self.every_s = Path(path), every_s
        self.parts, self.attrs, self.snapshots, self.notify = parts, attrs, snapshots, notify
        self.last = time.monotonic()
        self.n_written = 0
        self.n_failed = 0
        self.current = False  # whether the file at ``path`` is of this run (written by it, or resumed from)
        self.seconds = 0.0  # spent writing

    def due(self) -> bool:
        return self.every_s > 0 and time.monotonic() - self.last >= self.every_s

    def save(self) -> Path | None:
        """Write the checkpoint; None when it could not be (the disk refused it, or a value of the
        state cannot be stored): said once by ``notify``, and the run goes on (a full disk must not
        end a run that could still finish); the last whole checkpoint stands."""
        try:
            state_of(self.parts(), self.path, self.attrs(), self.snapshots())
        except (OSError, TypeError, ValueError) as exc:
            self.last = time.monotonic()
            why = exc.strerror if isinstance(exc, OSError) and exc.strerror else f"{type(exc).__name__}: {exc}"
            if not self.n_failed:
                self.notify(f"checkpoint {self.path.name} not written ({why}); the run goes on")
            self.n_failed += 1
            return None
        self.last = time.monotonic()
        self.current = True
        return self.path
