"""The HDF5 table format: written atomically, read lazily, validated on open.

Layout (docs/model.md#table-format): root attributes ``format``, ``format_version``, ``problem``,
``config_yaml`` (the effective config), ``config_source`` (the input file's text), ``overrides``,
``dubins_nav_version``, ``created``; one 1-D coordinate dataset per grid axis at the root, marked as
an HDF5 dimension scale with ``periodic``, ``units``, ``lo``, ``step`` attributes; one group per
solution (``/`` for a single one) holding float32 datasets over the grid with the axes attached and,
on each solved dataset, ``solver_*`` attributes (sweeps, residual, seconds, tolerance, converged,
error_estimate, method). Plain h5py and ``xarray.open_dataset(path, engine="h5netcdf")`` read it.
"""

from __future__ import annotations

import datetime
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from . import __version__
from .grid import Axis, Grid

FORMAT = "dubins-nav-table"
FORMAT_VERSION = 1


class TableError(Exception):
    """A table that cannot be used: missing, not HDF5, another format or version, inconsistent."""


# rows of a dataset made and written at a time: a few MiB, whatever the grid (beside the half arrays)
SLAB_BYTES = 4 * 2**20


@dataclass(frozen=True)
class Slabs:
    """A grid-shaped dataset that ``write`` stores a slab of axis-0 rows at a time: ``rows(lo, hi)``
    makes rows ``lo:hi`` (shape ``(hi - lo,) + shape[1:]``), so the whole array never exists (the
    4-D tables unfold their mirror half and round to float32 slab by slab). ``np.asarray`` makes
    the whole array (tests, small tables)."""

    shape: tuple[int, ...]
    rows: Callable[[int, int], np.ndarray]

    def __array__(self, dtype=None, copy=None):
        whole = self.rows(0, self.shape[0])
        return whole if dtype is None else whole.astype(dtype)


@dataclass
class TableData:
    """What ``write`` stores: ``groups[name][dataset]`` grid-shaped arrays or ``Slabs``;
    ``solver[name][dataset]`` the SolverStats attributes of solved datasets; ``attrs`` extra root
    attributes."""

    problem: str
    grid: Grid
    groups: dict[str, dict[str, np.ndarray]]
    solver: dict[str, dict[str, dict]] = field(default_factory=dict)
    attrs: dict[str, object] = field(default_factory=dict)
    group_attrs: dict[str, dict[str, object]] = field(default_factory=dict)
    # on MPI ranks (mca/ranks.py), the rows of axis 0 this rank's ``Slabs`` make (``Unfold.held``):
    # ``write`` collects each slab from the ranks that hold it; None: every dataset is whole here
    held: tuple[int, int] | None = None

    def whole(self, group: str = "/") -> dict[str, np.ndarray]:
        """The datasets of ``group`` as whole arrays (``Slabs`` made whole; arrays as they are)."""
        return {name: np.asarray(arr) for name, arr in self.groups[group].items()}


@dataclass(frozen=True)
class Values:
    """What a dataset's cells may hold: numbers in [lo, hi] (float32 rounding allowed, see
    ``ROUNDING``; inf where ``hi`` is), or with ``among`` only those values (a control set, a
    mask's 0 and 1). ``source`` names where the bounds come from in messages (``model.penalty``)."""

    lo: float = 0.0
    hi: float = np.inf
    among: tuple[float, ...] | None = None
    source: str = ""


# a cost-to-go or an expected time (s): never negative, inf where the target is never reached
NONNEGATIVE = Values(0.0)
MASK = Values(0.0, 1.0, (0.0, 1.0), "the mask values")


def up_to(hi: float, source: str) -> Values:
    """Values in [0, ``hi``]: a hazard (hi = M) or a probability (hi = 1)."""
    return Values(0.0, float(hi), None, source)


def among(controls, source: str) -> Values:
    """Only the values ``controls`` (a control set, rad/s)."""
    c = tuple(float(x) for x in controls)
    return Values(min(c), max(c), c, source)


