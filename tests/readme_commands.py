"""The README's shell commands, read from its ``sh`` blocks: the parser that tests/test_readme.py
checks them with, and (run as a script, ``make check-readme``) the runner that types them as a user
would, in order, from the repository root, after ``make demo`` and ``make tables``.

A command's trailing comment may promise a result: "reaches the waypoint" is checked against the
run's printed ``outcome: reached``."""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROGRAMS = ("dubins-nav", ".venv/bin/dubins-nav", "make")
# a promise in a command's comment -> the text its output must then contain
PROMISES = {"reaches the waypoint": "outcome: reached"}


@dataclass(frozen=True)
class Command:
    """One README command line: ``argv`` as a shell would split it, ``comment`` after its ``#``."""

    line: int
    argv: tuple[str, ...]
    comment: str

    @property
    def text(self) -> str:
        return shlex.join(self.argv)

    @property
    def cli(self) -> tuple[str, ...] | None:
        """The arguments after the ``dubins-nav`` program name, or None for ``make``."""
        return None if self.argv[0] == "make" else self.argv[1:]

    def option(self, *names: str) -> list[str]:
        """Every value given to one of the options ``names`` (e.g. ``"--set"``)."""
        args = list(self.argv)
        return [args[i + 1] for i, a in enumerate(args[:-1]) if a in names]


def commands(readme: Path = ROOT / "README.md") -> list[Command]:
    """Every dubins-nav and make command of the README's ``sh`` blocks, in order."""
    out, inside = [], False
    for n, raw in enumerate(readme.read_text().splitlines(), 1):
        if raw.startswith("```"):
            inside = raw.strip() == "```sh"
            continue
        if not inside:
            continue
        code, _, comment = raw.partition(" #")
        argv = tuple(shlex.split(code))
        if argv and argv[0] in PROGRAMS:
            out.append(Command(n, argv, comment.strip()))
    return out


def promised(cmd: Command) -> str | None:
    """The text the command's output must contain, by the promise its comment makes."""
    return next((want for words, want in PROMISES.items() if words in cmd.comment), None)


def run(cmds: list[Command]) -> int:
    """Run ``make demo``, ``make tables``, then each command as printed; one line per command
    (exit code, seconds, promise kept). Returns the number of commands that failed."""
    env = dict(os.environ, PATH=f"{ROOT / '.venv/bin'}{os.pathsep}{os.environ.get('PATH', '')}")
    failed = 0
    for cmd in [Command(0, ("make", "demo"), ""), Command(0, ("make", "tables"), ""), *cmds]:
        t0 = time.perf_counter()
        proc = subprocess.run(cmd.argv, cwd=ROOT, env=env, capture_output=True, text=True)
        seconds = time.perf_counter() - t0
        want = promised(cmd)
        kept = want is None or want in proc.stdout + proc.stderr
        ok = proc.returncode == 0 and kept
        failed += not ok
        verdict = "ok" if ok else ("exit %d" % proc.returncode if proc.returncode else f"no {want!r}")
        print(f"{verdict:>8}  {seconds:7.1f} s  README:{cmd.line}  {cmd.text}", flush=True)
        if not ok:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
            print("\n".join("          " + t for t in tail), flush=True)
    print(f"{len(cmds) + 2 - failed} passed, {failed} failed")
    return failed


if __name__ == "__main__":
    sys.exit(1 if run(commands()) else 0)
