"""Hostile input, every subcommand: each case exits 2 with exactly one stderr line ``error: ...``
naming the file and the key, no traceback, and not one file created or changed (the folders
involved are snapshotted before and after). The commands run in this process (``cli.main.run``)
on tiny tables made once per session."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import ROOT, run_cli

DEMO = ROOT / "configs/demo"
CFG = {"inspection": DEMO / "inspection.yaml", "tailchase": DEMO / "tailchase.yaml",
       "waypoint": DEMO / "waypoint.yaml", "obstacle": DEMO / "obstacle.yaml"}
SIM = {"duel": ROOT / "configs/ch4_duel_mc.yaml", "intercept": ROOT / "configs/ch7_intercept_mc.yaml",
       "inspection": ROOT / "configs/ch9_team_2v3.yaml", "obstacles": ROOT / "configs/ch5_fig5.5.yaml"}
SIM_TABLES = {"duel": ["table={tailchase}"], "intercept": ["table={tailchase}"],
              "inspection": ["table={inspection}"],
              "obstacles": ["waypoint_table={waypoint}", "obstacle_table={obstacle}"]}


def _sets(*pairs: str) -> list[str]:
    out = []
    for p in pairs:
        out += ["--set", p]
    return out


# ---------------------------------------------------------------- files the cases need

def _write(name: str, text: str | bytes):
    def make(tmp: Path, T: dict) -> None:
        p = tmp / name
        p.parent.mkdir(parents=True, exist_ok=True)
        (p.write_bytes if isinstance(text, bytes) else p.write_text)(text)
    return make


def _damaged(problem: str, change, name: str = "d.h5"):
    """A copy of a tiny table changed by ``change(h5py.File)``."""
    def make(tmp: Path, T: dict) -> None:
        shutil.copy(T[problem], tmp / name)
        with h5py.File(tmp / name, "a") as f:
            change(f)
    return make


def _bytes(problem: str, edit, name: str = "d.h5"):
    """A copy of a tiny table with its bytes changed by ``edit(bytearray) -> bytes``."""
    def make(tmp: Path, T: dict) -> None:
        (tmp / name).write_bytes(edit(bytearray(Path(T[problem]).read_bytes())))
    return make


def _scramble(dataset: str):
    """Random bytes over the middle of ``dataset``'s first chunk (its compressed data)."""
    def make(tmp: Path, T: dict) -> None:
        with h5py.File(T["inspection"]) as f:
            info = f[dataset].id.get_chunk_info(0)
        b = bytearray(Path(T["inspection"]).read_bytes())
        at, n = info.byte_offset + info.size // 4, info.size // 2
        b[at: at + n] = np.random.default_rng(1).integers(0, 256, n, dtype=np.uint8).tobytes()
        (tmp / "d.h5").write_bytes(bytes(b))
    return make


def _nan(f):
    for name in ("value", "time"):
        v = f[name][...]
        v[0, 0, 0] = np.nan
        f[name][...] = v


def _clear(f):
    for k in [k for k, v in f.items() if isinstance(v, h5py.Dataset) and v.ndim == 3]:
        del f[k]


def _config_points(f):
    f.attrs["config_yaml"] = f.attrs["config_yaml"].replace("points: 12", "points: 13")


def _config_penalty(f):
    f.attrs["config_yaml"] = f.attrs["config_yaml"].replace("penalty: 10000.0", "penalty: -1.0")


def _study(tmp: Path, T: dict) -> None:
    """A study folder (run.json + summary.csv) and a figure-free summary.csv in it."""
    (tmp / "study").mkdir()
    (tmp / "study/run.json").write_text('{"scenario": "obstacles", "runs": 3}\n')
    (tmp / "study/summary.csv").write_text("run,outcome\n0,reached\n")


def _foreign_folder(tmp: Path, T: dict) -> None:
    (tmp / "mine").mkdir()
    (tmp / "mine/thesis.tex").write_text("\\chapter{one}\n")


def _run_folder_with_table(tmp: Path, T: dict) -> None:
    (tmp / "old").mkdir()
    (tmp / "old/run.json").write_text('{"scenario": "duel"}\n')
    shutil.copy(T["tailchase"], tmp / "old/tc.h5")