@dataclass(frozen=True)
class Contents:
    """What a table solved from one config holds (each problem's ``table_contents(config)``):
    ``attrs[group][name] = (config key, value)`` the attributes the config fixes ("/": the root
    attributes), ``datasets[group][name]`` the values each dataset may hold, every group a table
    must have except the ``optional`` ones (checked when present)."""

    attrs: dict[str, dict[str, tuple[str, object]]]
    datasets: dict[str, dict[str, Values]]
    optional: tuple[str, ...] = ()
    # how ``hazard`` follows from the other datasets where a group holds it: "value - time" (a
    # running cost of 1 s/s: H = max(V - T, 0)) or "value" (no running cost: V is the hazard)
    hazard: Literal["value - time", "value"] = "value - time"

    def fixed(self, group: str = "/") -> dict[str, object]:
        """The attributes of ``group`` its config fixes, name -> value: what a solve writes."""
        return {name: value for name, (_, value) in self.attrs.get(group, {}).items()}


def _attr(v):
    if isinstance(v, bool):
        return np.int8(v)
    if v is None:
        return ""
    return v


def write(path: str | Path, data: TableData, config_yaml: str, config_source: str = "",
          overrides: list[str] | None = None) -> Path:
    """Write ``data`` to ``path`` atomically: HDF5 writes a temporary file in the same folder,
    which is synced and renamed; a failure removes it. HDF5 cannot survive a write that fails
    for want of space (its half-closed objects can crash the process when closed), so the disk
    is checked first for the table uncompressed (``file_bound``) and a table that might not fit
    is refused before anything is written. Written to disk as it is made, not built in memory: a
    4-D table's compressed image is 8.5 bytes a cell, which would sit beside the solve's arrays.
    On MPI ranks every rank calls it: rank 0 writes, collecting the slabs the others hold
    (``_from_ranks``)."""
    from .mca.ranks import world

    if world().distributed:
        return _from_ranks(world(), Path(path), data, config_yaml, config_source, overrides)
    return _write_here(path, data, config_yaml, config_source, overrides)


# the tag of the slab requests and replies between rank 0 and the ranks holding the rows
SLAB_TAG = 77


def _from_ranks(w, path: Path, data: TableData, config_yaml: str, config_source: str,
                overrides: list[str] | None) -> Path:
    """``write`` on MPI ranks: rank 0 writes the file, asking each rank for the rows of each slab
    it holds (``TableData.held``) as the slab is written, so no rank holds more than its own
    rows and a slab; the other ranks answer until rank 0 is done. Each solved dataset's
    attributes gain every rank's peak memory (``solver_rank_peak_bytes``). Rank 0's failure is
    every rank's (an OutputError; rank 0 alone reports it)."""
    import resource

    from .atomic import OutputError

    held = w.comm.allgather(data.held)
    peak = np.array(w.comm.allgather(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024), dtype=np.int64)
    solver = {g: {n: {**stats, "rank_peak_bytes": peak} for n, stats in d.items()} for g, d in data.solver.items()}
    spread = any(h is not None for h in held)
    if w.rank != 0:
        if spread:
            while (request := w.comm.recv(source=0, tag=SLAB_TAG)) is not None:
                gname, name, lo, hi = request
                w.comm.send(np.ascontiguousarray(data.groups[gname][name].rows(lo, hi)), dest=0, tag=SLAB_TAG)
        ok, message = w.bcast(None)
        if not ok:
            raise OutputError(message)
        return path
    error = None
    try:
        if spread:
            groups = {g: {n: _collect(w, held, data, g, n) for n in arrays} for g, arrays in data.groups.items()}
        else:
            groups = data.groups
        whole = TableData(data.problem, data.grid, groups, solver, data.attrs, data.group_attrs)
        _write_here(path, whole, config_yaml, config_source, overrides)
    except BaseException as exc:
        error = exc
    finally:
        if spread:
            for k in range(1, w.size):
                w.comm.send(None, dest=k, tag=SLAB_TAG)
    w.bcast((error is None, "" if error is None else str(error)))
    if error is not None:
        raise error
    return path


