"""The documentation is a reference, not a lab notebook: docs/engine.md stays short, README.md and
docs/*.md name no commits and keep no notebook asides, the config help texts quote no measured
ratios or durations, and docs/results.md (generated from the bench CSVs by ``make bench-report``)
is the one place for measurements."""

from __future__ import annotations

import csv
import dataclasses
import re
import subprocess
import sys
import typing
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ENGINE_MAX_LINES = 400
# pages written by hand: every docs/*.md but the generated results page, and the README
RESULTS = ROOT / "docs" / "results.md"
PAGES = [ROOT / "README.md"] + sorted(p for p in (ROOT / "docs").glob("*.md") if p != RESULTS)
# a word of 7-40 hex digits with a digit and a letter: how a commit is cited
HASH = re.compile(r"\b(?=[0-9a-f]*[0-9])(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b", re.IGNORECASE)
NOTEBOOK = ("not kept", "faster day", "slower day", "this stop", "this session", "superseded", "was tried")
# a measured ratio ("3.1-3.2x", "10-10,000x"), "x faster" / "x less time", or a duration in minutes
MEASURED = re.compile(r"\d[\d.,]*x\b|\bx (?:faster|slower|less|more|fewer)\b|\bminutes?\b", re.IGNORECASE)


def _text(path: Path) -> str:
    return path.read_text(encoding="utf-8")


def test_engine_reference_is_at_most_400_lines():
    lines = _text(ROOT / "docs" / "engine.md").splitlines()
    assert len(lines) <= ENGINE_MAX_LINES, f"docs/engine.md has {len(lines)} lines; at most {ENGINE_MAX_LINES}"


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_pages_name_no_commits(path):
    found = [(n, m.group()) for n, line in enumerate(_text(path).splitlines(), 1) for m in HASH.finditer(line)]
    assert not found, f"{path.name}: commit-like hex words (line, word): {found[:10]}"


def test_hash_pattern_finds_a_real_commit():
    """The pattern above catches what ``git rev-parse --short`` prints (where this is a checkout)."""
    out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip("not a git checkout")
    short = out.stdout.strip()
    if not re.search(r"[0-9]", short) or not re.search(r"[a-f]", short):
        pytest.skip(f"HEAD's short hash {short} is all digits or all letters")
    assert HASH.search(f"measured at {short}, the commit before")


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_pages_keep_no_lab_notebook_phrases(path):
    text = _text(path).lower()
    found = [(text[: text.index(p)].count("\n") + 1, p) for p in NOTEBOOK if p in text]
    assert not found, f"{path.name}: lab-notebook phrases (line, phrase): {found}"


def _config_classes() -> list[type]:
    """Every config dataclass: those of dubins_nav/config.py and of the registered problems, with
    the sections they nest."""
    from dubins_nav import config
    from dubins_nav.problems import PROBLEMS

    roots = [v for v in vars(config).values()
             if isinstance(v, type) and dataclasses.is_dataclass(v) and v.__module__ == config.__name__]
    roots += [PROBLEMS.configs[name] for name in PROBLEMS.configs]
    seen: list[type] = []
    todo = list(roots)
    while todo:
        cls = todo.pop()
        if cls in seen:
            continue
        seen.append(cls)
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            stack = [hints.get(f.name)]
            while stack:
                tp = stack.pop()
                if isinstance(tp, type) and dataclasses.is_dataclass(tp):
                    todo.append(tp)
                stack.extend(typing.get_args(tp))
    return seen


def test_config_help_texts_quote_no_measurements():
    found = []
    for cls in _config_classes():
        for f in dataclasses.fields(cls):
            text = f.metadata.get("help", "")
            m = MEASURED.search(text)
            if m:
                found.append(f"{cls.__name__}.{f.name}: {m.group()!r} in {text!r}")
    assert not found, "measured numbers in config help texts (say what the key does):\n" + "\n".join(found)


def test_measured_pattern_catches_the_old_help_texts():
    for old in ("3.1-3.2x less time a sweep", "an error estimate 10-10,000x larger",
                "~17 minutes on 2 cores", "1.75-2.2x faster"):
        assert MEASURED.search(old), old
    assert not MEASURED.search("solve on grids halved this many times first (100 x 72 x 72)")


def test_bench_report_writes_a_table_per_csv_and_names_the_missing(tmp_path):
    """bench/report.py: one table per bench CSV present, with the date, commit and machine of each
    row; for a bench with no CSV, the command that writes it."""
    sys.path.insert(0, str(ROOT / "bench"))
    try:
        import report
        import results
    finally:
        sys.path.remove(str(ROOT / "bench"))
    results.write_csv([{"kernel": "reference", "ms_per_sweep": 12.5}], tmp_path / "bench_sweep.csv")
    with open(tmp_path / "bench_sweep.csv", newline="") as fh:
        row = next(csv.DictReader(fh))
    assert row["date"] and row["commit"] and row["machine"] and row["kernel"] == "reference"
    page = report.report(tmp_path)
    assert "make bench-report" in page.splitlines()[2]
    assert "| date | commit | machine | kernel | ms_per_sweep |" in page
    assert "| reference | 12.5 |" in page
    assert "No results yet: `make bench` writes `results/bench_solver.csv`" in page


def test_results_page_says_it_is_generated():
    if not RESULTS.exists():
        pytest.skip("docs/results.md not generated yet (make bench-report)")
    head = "\n".join(_text(RESULTS).splitlines()[:5])
    assert "make bench-report" in head
