"""The HDF5 writer: one self-describing file per case, written atomically.

The file is written under a hidden temporary name beside its destination and renamed
only when complete, so a file with the final name is always a complete result; a run
that fails or is interrupted leaves nothing under that name (the temporary file is
removed).  Layout (documented in docs/hdf5-layout.md):

/                      attrs: wallimpact_version, solver, config_yaml, config_hash, status,
                              wall_time_s, cpu_time_s, n_steps, n_particles|n_cells, summary values,
                              data_sha256 (of every dataset: see :func:`data_checksum`)
/scene                 attrs: decisions (what the scene builder chose and why)
/wall/s, /wall/xy, /wall/normal, /wall/weight            [point]
/wall/time             [sample]    start of each sample_dt interval (s)
/wall/pressure         [sample, point]  max over the interval's steps (Pa)
/wall/pressure_mean    [sample, point]  time mean over the interval (Pa)
/wall/pressure_instant [sample, point]  value at the interval's first step (Pa)
/wall/force, /wall/force_mean, /wall/force_instant     [sample]  (N/m), same three reductions
/diagnostics/time, dt, mass, kinetic_energy, max_density_error, escaped_mass_fraction, n_in_walls  [record]
/snapshots/NNNNN/...   per snapshot (attr time): fields of the solver, float32; the root attribute
                       snapshot_layout says how to read them: particles (1D x, y, fields) or grid
                       (2D images [ny, nx] on the cell centres xc [nx], yc [ny])
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import h5py
import numpy as np

from . import __version__
from .files import read_attrs, temporary_path

COMPRESSION = dict(compression="gzip", compression_opts=4, shuffle=True)

UNITS = {
    "s": "m", "xy": "m", "normal": "1", "weight": "m", "time": "s", "pressure": "Pa", "pressure_mean": "Pa",
    "pressure_instant": "Pa", "force": "N/m", "force_mean": "N/m", "force_instant": "N/m", "dt": "s",
    "mass": "kg/m", "kinetic_energy": "J/m", "max_density_error": "1", "x": "m", "y": "m", "u": "m/s",
    "v": "m/s", "p": "Pa", "rho": "kg/m^3",
}


class CaseWriter:
    """Streams a case into a temporary HDF5 file; :meth:`finish` renames it into place."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = temporary_path(self.path)
        self.file = h5py.File(self.tmp, "w")
        self.file.attrs["status"] = "running"
        self.n_snapshots = 0

    def write_snapshot(self, t: float, fields: dict[str, np.ndarray]) -> None:
        group = self.file.create_group(f"snapshots/{self.n_snapshots:05d}")
        group.attrs["time"] = t
        for key, value in fields.items():
            ds = group.create_dataset(key, data=value, **(COMPRESSION if value.size > 64 else {}))
            if key in UNITS:
                ds.attrs["units"] = UNITS[key]
        self.n_snapshots += 1

    def finish(self, attrs: dict, groups: dict[str, dict[str, np.ndarray]], snapshot_layout: str = "") -> Path:
        """Write the root attributes and the groups, mark complete, close and rename."""
        f = self.file
        for name, datasets in groups.items():
            group = f.require_group(name)
            for key, value in datasets.items():
                if isinstance(value, str):
                    group.attrs[key] = value
                    continue
                value = np.asarray(value)
                if value.dtype == np.float64 and value.ndim == 2:
                    value = value.astype(np.float32)  # pressure maps: float32 is 7 digits, plenty
                ds = group.create_dataset(key, data=value, **(COMPRESSION if value.size > 64 else {}))
                if key in UNITS:
                    ds.attrs["units"] = UNITS[key]
        f.attrs["wallimpact_version"] = __version__
        for key, value in attrs.items():
            f.attrs[key] = value
        f.attrs["n_snapshots"] = self.n_snapshots
        f.flush()
        f.attrs["data_sha256"] = data_checksum(f)
        if snapshot_layout:
            f.attrs["snapshot_layout"] = snapshot_layout
        f.attrs["status"] = "complete"
        f.close()
        os.replace(self.tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the temporary file: nothing is left under the final name."""
        try:
            self.file.close()
        except Exception:  # noqa: BLE001 - the file may already be closed or broken
            pass
        self.tmp.unlink(missing_ok=True)


def data_checksum(f: h5py.File) -> str:
    """sha256 of every dataset of an open file: its path, dtype, shape and bytes, in sorted order
    (attributes are not covered: they are what says whether a file is complete)."""
    digest = hashlib.sha256()
    names = []
    f.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
    for name in sorted(names):
        ds = f[name]
        data = np.ascontiguousarray(ds[()])
        digest.update(f"{name}|{data.dtype.str}|{data.shape}|".encode())
        digest.update(data.tobytes())
    return digest.hexdigest()


def verify(path: str | Path, config_hash: str | None = None) -> str | None:
    """None when ``path`` is a complete case file whose datasets are intact (and whose config hash
    is ``config_hash``, when given); otherwise the reason it is not, in a few words.  Files
    written before checksums existed (no data_sha256) are taken as they are."""
    try:
        with h5py.File(path, "r") as f:
            status = f.attrs.get("status")
            if status != "complete":
                return f"incomplete (status {status!r})"
            if config_hash is not None and f.attrs.get("config_hash") != config_hash:
                return "another configuration (config hash differs)"
            stored = f.attrs.get("data_sha256")
            if stored is not None:
                try:
                    actual = data_checksum(f)
                except (OSError, KeyError, ValueError) as exc:
                    return f"datasets unreadable ({type(exc).__name__})"
                if actual != stored:
                    return "datasets damaged (checksum differs from the one stored when it was written)"
    except OSError as exc:
        return f"not a readable HDF5 file ({str(exc).split(';')[0][:80]})"
    return None


def read_summary(path: str | Path) -> dict:
    """Root attributes of a case file as plain Python values."""
    return read_attrs(path)
