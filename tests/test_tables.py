"""The HDF5 table format: round trip, atomic write, validation on open, xarray compatibility."""

import h5py
import numpy as np
import pytest

from conftest import ROOT
from dubins_nav import tables
from dubins_nav.atomic import OutputError
from dubins_nav.grid import Axis, Grid
from dubins_nav.tables import Table, TableData, TableError

# the stored config must give the table's grid (checked on every load): 7 x 8 x 8
CONFIG_SETS = ["grid.r.points=7", "grid.phi.points=8", "grid.phi.step=null", "grid.alpha.points=8",
               "grid.alpha.step=null", "model.tail.r_max=0.3"]


def _yaml(tag: str = "") -> str:
    from dubins_nav import config

    return config.load(ROOT / "configs/demo/inspection.yaml", CONFIG_SETS)[1] + (f"# {tag}\n" if tag else "")


def _data():
    g = Grid((Axis.span("r", 0.05, 2.04, 7), Axis.angle("phi", 8), Axis.angle("alpha", 8)))
    rng = np.random.default_rng(0)
    arrays = {"value": rng.random(g.shape), "time": rng.random(g.shape), "target": rng.random(g.shape) > 0.5}
    stats = {"sweeps": 12, "residual": 1e-7, "seconds": 0.5, "tolerance": 1e-6, "converged": True,
             "error_estimate": 2e-6, "method": "gauss-seidel"}
    return TableData("inspection", g, {"/": arrays}, solver={"/": {"value": stats}},
                     attrs={"min_nonzero_time": 0.37})


def test_round_trip_keeps_axes_arrays_and_solver_stats(tmp_path):
    data = _data()
    path = tables.write(tmp_path / "t.h5", data, _yaml(), overrides=["a=1"])
    t = Table(path, problem="inspection")
    assert t.grid == data.grid
    for name, arr in data.groups["/"].items():
        got = t.array(name)
        assert got.dtype in (np.float32, np.int8) and got.shape == data.grid.shape
        assert np.max(np.abs(got - arr.astype(np.float32))) == 0.0
    assert t.solver["/"]["value"]["sweeps"] == 12 and t.solver["/"]["value"]["converged"] == 1
    assert t.attrs["config_yaml"] == _yaml() and t.attrs["overrides"] == "a=1"
    assert abs(t.attrs["min_nonzero_time"] - 0.37) < 1e-12
    with h5py.File(path) as f:  # plain h5py sees dimension scales with their attributes
        assert f["value"].dims[1][0].name == "/phi" and f["phi"].attrs["periodic"] == 1


@pytest.mark.parametrize("damage", [7, "r phi alpha", np.zeros(3), np.array([1, 2], dtype=np.int8)])
def test_a_damaged_dimension_list_is_one_table_error(tmp_path, damage):
    """The axis order comes from a dataset's DIMENSION_LIST; replaced by other data it is refused
    as a damaged table naming the file (read as plain data, never handed to the HDF5 library)."""
    path = tables.write(tmp_path / "t.h5", _data(), _yaml())
    with h5py.File(path, "a") as f:
        for name in ("target", "time", "value"):
            del f[name].attrs["DIMENSION_LIST"]
            f[name].attrs["DIMENSION_LIST"] = damage
    with pytest.raises(TableError, match=f"{path}: damaged table"):
        Table(path)