def _all(*makers):
    def make(tmp, T):
        for m in makers:
            m(tmp, T)
    return make


NESTED_YAML = "problem: inspection\nmodel: " + "[" * 1500 + "]" * 1500 + "\n"
LONG_EXPR = "1+" * 150 + "1"
DEEP_EXPR = "(" * 120 + "1" + ")" * 120

# (id, argv, words the error line must hold (the file and the key), setup)
CASES: list[tuple] = []


def case(id_, argv, needles, setup=None):
    CASES.append((id_, argv, needles, setup))


# ---------------------------------------------------------------- solve: config values
SOLVE_VALUES = {
    "inspection": [
        ("model.v_blue=-0.1", "model.v_blue"), ("model.v_red=0.2", "model.v_red"),
        ("model.sigma_red=-1", "model.sigma_red"), ("model.controls=[]", "model.controls"),
        ("model.controls=[0.5,0.5]", "model.controls"), ("model.controls=[a]", "model.controls[0]"),
        ("model.tail.r_max=5", "model.tail.r_max"), ("model.penalty=1e300", "model.penalty"),
        ("model.penalty=0", "model.penalty"), ("model.penalty=-inf", "model.penalty"),
        ("model.penalty_set=other", "model.penalty_set"), ("model.generator=xx", "model.generator"),
        ("grid.r.points=2", "grid.r.points"), ("grid.r.points=10**20", "grid.r.points"),
        ("grid.r.points=100000000000000000000", "grid.r.points"), ("grid.r.points=1.5", "grid.r.points"),
        ("grid.r.lo=-1", "grid.r.lo"), ("grid.r.lo=1e-300", "grid.r.lo"), ("grid.r.hi=0.01", "grid.r.hi"),
        ("grid.phi.step=7*deg", "grid.phi.step"), ("grid.phi.step=null", "grid.phi"),
        ("grid.phi.points=3", "grid.phi.points"), ("solver.tol=0", "solver.tol"),
        ("solver.tol=nan", "solver.tol"), ("solver.tol=.inf", "solver.tol"),
        ("solver.max_sweeps=0", "solver.max_sweeps"), ("solver.init=maybe", "solver.init"),
        ("solver.coarse_levels=9", "solver.coarse_levels"), ("solver.order=random", "solver.order"),
        ("solver.extrapolate=maybe", "solver.extrapolate"), ("model.v_blu=0.1", "model.v_blu"),
        ("problem=tailchase", "problem"), ("model.sigma_red=__import__('os')", "model.sigma_red"),
        ("model.sigma_red=9**9**9", "model.sigma_red"), (f"model.sigma_red={LONG_EXPR}", "model.sigma_red"),
        (f"model.sigma_red={DEEP_EXPR}", "model.sigma_red"), ("model.sigma_red=true", "model.sigma_red"),
        ("model.sigma_red=1/0", "model.sigma_red"), ("model.tail=[1,2]", "model.tail"), ("grid=5", "grid"),
        ("model.v_blue.x=1", "--set: model.v_blue"), ("grid.r.points=1000000", "grid 1000000x36x36"),
    ],
    "tailchase": [
        ("model.v_red=0", "model.v_red"), ("model.tail.r_max=0.01", "model.tail.r_max"),
        ("grid.alpha.step=5*deg", "grid.alpha"), ("model.avoidance=twice", "model.avoidance"),
        ("model.max_iterations=0", "model.max_iterations"), ("model.reach_probability=1.5", "model.reach_probability"),
        ("model.controls_red=[9,9]", "model.controls_red"), ("model.penalty=1e13", "model.penalty"),
        ("grid.r.points=100000000", "grid 100000000x36x36"), ("model.sigma_blue=sqrt(-1)", "model.sigma_blue"),
    ],
    "waypoint": [
        ("model.model=gusty", "model.model"), ("model.sample_time=1", "model.sample_time"),
        ("model.controls=[1.0]", "model.controls"), ("model.u_max=0", "model.u_max"),
        ("grid.r.points=1000000000", "grid 1000000000x36"), ("model.max_time=-1", "model.max_time"),
        ("model.sigma_w=-0.1", "model.sigma_w"),
    ],
    "obstacle": [
        ("model.d=0.01", "model.d"), ("model.d=5", "model.d"), ("model.sigma_o=0", "model.sigma_o"),
        ("model.safe_half_angle=4", "model.safe_half_angle"), ("model.penalty=-1", "model.penalty"),
        ("grid.r.points=1000000000", "grid 1000000000x36"),
    ],
}
for problem, values in SOLVE_VALUES.items():
    for setting, key in values:
        needles = ([CFG[problem].name, key, "GiB", "grid.<axis>.points"] if key.startswith("grid ") else [key] if key.startswith("--set")
                   else [CFG[problem].name, key])
        case(f"solve-{problem}-{setting[:40]}", ["solve", problem, CFG[problem], "-o", "{tmp}/out.h5",
                                                *_sets(setting)], needles)

