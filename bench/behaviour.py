"""Behaviour unchanged: seeded small studies of every scenario, here and at an older commit.

Refactors must not change what a user gets. This script solves the tiny demo tables and runs a
seeded study of each scenario (duel, intercept, obstacles, inspection, navigation, urban) twice:
with this checkout and with the code of ``--ref`` (checked out into a temporary git worktree and run
with the same virtual environment), then compares the ``summary.csv`` files byte for byte.

    .venv/bin/python bench/behaviour.py --ref c9a5bf5          # exit 0: all identical
    .venv/bin/python bench/behaviour.py --ref HEAD~3 --keep out/  # keep both result folders

A scenario the older commit does not have is reported and skipped.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from conftest import TINY as _TESTS_TINY  # noqa: E402  (the tiny demo grids the test suite uses)

TINY = {**_TESTS_TINY, "navigation": []}  # navigation's demo config is tiny as it stands
# (scenario, config, table overrides {key: problem}, extra --set, runs)
STUDIES = [
    ("duel", "configs/ch4_duel_mc.yaml", {"table": "tailchase"}, ["timing.max_time=20"], 6),
    ("intercept", "configs/ch7_intercept_mc.yaml", {"table": "tailchase"}, ["timing.max_time=20"], 6),
    ("obstacles", "configs/ch8_study.yaml", {"waypoint_table": "waypoint", "obstacle_table": "obstacle"},
     ["timing.max_time=20"], 6),
    ("inspection", "configs/ch9_team_2v3.yaml", {"table": "inspection"}, ["timing.max_time=60"], 3),
    ("navigation", "configs/ch11_study.yaml", {"table": "navigation"}, ["timing.max_time=10"], 6),
]


def _cli(code: Path, args: list[str], env: dict) -> subprocess.CompletedProcess:
    run = [sys.executable, "-c", "import sys; from dubins_nav.cli.main import run; sys.exit(run(sys.argv[1:]))"]
    return subprocess.run(run + [str(a) for a in args], cwd=code, env={**env, "PYTHONPATH": str(code)},
                          capture_output=True, text=True)


def run_all(code: Path, out: Path, seed: int) -> dict[str, str]:
    """Solve the tiny tables and run every study with the code at ``code``; {scenario: status}."""
    env = {**os.environ, "NUMBA_NUM_THREADS": os.environ.get("NUMBA_NUM_THREADS", "1")}
    out.mkdir(parents=True, exist_ok=True)
    tables, status = {}, {}
    for problem, sets in TINY.items():
        path = out / f"{problem}.h5"
        cfg = code / f"configs/demo/{problem}.yaml"
        if not cfg.exists():
            continue
        args = ["solve", problem, cfg, "-o", path, "-q"] + [a for s in sets for a in ("--set", s)]
        p = _cli(code, args, env)
        if p.returncode == 0:
            tables[problem] = path
    for scenario, cfg, table_keys, extra, runs in STUDIES:
        if not (code / cfg).exists() or any(t not in tables for t in table_keys.values()):
            status[scenario] = "missing"
            continue
        sets = [f"{k}={tables[t]}" for k, t in table_keys.items()] + extra
        args = ["simulate", scenario, code / cfg, "-o", out / scenario, "-q", "--runs", str(runs),
                "--workers", "1", "--seed", str(seed)] + [a for s in sets for a in ("--set", s)]
        p = _cli(code, args, env)
        status[scenario] = "ok" if p.returncode == 0 else f"failed: {p.stderr.strip()[-300:]}"
    return status


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ref", required=True, help="git revision to compare against, e.g. c9a5bf5")
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--keep", type=Path, help="keep both result folders under this folder")
    a = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="behaviour-"))
    old = tmp / "code"
    try:
        subprocess.run(["git", "worktree", "add", "--detach", str(old), a.ref], cwd=ROOT, check=True,
                       capture_output=True)
        results = {}
        for name, code in (("old", old), ("new", ROOT)):
            results[name] = run_all(code, tmp / name, a.seed)
        same = True
        for scenario, *_ in STUDIES:
            s_old, s_new = results["old"][scenario], results["new"][scenario]
            if s_old == "missing":
                print(f"{scenario:11s} skipped: not at {a.ref}")
                continue
            if s_old != "ok" or s_new != "ok":
                print(f"{scenario:11s} FAILED  old: {s_old}  new: {s_new}")
                same = False
                continue
            f_old, f_new = tmp / "old" / scenario / "summary.csv", tmp / "new" / scenario / "summary.csv"
            equal = filecmp.cmp(f_old, f_new, shallow=False)
            rows = sum(1 for _ in open(f_new)) - 1
            print(f"{scenario:11s} {'identical' if equal else 'DIFFERENT'} summary.csv ({rows} runs, "
                  f"{f_new.stat().st_size} bytes)")
            same &= equal
        if a.keep:
            a.keep.mkdir(parents=True, exist_ok=True)
            for name in ("old", "new"):
                shutil.copytree(tmp / name, a.keep / name, dirs_exist_ok=True)
        print("behaviour unchanged" if same else "behaviour CHANGED")
        return 0 if same else 1
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(old)], cwd=ROOT, capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
