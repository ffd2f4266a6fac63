"""The HDF5 table format: written atomically, read lazily, validated on open.

Layout (DESIGN.md, "Tables"): root attributes ``format``, ``format_version``, ``problem``,
``config_yaml`` (the effective config), ``config_source`` (the input file's text), ``overrides``,
``dubins_nav_version``, ``created``; one 1-D coordinate dataset per grid axis at the root, marked as
an HDF5 dimension scale with ``periodic``, ``units``, ``lo``, ``step`` attributes; one group per
solution (``/`` for a single one) holding float32 datasets over the grid with the axes attached and,
on each solved dataset, ``solver_*`` attributes (sweeps, residual, seconds, tolerance, converged,
error_estimate, method). Plain h5py and ``xarray.open_dataset(path, engine="h5netcdf")`` read it.
"""

from __future__ import annotations

import datetime
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import __version__
from .grid import Axis, Grid

FORMAT = "dubins-nav-table"
FORMAT_VERSION = 1


class TableError(Exception):
    """A table that cannot be used: missing, not HDF5, another format or version, inconsistent."""


@dataclass
class TableData:
    """What ``write`` stores: ``groups[name][dataset]`` grid-shaped arrays; ``solver[name][dataset]``
    the SolverStats attributes of solved datasets; ``attrs`` extra root attributes."""

    problem: str
    grid: Grid
    groups: dict[str, dict[str, np.ndarray]]
    solver: dict[str, dict[str, dict]] = field(default_factory=dict)
    attrs: dict[str, object] = field(default_factory=dict)
    group_attrs: dict[str, dict[str, object]] = field(default_factory=dict)


def _attr(v):
    if isinstance(v, bool):
        return np.int8(v)
    if v is None:
        return ""
    return v