# ---------------------------------------------------------------- solve: files and options
I = ["solve", "inspection"]
case("config-missing", [*I, "{tmp}/nope.yaml"], ["nope.yaml", "no such file"])
case("config-not-yaml", [*I, "{tmp}/bad.yaml"], ["bad.yaml", "not valid YAML"], _write("bad.yaml", "model: [unclosed\n"))
case("config-a-list", [*I, "{tmp}/bad.yaml"], ["bad.yaml", "mapping"], _write("bad.yaml", "- 1\n- 2\n"))
case("config-empty", [*I, "{tmp}/bad.yaml"], ["bad.yaml", "mapping"], _write("bad.yaml", ""))
case("config-nested-deep", [*I, "{tmp}/bad.yaml"], ["bad.yaml", "nested"], _write("bad.yaml", NESTED_YAML))
case("config-binary", [*I, "{tmp}/bad.yaml"], ["bad.yaml", "cannot read"], _write("bad.yaml", b"\xff\xfe\x00bin"))
case("config-a-folder", [*I, "{tmp}/sub"], ["sub", "cannot read"], lambda tmp, T: (tmp / "sub").mkdir())
case("config-too-large", [*I, "{tmp}/big.yaml"], ["big.yaml", "bytes"], _write("big.yaml", "# x\n" * 300_000))
case("config-endless-device", [*I, "/dev/zero"], ["/dev/zero", "bytes"])
case("config-tab", [*I, "{tmp}/bad.yaml"], ["bad.yaml", "line 2"], _write("bad.yaml", "problem: inspection\n\tmodel: 1\n"))
case("config-problem-list", [*I, "{tmp}/bad.yaml"], ["bad.yaml", "problem"], _write("bad.yaml", "problem: [1]\n"))
case("config-number-key", [*I, "{tmp}/bad.yaml"], ["bad.yaml", "1", "unknown key"],
     _write("bad.yaml", "problem: inspection\n1: 2\n"))
case("config-wrong-problem", [*I, "{tmp}/bad.yaml"], ["bad.yaml", "problem", "tailchase"],
     _write("bad.yaml", "problem: tailchase\n"))
case("set-without-equals", [*I, CFG["inspection"], "--set", "grid.r.points"], ["--set", "grid.r.points"])
case("set-empty-key", [*I, CFG["inspection"], "--set", ".a=1"], ["--set", ".a"])
case("set-nested-value", [*I, CFG["inspection"], "--set", "model.controls=" + "[" * 1500 + "]" * 1500],
     ["--set", "model.controls"])
case("out-is-config", [*I, CFG["inspection"], "-o", CFG["inspection"]], ["inspection.yaml", "input"])
case("out-unrelated-file", [*I, CFG["inspection"], "-o", "{tmp}/notes.txt"], ["notes.txt", "--force"],
     _write("notes.txt", "my notes\n"))
case("out-foreign-h5", [*I, CFG["inspection"], "-o", "{tmp}/other.h5"], ["other.h5", "--force"],
     _write("other.h5", b"\x89HDF\r\n\x1a\nnot really"))