def _collect(w, held: list, data: TableData, gname: str, name: str) -> Slabs:
    """Dataset ``name`` of ``gname`` as ``Slabs`` whose rows come from the ranks holding them."""
    local = data.groups[gname][name]
    if not isinstance(local, Slabs):
        raise ValueError(f"{gname}/{name}: a table spread over ranks holds Slabs only")

    def rows(lo: int, hi: int) -> np.ndarray:
        pieces = []
        for k, (a, b) in enumerate(held):
            x, y = max(lo, a), min(hi, b)
            if x >= y:
                continue
            if k == 0:
                pieces.append(np.asarray(local.rows(x, y)))
            else:
                w.comm.send((gname, name, x, y), dest=k, tag=SLAB_TAG)
                pieces.append(w.comm.recv(source=k, tag=SLAB_TAG))
        return np.concatenate(pieces, axis=0)

    return Slabs(local.shape, rows)


def _write_here(path: str | Path, data: TableData, config_yaml: str, config_source: str,
                overrides: list[str] | None) -> Path:
    """``write`` by this process alone."""
    import h5py

    from .atomic import OutputError, clean_stale, tmp_path, write_failure

    path = Path(path)
    clean_stale(path)
    need = file_bound(data) + len(config_yaml.encode()) + len(config_source.encode())
    free = _free_bytes(path.parent)
    if free is not None and free < need:
        raise OutputError(f"{path}: cannot write (no space left on the device: the table needs up to "
                          f"{need / 2**20:.1f} MiB uncompressed, {free / 2**20:.1f} MiB free); nothing was written")
    tmp = tmp_path(path)
    try:
        with h5py.File(tmp, "w") as f:
            _fill(f, data, config_yaml, config_source, overrides)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise write_failure(path, exc) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


# HDF5's own bytes beside the datasets' (superblock, object headers, chunk indices, attributes)
FILE_OVERHEAD = 1 << 20


def file_bound(data: TableData) -> int:
    """Bytes the table ``data`` can take on disk at most, beside its stored config: its datasets
    uncompressed (float32, int8 masks), the axes and HDF5's own (FILE_OVERHEAD, 1% of the data)."""
    cells = data.grid.size
    data_bytes = sum(cells * _stored_dtype(arr).itemsize for arrays in data.groups.values() for arr in arrays.values())
    return int(1.01 * data_bytes) + 8 * sum(ax.n for ax in data.grid.axes) + FILE_OVERHEAD


def _free_bytes(folder: Path) -> int | None:
    """Bytes an unprivileged writer may still use in ``folder``'s file system, or None."""
    try:
        st = os.statvfs(folder if str(folder) else ".")
    except OSError:
        return None
    return st.f_bavail * st.f_frsize


def _fill(f, data: TableData, config_yaml: str, config_source: str, overrides: list[str] | None) -> None:
    """The table's attributes, axes and datasets into the open HDF5 file ``f``."""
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
            ds = _write_dataset(grp, name, arr, data.grid.shape, gname)
            for k, sc in enumerate(scales):
                ds.dims[k].attach_scale(sc)
            stats = data.solver.get(gname, {}).get(name)
            if stats:
                ds.attrs.update({f"solver_{k}": _attr(v) for k, v in stats.items()})


def _stored_dtype(arr) -> np.dtype:
    """The dtype a dataset is stored in: int8 for a mask (bool), float32 for everything else
    (``Slabs``: its first row tells)."""
    kind = (arr.rows(0, 1) if isinstance(arr, Slabs) else np.asarray(arr)).dtype
    return np.dtype(np.int8 if kind == bool else np.float32)