def write(path: str | Path, data: TableData, config_yaml: str, config_source: str = "",
          overrides: list[str] | None = None) -> Path:
    """Write ``data`` to ``path`` atomically (temporary name in the same folder, then rename)."""
    import h5py

    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs.update({"format": FORMAT, "format_version": FORMAT_VERSION, "problem": data.problem,
                            "config_yaml": config_yaml, "config_source": config_source,
                            "overrides": "\n".join(overrides or []), "dubins_nav_version": __version__,
                            "created": datetime.datetime.now(datetime.timezone.utc).isoformat(
                                timespec="seconds")})
            f.attrs.update({k: _attr(v) for k, v in data.attrs.items()})
            scales = []
            for ax in data.grid.axes:
                ds = f.create_dataset(ax.name, data=ax.coords())
                ds.attrs.update({"periodic": np.int8(ax.periodic), "units": ax.units, "lo": ax.lo,
                                 "step": ax.step})
                ds.make_scale(ax.name)
                scales.append(ds)
            for gname, arrays in data.groups.items():
                grp = f if gname in ("", "/") else f.create_group(gname)
                grp.attrs.update({k: _attr(v) for k, v in data.group_attrs.get(gname, {}).items()})
                for name, arr in arrays.items():
                    arr = np.asarray(arr)
                    if arr.shape != data.grid.shape:
                        raise ValueError(f"{gname}/{name}: shape {arr.shape} is not the grid's {data.grid.shape}")
                    dtype = np.int8 if arr.dtype == bool else np.float32
                    ds = grp.create_dataset(name, data=np.asarray(arr, dtype=dtype),
                                            chunks=chunk_shape(arr.shape, np.dtype(dtype).itemsize),
                                            compression="gzip", compression_opts=4, shuffle=True)
                    for k, sc in enumerate(scales):
                        ds.dims[k].attach_scale(sc)
                    stats = data.solver.get(gname, {}).get(name)
                    if stats:
                        ds.attrs.update({f"solver_{k}": _attr(v) for k, v in stats.items()})
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def chunk_shape(shape: tuple[int, ...], itemsize: int, target: int = 2**20) -> tuple[int, ...] | None:
    """HDF5 chunks of whole trailing axes, about ``target`` bytes each (one r_w row of a 4-D table is
    a handful of chunks); None (contiguous) for arrays smaller than one chunk."""
    if int(np.prod(shape, dtype=np.int64)) * itemsize <= target:
        return None
    chunks, size = list(shape), int(np.prod(shape, dtype=np.int64)) * itemsize
    for a in range(len(shape)):
        if size <= target:
            break
        inner = size // shape[a]
        chunks[a] = max(1, min(shape[a], target // max(inner, 1)))
        size = inner * chunks[a]
    return tuple(chunks)


class Table:
    """A table file opened for lookups; arrays are read on first use and cached."""

    def __init__(self, path: str | Path, problem: str | None = None):
        import h5py

        self.path = Path(path)
        if not self.path.exists():
            raise TableError(f"{self.path}: no such table file")
        try:
            f = h5py.File(self.path, "r")
        except OSError:
            raise TableError(f"{self.path}: not an HDF5 file (or damaged)") from None
        with f:
            fmt = f.attrs.get("format")
            if fmt != FORMAT:
                raise TableError(f"{self.path}: not a dubins-nav table (format attribute {fmt!r})")
            ver = int(f.attrs.get("format_version", -1))
            if ver != FORMAT_VERSION:
                raise TableError(f"{self.path}: table format version {ver}, but this dubins-nav "
                                 f"({__version__}) reads version {FORMAT_VERSION}; solve it again")
            self.attrs = {k: _plain(v) for k, v in f.attrs.items()}
            self.problem = str(self.attrs["problem"])
            if problem is not None and self.problem != problem:
                raise TableError(f"{self.path}: a {self.problem!r} table, expected {problem!r}")
            axes = []
            for ds in _root_scales(f):
                a = ds.attrs
                axes.append(Axis(ds.name.strip("/"), float(a["lo"]), float(a["step"]), ds.shape[0],
                                 bool(a["periodic"]), str(a["units"])))
            self.grid = Grid(tuple(axes))
            self.datasets: dict[str, list[str]] = {}
            self.solver: dict[str, dict[str, dict]] = {}
            self.group_attrs: dict[str, dict] = {}
            for gname, grp in [("/", f)] + [(k, v) for k, v in f.items() if isinstance(v, h5py.Group)]:
                names = [k for k, v in grp.items() if isinstance(v, h5py.Dataset) and v.ndim == len(axes)]
                if not names:
                    continue
                for n in names:
                    if grp[n].shape != self.grid.shape:
                        raise TableError(f"{self.path}: {gname}/{n} has shape {grp[n].shape}, "
                                         f"but the axes give {self.grid.shape}")
                self.datasets[gname] = names
                if gname != "/":  # the root's attributes are self.attrs
                    self.group_attrs[gname] = {k: _plain(v) for k, v in grp.attrs.items()}
                self.solver[gname] = {n: {k[7:]: _plain(v) for k, v in grp[n].attrs.items()
                                          if k.startswith("solver_")} for n in names}
        self._cache: dict[tuple[str, str], np.ndarray] = {}

    def array(self, name: str, group: str = "/") -> np.ndarray:
        """Dataset ``name`` of ``group`` as a float32 array of the grid's shape."""
        import h5py

        key = (group, name)
        if key not in self._cache:
            if name not in self.datasets.get(group, []):
                raise TableError(f"{self.path}: no dataset {name!r} in group {group!r} "
                                 f"(has {', '.join(self.datasets.get(group, [])) or 'nothing'})")
            with h5py.File(self.path, "r") as f:
                self._cache[key] = (f if group == "/" else f[group])[name][...]
        return self._cache[key]

    def check_config(self, config_yaml: str) -> None:
        """Refuse a table solved from another effective config."""
        if self.attrs.get("config_yaml") != config_yaml:
            raise TableError(f"{self.path}: solved from a different config; solve it again "
                             "(`dubins-nav tables info` shows the one it was solved from)")


def _root_scales(f):
    scales = [v for k, v in f.items() if getattr(v, "ndim", None) == 1 and v.attrs.get("CLASS") == b"DIMENSION_SCALE"]
    order = None
    for grp in [f] + [v for v in f.values() if hasattr(v, "keys")]:
        for v in grp.values():
            if getattr(v, "ndim", 0) > 1 and all(len(d) for d in v.dims):
                order = [v.dims[k][0].name.strip("/") for k in range(v.ndim)]
                break
        if order:
            break
    if order is None:
        return scales
    by_name = {s.name.strip("/"): s for s in scales}
    return [by_name[n] for n in order]


def _plain(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v