case("out-is-directory", [*I, CFG["inspection"], "-o", "{tmp}"], ["is a directory"])
case("out-under-a-file", [*I, CFG["inspection"], "-o", "{tmp}/afile/t.h5"], ["afile", "cannot write"],
     _write("afile", "x"))
case("threads-abc", [*I, CFG["inspection"], "--threads", "abc"], ["--threads"])
case("threads-zero", [*I, CFG["inspection"], "-o", "{tmp}/out.h5", "--threads", "0"], ["--threads 0"])
case("threads-huge", [*I, CFG["inspection"], "-o", "{tmp}/out.h5", "--threads", "99999"], ["--threads 99999"])
case("numba-threads-zero", ["env:NUMBA_NUM_THREADS=0", *I, CFG["inspection"]], ["NUMBA_NUM_THREADS"])
case("numba-threads-abc", ["env:NUMBA_NUM_THREADS=abc", *I, CFG["inspection"]], ["NUMBA_NUM_THREADS"])
case("unknown-option", [*I, CFG["inspection"], "--bogus"], ["--bogus"])
case("missing-config", [*I], ["config"])
case("unknown-command", ["solve", "navigator", CFG["inspection"]], ["navigator"])
case("unknown-group", ["tabels"], ["tabels"])

# ---------------------------------------------------------------- simulate
for name, path in SIM.items():
    S = ["simulate", name, path, "-o", "{tmp}/out", "-q", *_sets(*SIM_TABLES[name])]
    case(f"sim-{name}-runs-0", [*S, "--runs", "0"], ["--runs"])
    case(f"sim-{name}-runs-huge", [*S, "--runs", "10000000"], ["--runs"])
    case(f"sim-{name}-seed-negative", [*S, "--seed", "-1"], ["--seed"])
    case(f"sim-{name}-workers-many", [*S, "--runs", "3", "--workers", "1000"], ["--workers 1000"])
    case(f"sim-{name}-replay-huge", [*S, "--replay", "1000000000"], ["--replay"])
    case(f"sim-{name}-unknown-key", [*S, *_sets("colour=red")], [path.name, "colour"])
    case(f"sim-{name}-sample-time", [*S, *_sets("timing.sample_time=0")], [path.name, "timing.sample_time"])
    case(f"sim-{name}-out-is-config", ["simulate", name, path, "-o", path, *_sets(*SIM_TABLES[name])],
         [path.name, "not a folder"])
    case(f"sim-{name}-foreign-folder", ["simulate", name, path, "-o", "{tmp}/mine", *_sets(*SIM_TABLES[name])],
         ["mine", "--force"], _foreign_folder)
D = ["simulate", "duel", SIM["duel"], "-o", "{tmp}/out", "-q"]
case("sim-duel-seed-abc", [*D, "--seed", "abc", *_sets("table={tailchase}")], ["--seed"])
case("sim-duel-workers-0", [*D, "--workers", "0", *_sets("table={tailchase}")], ["--workers"])
case("sim-duel-replay-negative", [*D, "--replay", "-1", *_sets("table={tailchase}")], ["--replay"])
case("sim-duel-table-missing", [*D, *_sets("table={tmp}/nope.h5")], [SIM["duel"].name, "nope.h5", "no such table"])
case("sim-duel-table-inspection", [*D, *_sets("table={inspection}")], [SIM["duel"].name, "inspection.h5", "tailchase"])
case("sim-duel-table-garbage", [*D, *_sets("table={tmp}/d.h5")], [SIM["duel"].name, "d.h5", "not an HDF5"],
     _write("d.h5", b"garbage" * 100))
case("sim-duel-table-nan", [*D, *_sets("table={tmp}/d.h5")], [SIM["duel"].name, "d.h5", "NaN"],
     _damaged("tailchase", lambda f: f["blue/value"].__setitem__((0, 0, 0), np.nan)))
case("sim-duel-table-config-disagrees", [*D, *_sets("table={tmp}/d.h5")], [SIM["duel"].name, "d.h5", "stored config"],
     _damaged("tailchase", _config_points))
case("sim-duel-out-holds-table", ["simulate", "duel", SIM["duel"], "-o", "{tmp}/old", *_sets("table={tmp}/old/tc.h5")],
     ["old", "input"], _run_folder_with_table)