def test_crash_during_write_leaves_no_file(tmp_path, monkeypatch):
    data = _data()
    original = h5py.Group.create_dataset
    calls = {"n": 0}

    def failing(self, name, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 5:
            raise OSError("disk full (simulated)")
        return original(self, name, *args, **kwargs)

    monkeypatch.setattr(h5py.Group, "create_dataset", failing)
    with pytest.raises(OutputError, match="t.h5: cannot write"):
        tables.write(tmp_path / "t.h5", data, _yaml())
    assert list(tmp_path.iterdir()) == []


def test_failed_rewrite_keeps_the_previous_table(tmp_path, monkeypatch):
    path = tables.write(tmp_path / "t.h5", _data(), _yaml("first"))
    monkeypatch.setattr(h5py.Group, "create_dataset", lambda *a, **k: (_ for _ in ()).throw(OSError("boom")))
    with pytest.raises(OutputError):
        tables.write(path, _data(), _yaml("second"))
    monkeypatch.undo()
    assert Table(path).attrs["config_yaml"] == _yaml("first")
    assert [p.name for p in tmp_path.iterdir()] == ["t.h5"]


def test_wrong_format_version_is_refused_with_a_clear_message(tmp_path):
    path = tables.write(tmp_path / "t.h5", _data(), _yaml())
    with h5py.File(path, "a") as f:
        f.attrs["format_version"] = 99
    with pytest.raises(TableError, match="format version 99.*reads version 1"):
        Table(path)


def test_other_files_are_refused(tmp_path):
    (tmp_path / "a.h5").write_text("not hdf5")
    with pytest.raises(TableError, match="not an HDF5 file"):
        Table(tmp_path / "a.h5")
    with h5py.File(tmp_path / "b.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(TableError, match="not a dubins-nav table"):
        Table(tmp_path / "b.h5")
    with pytest.raises(TableError, match="no such table"):
        Table(tmp_path / "missing.h5")
    path = tables.write(tmp_path / "t.h5", _data(), _yaml())
    with pytest.raises(TableError, match="expected 'tailchase'"):
        Table(path, problem="tailchase")


def test_a_table_whose_stored_config_disagrees_with_its_arrays_is_refused(tmp_path):
    path = tables.write(tmp_path / "t.h5", _data(), _yaml().replace("points: 7", "points: 9"))
    with pytest.raises(TableError, match="stored config gives the grid r 9 x phi 8 x alpha 8, but its arrays have r 7"):
        Table(path)


def test_xarray_opens_the_table_with_coordinates(tmp_path):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    path = tables.write(tmp_path / "t.h5", _data(), _yaml())
    ds = xr.open_dataset(path, engine="h5netcdf")
    assert ds["value"].dims == ("r", "phi", "alpha")
    assert np.allclose(ds["r"].values, _data().grid.axes[0].coords())
    assert abs(float(ds["value"].sel(r=0.05, method="nearest").isel(phi=0, alpha=0))
               - float(_data().groups["/"]["value"][0, 0, 0])) < 1e-6
    ds.close()


def test_slabs_write_the_same_table_as_whole_arrays(tmp_path, monkeypatch):
    """A dataset given as tables.Slabs (made a few rows at a time, as the 4-D tables are written
    from their mirror half) is stored with the same values as the whole array, here with one row
    a slab; np.asarray of Slabs is the whole array."""
    data = _data()
    arrays = data.groups["/"]
    made = []

    def rows_of(arr):
        def rows(lo, hi):
            made.append(hi - lo)
            return arr[lo:hi]
        return rows

    slabs = {name: tables.Slabs(arr.shape, rows_of(arr)) for name, arr in arrays.items()}
    monkeypatch.setattr(tables, "SLAB_BYTES", 1)
    whole = tables.write(tmp_path / "whole.h5", data, _yaml())
    sliced = tables.write(tmp_path / "slabs.h5", TableData("inspection", data.grid, {"/": slabs},
                                                           solver=data.solver, attrs=data.attrs), _yaml())
    assert max(made) == 1 and len(made) > 3 * data.grid.shape[0]
    a, b = Table(whole, problem="inspection"), Table(sliced, problem="inspection")
    for name, arr in arrays.items():
        assert np.array_equal(a.array(name), b.array(name))
        assert np.array_equal(np.asarray(slabs[name]), arr)


def test_a_disk_without_room_for_the_table_uncompressed_is_refused_before_writing(tmp_path, monkeypatch):
    """HDF5 cannot survive running out of space mid-write, so the table is refused first when
    the disk lacks its uncompressed size (tables.file_bound), naming the file; nothing is left."""
    data = _data()
    need = tables.file_bound(data)
    assert need >= data.grid.size * (4 + 4 + 1)
    monkeypatch.setattr(tables, "_free_bytes", lambda folder: need - 1)
    with pytest.raises(OutputError, match=r"t\.h5: cannot write \(no space left on the device"):
        tables.write(tmp_path / "t.h5", data, _yaml())
    assert list(tmp_path.iterdir()) == []