def _write_dataset(grp, name: str, arr, shape: tuple[int, ...], gname: str):
    """Dataset ``name`` of ``grp`` from a grid-shaped array or ``Slabs``: float32 (int8 for masks),
    chunked, compressed, written ``SLAB_BYTES`` of rows at a time."""
    if not isinstance(arr, Slabs):
        arr = np.asarray(arr)
    if tuple(arr.shape) != shape:
        raise ValueError(f"{gname}/{name}: shape {tuple(arr.shape)} is not the grid's {shape}")
    rows = arr.rows if isinstance(arr, Slabs) else (lambda lo, hi, a=arr: a[lo:hi])
    dtype = _stored_dtype(arr)
    chunks = chunk_shape(shape, dtype.itemsize)
    ds = grp.create_dataset(name, shape=shape, dtype=dtype, chunks=chunks, compression="gzip",
                            compression_opts=4, shuffle=True, fletcher32=True)
    row_bytes = max(1, int(np.prod(shape[1:], dtype=np.int64)) * dtype.itemsize)
    step = chunks[0] if chunks else 1  # whole chunks of rows a slab
    step = max(step, SLAB_BYTES // row_bytes // step * step)
    for lo in range(0, shape[0], step):
        hi = min(shape[0], lo + step)
        ds[lo:hi] = np.asarray(rows(lo, hi), dtype=dtype)
    return ds


def is_table(path: str | Path) -> bool:
    """True when ``path`` is an HDF5 file that dubins-nav wrote (its ``format`` attribute):
    the only existing file ``solve -o`` replaces without --force."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            return _plain(f.attrs.get("format")) == FORMAT
    except Exception:  # anything unreadable is not ours
        return False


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
        if not self.path.is_file():
            raise TableError(f"{self.path}: not a file; expected a table (.h5)")
        try:
            f = h5py.File(self.path, "r")
        except OSError:
            raise TableError(f"{self.path}: not an HDF5 file (or damaged)") from None
        try:
            with f:
                self._read(f, problem)
        except TableError:
            raise
        except Exception as exc:  # a damaged file: h5py, numpy and attribute errors of any kind
            raise TableError(f"{self.path}: damaged table ({_reason(exc)}); solve it again") from None
        self._check_consistent()
        self._cache: dict[tuple[str, str], np.ndarray] = {}

    def _read(self, f, problem: str | None) -> None:
        import h5py

        fmt = _plain(f.attrs.get("format"))
        if fmt != FORMAT:
            raise TableError(f"{self.path}: not a dubins-nav table (format attribute {fmt!r})")
        ver = int(f.attrs.get("format_version", -1))
        if ver != FORMAT_VERSION:
            raise TableError(f"{self.path}: table format version {ver}, but this dubins-nav "
                             f"({__version__}) reads version {FORMAT_VERSION}; solve it again")
        self.attrs = {k: _plain(v) for k, v in f.attrs.items()}
        for k in ("problem", "config_yaml"):
            if not isinstance(self.attrs.get(k), str):
                raise TableError(f"{self.path}: damaged table (attribute {k!r} missing or not a "
                                 "string); solve it again")
        self.problem = self.attrs["problem"]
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
        if not self.datasets:
            raise TableError(f"{self.path}: damaged table (no datasets over the grid); solve it again")
        for where, attrs in [("/", self.attrs), *self.group_attrs.items()]:
            _check_numbers(self.path, where, attrs, NUMERIC_ATTRS, finite=True)
        for g, per in self.solver.items():
            for n, stats in per.items():
                _check_numbers(self.path, f"{g}/{n} solver_", stats, NUMERIC_STATS)

    def _check_consistent(self) -> None:
        """The stored config must be a valid config of the table's problem whose grid is the
        table's grid (axes, points, spacing), and the attributes it fixes (the problem's
        ``table_contents``) must equal it: a table is checked on every load. The values of a
        dataset are checked when it is read (``array``)."""
        import yaml

        from . import config
        from .problems import PROBLEMS, problem

        if self.problem not in PROBLEMS:
            raise TableError(f"{self.path}: a {self.problem!r} table, which this dubins-nav "
                             f"({__version__}) does not know (it knows {', '.join(PROBLEMS)})")
        src = f"{self.path} (stored config)"
        try:
            data = config.without_retired(yaml.safe_load(self.attrs["config_yaml"]))
            cfg = config.build(problem(self.problem).CONFIG, data, src)
        except config.ConfigError as exc:
            raise TableError(f"{exc} (a damaged table; solve it again)") from None
        except Exception as exc:  # YAML errors, recursion: a scrambled attribute
            raise TableError(f"{src}: damaged table ({_reason(exc)}); solve it again") from None
        expected = problem(self.problem).grid(cfg)
        if not _same_grid(expected, self.grid):
            raise TableError(f"{self.path}: damaged table: its stored config gives the grid "
                             f"{_grid_text(expected)}, but its arrays have {_grid_text(self.grid)}; "
                             "solve it again")
        contents = problem(self.problem).table_contents(cfg)
        for where, attrs in [("/", self.attrs), *self.group_attrs.items()]:
            _check_attrs(self.path, where, attrs, contents.attrs.get(where, {}))
        self.contents = contents
        self.config = cfg

    def array(self, name: str, group: str = "/") -> np.ndarray:
        """Dataset ``name`` of ``group`` as a float32 array of the grid's shape."""
        import h5py

        key = (group, name)
        if key not in self._cache:
            if name not in self.datasets.get(group, []):
                raise TableError(f"{self.path}: no dataset {name!r} in group {group!r} "
                                 f"(has {', '.join(self.datasets.get(group, [])) or 'nothing'})")
            try:
                # HDF5 verifies each chunk's fletcher32 checksum as it reads it
                with h5py.File(self.path, "r") as f:
                    arr = (f if group == "/" else f[group])[name][...]
            except Exception as exc:
                raise TableError(f"{self.path}: damaged table ({_where(group, name)}: {_reason(exc)}); "
                                 "solve it again") from None
            allowed = self.contents.datasets.get(group, {}).get(name)
            _check_values(self.path, _where(group, name), arr, allowed)
            self._cache[key] = arr
        return self._cache[key]

    def rows(self, names: tuple[str, ...], group: str = "/"):
        """The datasets ``names`` of ``group`` a slab of first-axis rows at a time
        (``SLAB_BYTES`` of float32 each): yields a tuple of float32 arrays of the same rows, each
        slab checked as ``array`` checks a whole dataset. Nothing is cached: a whole 4-D table
        need not fit in memory to be checked or summarised."""
        import h5py

        for name in names:
            if name not in self.datasets.get(group, []):
                raise TableError(f"{self.path}: no dataset {name!r} in group {group!r} "
                                 f"(has {', '.join(self.datasets.get(group, [])) or 'nothing'})")
        shape = self.grid.shape
        step = max(1, SLAB_BYTES // max(1, int(np.prod(shape[1:], dtype=np.int64)) * 4))
        allowed = [self.contents.datasets.get(group, {}).get(n) for n in names]
        try:
            with h5py.File(self.path, "r") as f:
                src = [(f if group == "/" else f[group])[n] for n in names]
                for lo in range(0, shape[0], step):
                    try:  # HDF5 verifies each chunk's fletcher32 checksum as it reads it
                        part = tuple(ds[lo:lo + step] for ds in src)
                    except Exception as exc:
                        raise TableError(f"{self.path}: damaged table ({_where(group, ', '.join(names))}: "
                                         f"{_reason(exc)}); solve it again") from None
                    for n, arr, ok in zip(names, part, allowed):
                        _check_values(self.path, _where(group, n), arr, ok)
                    yield part
        except OSError as exc:
            raise TableError(f"{self.path}: damaged table ({_reason(exc)}); solve it again") from None

    def finite_range(self, name: str, group: str = "/") -> tuple[float, float] | None:
        """(min, max) over the finite cells of dataset ``name``, read a slab at a time (``rows``),
        or None where no cell is finite."""
        lo, hi = math.inf, -math.inf
        for (arr,) in self.rows((name,), group):
            fin = arr[np.isfinite(arr)]
            if fin.size:
                lo, hi = min(lo, float(fin.min())), max(hi, float(fin.max()))
        return (lo, hi) if lo <= hi else None

    def check_all(self) -> None:
        """Every dataset the problem's tables hold present (``table_contents``), then every dataset
        read and checked (``array``'s checks, ``rows``: a slab at a time), and the identities
        between them: TableError for the first missing or damaged one."""
        c = self.contents
        for g, names in c.datasets.items():
            if g in c.optional and g not in self.datasets:
                continue
            for n in names:
                if n not in self.datasets.get(g, []):
                    raise TableError(f"{self.path}: damaged table (no dataset {_where(g, n)} over the grid; a "
                                     f"{self.problem!r} table holds {', '.join(names)} in group {g!r}); "
                                     "solve it again")
        for g, names in self.datasets.items():
            tied = self._identities(g)
            for together in [(n,) for n in names if n not in tied] + ([tied] if tied else []):
                for part in self.rows(together, g):  # each slab checked as rows reads it
                    if together is tied:
                        self._check_identities(g, dict(zip(tied, part)))

    def _identities(self, group: str) -> tuple[str, ...]:
        """The datasets of ``group`` that ``_check_identities`` ties together (none, or value, time,
        hazard and the probability where the group has it)."""
        names = set(self.datasets.get(group, []))
        if not {"value", "time", "hazard"} <= names:
            return ()
        M = self.attrs.get("penalty")
        with_p = "probability" in names and isinstance(M, float) and M > 0
        return ("value", "time", "hazard") + (("probability",) if with_p else ())

    def _check_identities(self, group: str, part: dict[str, np.ndarray]) -> None:
        """On rows of ``group`` (``part``: value, time, hazard and maybe probability), the
        identities that tie its datasets together: the hazard (``Contents.hazard``: H = max(V - T,
        0), or H = V without a running cost) and the probability P = H / M (11.40), to float32
        rounding (``ROUNDING`` of the larger magnitude), on the cells where V and T are finite."""
        V, T, H = (part[n].astype(float) for n in ("value", "time", "hazard"))
        finite = np.isfinite(V) & np.isfinite(T)
        scale = np.maximum(1.0, np.maximum(np.abs(V), np.abs(T)))
        rule = self.contents.hazard
        expected = V if rule == "value" else np.maximum(V - T, 0.0)
        off = finite & (np.abs(expected - H) > ROUNDING * scale)
        if off.any():
            raise TableError(f"{self.path}: damaged table ({_where(group, 'hazard')} differs from "
                             f"{'value' if rule == 'value' else 'max(value - time, 0)'} in {int(off.sum())} "
                             "cells); solve it again")
        if "probability" in part:
            M = self.attrs["penalty"]
            P = part["probability"].astype(float)
            off = finite & (np.abs(P - H / M) > ROUNDING * scale / M)
            if off.any():
                raise TableError(f"{self.path}: damaged table ({_where(group, 'probability')} differs from "
                                 f"hazard / penalty in {int(off.sum())} cells); solve it again")


# results code reads as numbers (plots, reports): a string there is damage, and so is a negative
# one (every one is a time, a fraction or a count); the attributes a config fixes are checked
# against it (``_check_attrs``)
NUMERIC_ATTRS = {"min_nonzero_time", "min_nonzero_time_to_tail", "avoid_fraction", "avoid_fraction_free",
                 "avoidance_passes", "avoidance_final"}
NUMERIC_STATS = {"sweeps", "residual", "seconds", "tolerance", "converged", "error_estimate", "ranks"}


def _check_numbers(path: Path, where: str, attrs: dict, names: set[str], finite: bool = False) -> None:
    """The attributes ``names`` of ``attrs`` are numbers >= 0 (not NaN; ``finite``: not inf either:
    an error estimate may be inf, a time or a count may not)."""
    for k in names & set(attrs):
        v = attrs[k]
        if (isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or v < 0
                or (finite and not np.isfinite(v))):
            raise TableError(f"{path}: damaged table (attribute {where.rstrip('/') + ' ' if where != '/' else ''}"
                             f"{k} = {str(v)[:40]!r}, expected a {'finite ' if finite else ''}number >= 0); "
                             "solve it again")


def _check_attrs(path: Path, where: str, attrs: dict, fixed: dict[str, tuple[str, object]]) -> None:
    """The attributes of group ``where`` that its config fixes (``fixed``: name -> (config key,
    value)) must be of the value's kind and equal it (float tolerance). A missing one is set to the
    config's value: readers index them, and the config is what they copy."""
    for name, (key, want) in fixed.items():
        if name not in attrs:
            attrs[name] = want
            continue
        got, kind = attrs[name], _kind(want)
        owner = f"{where} " if where != "/" else ""
        if _kind(got) != kind:
            raise TableError(f"{path}: damaged table (attribute {owner}{name} = {_show(got)}, expected {kind}: "
                             f"its stored config has {key} = {_show(want)}); solve it again")
        same = got == want if kind == "a string" else (np.shape(got) == np.shape(want) and bool(
            np.allclose(got, want, rtol=1e-9, atol=1e-12)))
        if not same:
            raise TableError(f"{path}: damaged table: attribute {owner}{name} = {_show(got)}, but its stored "
                             f"config has {key} = {_show(want)}; solve it again")


def _kind(v) -> str:
    """What an attribute value is, in the words of the messages: a string, a number (finite, not a
    boolean) or an array of numbers; anything else is damage."""
    if isinstance(v, str):
        return "a string"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return "a number" if np.isfinite(v) else "not finite"
    if isinstance(v, np.ndarray) and v.ndim == 1 and v.dtype.kind in "fiu" and np.all(np.isfinite(v)):
        return "an array of numbers"
    return type(v).__name__


def _show(v) -> str:
    """An attribute value in a message: numbers by %g, arrays as [a, b, ...], at most 40 characters."""
    if isinstance(v, np.ndarray) and v.ndim == 1 and v.dtype.kind in "fiu":
        text = "[" + ", ".join(f"{x:g}" for x in v[:12]) + (", ...]" if v.size > 12 else "]")
    elif isinstance(v, float):
        text = f"{v:g}"
    else:
        text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


# the slack of a bound, relative to the largest finite bound (at least 1): about 16 float32 units
# of rounding, so a float32 copy of an exact bound, or V - T rounded separately, is within it
ROUNDING = 1e-6
BLOCK = 1 << 20  # cells per block of the control-set look-up (its temporaries stay small)


def _check_values(path: Path, where: str, arr: np.ndarray, allowed: Values | None) -> None:
    """The cells of dataset ``where``: numbers, no NaN (no solver writes NaN: an unreached cell is
    inf) and within ``allowed`` when the problem declares it. One min/max pass (NaN carries through
    both), then for a control set or mask one blockwise look-up of the nearest allowed value."""
    if arr.dtype.kind not in "fiub":
        raise TableError(f"{path}: damaged table ({where} has dtype {arr.dtype}, expected numbers)")
    lo, hi = arr.min(), arr.max()
    if np.isnan(lo) or np.isnan(hi):
        raise TableError(f"{path}: damaged table ({where} has {int(np.isnan(arr).sum())} NaN cells); "
                         "solve it again")
    if allowed is None:
        return
    slack = ROUNDING * max([1.0] + [abs(b) for b in (allowed.lo, allowed.hi) if np.isfinite(b)])
    if allowed.among is not None:
        n, example = _not_among(arr, allowed.among, slack)
        if n:
            raise TableError(f"{path}: damaged table ({where} has {n} cells not among {allowed.source} "
                             f"{_show(np.array(allowed.among))}, e.g. {example:g}); solve it again")
    elif lo < allowed.lo - slack or hi > allowed.hi + slack:
        outside = (arr < allowed.lo - slack) | (arr > allowed.hi + slack)
        example = lo if lo < allowed.lo - slack else hi
        source = f" ({allowed.source})" if allowed.source else ""
        raise TableError(f"{path}: damaged table ({where} has {int(outside.sum())} cells outside "
                         f"[{allowed.lo:g}, {allowed.hi:g}]{source}, e.g. {float(example):g}); solve it again")


def _not_among(arr: np.ndarray, values: tuple[float, ...], slack: float) -> tuple[int, float]:
    """(count, the first) of the cells of ``arr`` farther than ``slack`` from each of ``values``,
    ``BLOCK`` cells at a time: first compared with the values in ``arr``'s dtype (``write``'s float32
    copies: the cells of a table as solved), then only the cells equal to none of them measured
    against the nearest value (one pass per value: a control set has a handful)."""
    a = np.sort(np.asarray(values, dtype=float))
    stored = a.astype(arr.dtype) if arr.dtype.kind == "f" else a
    flat = arr.reshape(-1)
    count, first = 0, 0.0
    for start in range(0, flat.size, BLOCK):
        x = flat[start:start + BLOCK]
        other = x != stored[0]
        for v in stored[1:]:
            other &= x != v
        if not other.any():
            continue
        y = x[other].astype(float)
        i = np.searchsorted(a, y).clip(0, a.size - 1)
        far = y[np.minimum(np.abs(y - a[i]), np.abs(y - a[(i - 1).clip(0)])) > slack]
        if far.size and not count:
            first = float(far[0])
        count += far.size
    return count, first


def _where(group: str, name: str) -> str:
    """A dataset in messages: /value at the root, blue/value in a group."""
    return f"/{name}" if group == "/" else f"{group}/{name}"


def _reason(exc: BaseException) -> str:
    text = str(exc).splitlines()[0][:160] if str(exc) else ""
    return f"{exc.__class__.__name__}: {text}" if text else exc.__class__.__name__


def _same_grid(a: Grid, b: Grid) -> bool:
    if a.shape != b.shape or a.names != b.names:
        return False
    return all(x.periodic == y.periodic and np.isclose(x.lo, y.lo, rtol=1e-9, atol=1e-12)
               and np.isclose(x.step, y.step, rtol=1e-6, atol=1e-12) for x, y in zip(a.axes, b.axes))


def _grid_text(g: Grid) -> str:
    return " x ".join(f"{ax.name} {ax.n}" for ax in g.axes)


def _root_scales(f):
    scales = [v for k, v in f.items() if getattr(v, "ndim", None) == 1 and v.attrs.get("CLASS") == b"DIMENSION_SCALE"]
    order = None
    for grp in [f] + [v for v in f.values() if hasattr(v, "keys")]:
        for v in grp.values():
            if getattr(v, "ndim", 0) > 1 and "DIMENSION_LIST" in v.attrs:
                order = _scale_names(v)
                break
        if order:
            break
    if order is None:
        return scales
    by_name = {s.name.strip("/"): s for s in scales}
    return [by_name[n] for n in order]


def _scale_names(ds) -> list[str]:
    """The names of the scales attached to each dimension of ``ds``, read from its DIMENSION_LIST
    attribute as plain data: h5py's ``dims`` hands that attribute to the HDF5 library unchecked,
    and a damaged one (its type changed) crashed the process rather than raising."""
    import h5py

    damaged = TableError(f"{ds.file.filename}: damaged table (the dimension list of {ds.name}); solve it again")
    lists = ds.attrs["DIMENSION_LIST"]
    if not isinstance(lists, np.ndarray) or lists.shape != (ds.ndim,):
        raise damaged
    names = []
    for refs in lists:
        if not isinstance(refs, np.ndarray) or refs.size < 1 or not isinstance(refs.flat[0], h5py.Reference):
            raise damaged
        names.append(ds.file[refs.flat[0]].name.strip("/"))
    return names


def _plain(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v
