"""The README's commands, checked without running the long ones (``make check-readme`` runs them
all as printed): each names a real command and real options, its config validates with its
``--set`` values, every table it reads is made by ``make tables`` or a README line above it, and
no two lines write the same table."""

from __future__ import annotations

import dataclasses
import io
import re
import subprocess
from contextlib import redirect_stdout
from pathlib import Path

import pytest

from conftest import ROOT, run_cli
from readme_commands import commands

CMDS = commands()
CLI = [c for c in CMDS if c.cli is not None]


def _words(cmd):
    """The command words before the first argument (``solve navigation``, ``tables info``)."""
    words = []
    for a in cmd.cli:
        if a.startswith("-") or "/" in a or "." in a:
            break
        words.append(a)
    return words


def _make_tables() -> dict[str, tuple]:
    """{table: (config, --set values)} of what ``make tables`` writes, from make's own dry run."""
    import shlex

    out = subprocess.run(["make", "-n", "-B", "tables"], cwd=ROOT, capture_output=True, text=True).stdout
    made = {}
    for line in out.replace("\\\n", " ").splitlines():
        argv = shlex.split(line.split(" #")[0]) if line.count('"') % 2 == 0 else []
        if len(argv) > 3 and argv[0].endswith("dubins-nav") and argv[1] == "solve" and "-o" in argv:
            sets = tuple(argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--set")
            made[argv[argv.index("-o") + 1]] = (argv[3], sets)
    return made


def _written(cmd) -> str | None:
    """The table a ``solve`` line writes (its -o, else the default tables/<config name>.h5)."""
    if cmd.cli[0] != "solve":
        return None
    out = cmd.option("-o", "--output")
    return out[0] if out else f"tables/{Path(cmd.cli[2]).stem}.h5"


def _config(cmd):
    """The built config of a solve or simulate line, with the line's --set values."""
    from dubins_nav import config, sim

    kind, name, path = cmd.cli[0], cmd.cli[1], ROOT / cmd.cli[2]
    sets = cmd.option("--set")
    if kind == "solve":
        return config.load(path, sets, problem=name)[0]
    return config.load_as(path, sets, "scenario", sim.registry(), name)[0]


def _tables_named(cfg) -> list[str]:
    """Every ``.h5`` path a config tree names (the tables a scenario reads)."""
    found = []

    def walk(v):
        if dataclasses.is_dataclass(v):
            for f in dataclasses.fields(v):
                walk(getattr(v, f.name))
        elif isinstance(v, tuple):
            for x in v:
                walk(x)
        elif isinstance(v, str) and v.endswith(".h5"):
            found.append(v)
    walk(cfg)
    return found


def test_the_readme_has_the_commands_of_every_part():
    groups = {c.cli[0] for c in CLI if c.cli}
    assert {"solve", "tables", "figures", "simulate"} <= groups, groups
    assert len(CLI) >= 20


@pytest.mark.parametrize("cmd", CLI, ids=lambda c: f"README:{c.line}")
def test_each_readme_command_and_its_options_exist(cmd):
    words = _words(cmd)
    buf = io.StringIO()
    with redirect_stdout(buf):
        code = run_cli(*words, "--help")
    assert code == 0, f"{cmd.text}: `dubins-nav {' '.join(words)} --help` exited {code}"
    helptext = buf.getvalue()
    for a in cmd.cli:
        if a.startswith("-") and a != "--help":
            assert a in helptext, f"README:{cmd.line}: {a} is not an option of `dubins-nav {' '.join(words)}`"


@pytest.mark.parametrize("cmd", [c for c in CLI if c.cli[0] in ("solve", "simulate")],
                         ids=lambda c: f"README:{c.line}")
def test_each_readme_config_validates_with_its_overrides(cmd):
    assert (ROOT / cmd.cli[2]).is_file(), f"README:{cmd.line}: no {cmd.cli[2]}"
    _config(cmd)


def test_every_table_a_readme_command_reads_is_made_before_it():
    made = set(_make_tables()) | {"tables/demo_inspection.h5"}  # make demo's
    assert "tables/ch9_inspection.h5" in made and "tables/ch10_tracking.h5" in made
    missing = []
    for cmd in CMDS:
        if cmd.cli is None:
            made |= {a for a in cmd.argv[1:] if a.endswith(".h5")}  # make tables/NAME.h5
            continue
        reads = [a for a in cmd.cli if a.endswith(".h5") and a not in cmd.option("-o", "--output")]
        if cmd.cli[0] == "simulate":
            reads = _tables_named(_config(cmd))
        missing += [f"README:{cmd.line}: {t}" for t in reads if t not in made]
        if (w := _written(cmd)) is not None:
            made.add(w)
    assert not missing, "tables read but made by no README line or make tables: " + ", ".join(missing)


def test_no_readme_line_replaces_a_table_with_another_config():
    """A README solve line may write the same table ``make tables`` writes only from the same config
    and overrides (the same table); any other config needs its own name."""
    writers = {t: [spec] for t, spec in _make_tables().items()}
    for c in CLI:
        if (t := _written(c)) is not None:
            writers.setdefault(t, []).append((c.cli[2], tuple(c.option("--set"))))
    clashes = {t: w for t, w in writers.items() if len(set(w)) > 1}
    assert not clashes, clashes