case("sim-duel-out-is-file", [*D[:3], "-o", "{tmp}/afile", *_sets("table={tailchase}")], ["afile", "not a folder"],
     _write("afile", "x"))
case("sim-duel-scenario-mismatch", ["simulate", "duel", SIM["intercept"], "-o", "{tmp}/out", *_sets("table={tailchase}")],
     [SIM["intercept"].name, "scenario", "intercept"])
case("sim-duel-noise-negative", [*D, *_sets("table={tailchase}", "red_heading_noise=-1")],
     [SIM["duel"].name, "red_heading_noise"])
case("sim-intercept-table-waypoint", ["simulate", "intercept", SIM["intercept"], "-o", "{tmp}/out", *_sets("table={waypoint}")],
     [SIM["intercept"].name, "waypoint.h5", "waypoint"])
case("sim-intercept-group-missing", ["simulate", "intercept", SIM["intercept"], "-o", "{tmp}/out",
                                     *_sets("table={tailchase}", "group=green")], ["tailchase.h5", "green"])
case("sim-intercept-starts-impossible", ["simulate", "intercept", SIM["intercept"], "-o", "{tmp}/out",
                                         *_sets("table={tailchase}", "random_start.count=100000")],
     [SIM["intercept"].name, "random_start"])
case("sim-intercept-start-range", ["simulate", "intercept", SIM["intercept"], "-o", "{tmp}/out",
                                   *_sets("table={tailchase}", "random_start.r=[2,1]")],
     [SIM["intercept"].name, "random_start.r"])
case("sim-inspection-table-tailchase", ["simulate", "inspection", SIM["inspection"], "-o", "{tmp}/out",
                                        *_sets("table={tailchase}")], [SIM["inspection"].name, "tailchase.h5", "inspection"])
case("sim-inspection-modes-twice", ["simulate", "inspection", SIM["inspection"], "-o", "{tmp}/out",
                                    *_sets("table={inspection}", "modes=[dynamic,dynamic]")], [SIM["inspection"].name, "modes"])
case("sim-obstacles-waypoint-is-inspection", ["simulate", "obstacles", SIM["obstacles"], "-o", "{tmp}/out",
                                              *_sets("waypoint_table={inspection}", "obstacle_table={obstacle}")],
     [SIM["obstacles"].name, "waypoint_table", "inspection.h5"])
case("sim-obstacles-obstacle-missing", ["simulate", "obstacles", SIM["obstacles"], "-o", "{tmp}/out",
                                        *_sets("waypoint_table={waypoint}", "obstacle_table={tmp}/none.h5")],
     [SIM["obstacles"].name, "obstacle_table", "none.h5"])

case("sim-duel-steps-unbounded", [*D, *_sets("table={tailchase}", "timing.max_time=1e11")], [SIM["duel"].name, "timing.max_time"])
case("sim-obstacles-count-huge", ["simulate", "obstacles", ROOT / "configs/ch8_study.yaml", "-o", "{tmp}/out",
                                  *_sets("waypoint_table={waypoint}", "obstacle_table={obstacle}", "random.count=1000000000")],
     ["ch8_study.yaml", "random.count"])
case("sim-duel-table-is-folder", [*D, *_sets("table={tmp}")], [SIM["duel"].name, "not a file"])

# ---------------------------------------------------------------- tables info
TI = ["tables", "info", "{tmp}/d.h5"]
case("info-missing", ["tables", "info", "{tmp}/none.h5"], ["none.h5", "no such table"])
case("info-not-hdf5", TI, ["d.h5", "not an HDF5"], _write("d.h5", "text, not a table\n"))
case("info-a-folder", ["tables", "info", "{tmp}"], ["not a file"])
case("info-foreign-hdf5", TI, ["d.h5", "format"], lambda tmp, T: h5py.File(tmp / "d.h5", "w").close())
case("info-format-version", TI, ["d.h5", "version 99"], _damaged("inspection", lambda f: f.attrs.__setitem__("format_version", 99)))
case("info-format-version-text", TI, ["d.h5", "damaged"], _damaged("inspection", lambda f: f.attrs.__setitem__("format_version", "one")))
case("info-scrambled", TI, ["d.h5", "value"], _scramble("value"))
case("info-scrambled-header", TI, ["d.h5"], _bytes("inspection", lambda b: bytes(b[:100]) + bytes(256) + bytes(b[356:])))
case("info-truncated", TI, ["d.h5"], _bytes("inspection", lambda b: bytes(b[: len(b) // 2])))
case("info-problem-missing", TI, ["d.h5", "problem"], _damaged("inspection", lambda f: f.attrs.__delitem__("problem")))
case("info-problem-number", TI, ["d.h5", "problem"], _damaged("inspection", lambda f: f.attrs.__setitem__("problem", 7)))
case("info-problem-unknown", TI, ["d.h5", "navigation2"], _damaged("inspection", lambda f: f.attrs.__setitem__("problem", "navigation2")))
case("info-config-missing", TI, ["d.h5", "config_yaml"], _damaged("inspection", lambda f: f.attrs.__delitem__("config_yaml")))
case("info-config-not-yaml", TI, ["d.h5", "stored config"], _damaged("inspection", lambda f: f.attrs.__setitem__("config_yaml", "a: [b")))
case("info-config-disagrees", TI, ["d.h5", "stored config", "r 13"], _damaged("inspection", _config_points))
case("info-config-invalid", TI, ["d.h5", "model.penalty"], _damaged("inspection", _config_penalty))
case("info-axis-attrs", TI, ["d.h5", "damaged"], _damaged("inspection", lambda f: f["r"].attrs.__delitem__("lo")))
case("info-axis-step-zero", TI, ["d.h5", "damaged"], _damaged("inspection", lambda f: f["phi"].attrs.__setitem__("step", 0.0)))
case("info-nan", TI, ["d.h5", "NaN"], _damaged("inspection", _nan))
case("info-no-datasets", TI, ["d.h5", "no datasets"], _damaged("inspection", _clear))
case("info-string-dataset", TI, ["d.h5", "dtype"], _damaged("obstacle", lambda f: (
    f.__delitem__("collision"), f.create_dataset("collision", data=np.full((12, 12), b"x", dtype="S1")))))

# ---------------------------------------------------------------- figures
TM = ["figures", "time-map"]
case("fig-extension", [*TM, "{inspection}", "-o", "{tmp}/m.jpgx"], ["m.jpgx", ".png"])
case("fig-csv-over-study-summary", [*TM, "{inspection}", "-o", "{tmp}/study/summary.png"], ["summary.csv", "--force"], _study)
case("fig-foreign-png", [*TM, "{inspection}", "-o", "{tmp}/m.png"], ["m.png", "--force"], _write("m.png", "not a png"))
case("fig-foreign-csv", [*TM, "{inspection}", "-o", "{tmp}/m.png"], ["m.csv", "--force"], _write("m.csv", "a,b\n1,2\n"))
case("fig-out-is-folder", [*TM, "{inspection}", "-o", "{tmp}/sub.png"], ["sub.png", "directory"],
     lambda tmp, T: (tmp / "sub.png").mkdir())
case("fig-table-missing", [*TM, "{tmp}/none.h5", "-o", "{tmp}/m.png"], ["none.h5", "no such table"])
case("fig-table-nan", [*TM, "{tmp}/d.h5", "-o", "{tmp}/m.png"], ["d.h5", "NaN"], _damaged("inspection", _nan))
case("fig-table-scrambled", [*TM, "{tmp}/d.h5", "-o", "{tmp}/m.png"], ["d.h5", "time"], _scramble("time"))
case("fig-dataset-missing", [*TM, "{inspection}", "-o", "{tmp}/m.png", "--dataset", "nope"], ["inspection.h5", "nope"])
case("fig-group-missing", [*TM, "{inspection}", "-o", "{tmp}/m.png", "--group", "green"], ["inspection.h5", "green"])
case("fig-time-map-on-planar", [*TM, "{waypoint}", "-o", "{tmp}/m.png"], ["waypoint.h5", "(r, phi, alpha)"])
case("fig-avoid-on-inspection", ["figures", "avoid-map", "{inspection}", "-o", "{tmp}/m.png"], ["inspection.h5", "tailchase"])
case("fig-avoid-group", ["figures", "avoid-map", "{tailchase}", "-o", "{tmp}/m.png", "--group", "green"], ["tailchase.h5", "green"])
case("fig-planar-on-inspection", ["figures", "planar-map", "{inspection}", "-o", "{tmp}/m.png"], ["inspection.h5", "planar-map"])
case("fig-planar-dataset", ["figures", "planar-map", "{obstacle}", "-o", "{tmp}/m.png", "--dataset", "nope"], ["obstacle.h5", "nope"])
case("fig-control-on-obstacle", ["figures", "control-regions", "{obstacle}", "-o", "{tmp}/m.png"], ["obstacle.h5", "waypoint"])
case("fig-collisions-no-study", ["figures", "collisions", "{tmp}", "-o", "{tmp}/c.png", "--csv", "{tmp}/c.csv"], ["summary.csv"])
case("fig-collisions-extension", ["figures", "collisions", "{tmp}/study", "-o", "{tmp}/c.txt", "--csv", "{tmp}/c.csv"],
     ["c.txt", ".png"], _study)
case("fig-collisions-csv-foreign", ["figures", "collisions", "{tmp}/study", "-o", "{tmp}/c.png", "--csv", "{tmp}/c.csv"],
     ["c.csv", "--force"], _all(_study, _write("c.csv", "name,grade\nx,1\n")))
case("fig-collisions-csv-is-input", ["figures", "collisions", "{tmp}/study", "-o", "{tmp}/c.png", "--csv",
                                     "{tmp}/study/summary.csv"], ["summary.csv", "input"], _study)
case("fig-collisions-bad-run-json", ["figures", "collisions", "{tmp}/study", "-o", "{tmp}/c.png", "--csv", "{tmp}/c.csv"],
     ["study", "damaged"], _all(_study, _write("study/run.json", '{"scenario":')))
case("fig-collisions-damaged-study", ["figures", "collisions", "{tmp}/study", "-o", "{tmp}/c.png", "--csv", "{tmp}/c.csv"],
     ["study", "random placement"], _study)


# ---------------------------------------------------------------- the check

def _snapshot(*roots: Path) -> dict:
    out = {}
    for root in roots:
        for dirpath, dirs, files in os.walk(root):
            for name in dirs + files:
                p = Path(dirpath) / name
                st = p.lstat()
                out[str(p)] = (p.is_dir(), st.st_size, st.st_mtime_ns)
    return out


def test_at_least_a_hundred_distinct_inputs():
    ids = [c[0] for c in CASES]
    assert len(set(ids)) == len(ids) and len(ids) >= 100, len(ids)
    assert len({(str(c[1]), id(c[3])) for c in CASES}) == len(CASES)  # argv or the file made differ


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_error_line_exit_2_and_nothing_written(case, tiny_tables, tmp_path, monkeypatch, capsys):
    id_, argv, needles, setup = case
    if setup:
        setup(tmp_path, tiny_tables)
    fields = {"tmp": str(tmp_path), **{k: str(v) for k, v in tiny_tables.items()}}
    args = []
    for a in argv:
        a = str(a).format(**fields)
        if a.startswith("env:"):
            monkeypatch.setenv(*a[4:].split("=", 1))
            continue
        args.append(a)
    if args[0] == "solve" and "-o" not in args and len(args) > 2:
        args += ["-o", str(tmp_path / "out.h5")]
    monkeypatch.chdir(tmp_path)  # default outputs (tables/, results/, figures/) land here
    roots = (tmp_path, Path(tiny_tables["inspection"]).parent, DEMO)
    before = _snapshot(*roots)
    capsys.readouterr()
    code = run_cli(*args)
    out, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, (code, err[-2000:])
    assert "Traceback" not in err and "Traceback" not in out
    assert len(lines) == 1 and lines[0].startswith("error: "), err[-2000:]
    for word in needles:
        assert word.format(**fields) in lines[0], (word, lines[0])
    assert _snapshot(*roots) == before
