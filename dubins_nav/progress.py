"""A rich progress display for sweeps that appears only once a stage has run for a second."""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager


class SweepProgress:
    """Report (sweep, residual) per stage on stderr; silent when ``quiet`` or for short stages."""

    def __init__(self, quiet: bool = False, delay: float = 1.0):
        self.quiet, self.delay = quiet, delay
        self._progress = None

    @contextmanager
    def stage(self, name: str, max_sweeps: int, tol: float):
        """Context yielding a callback ``(sweeps, residual) -> None`` for the engine."""
        if self.quiet:
            yield None
            return
        t0 = time.perf_counter()
        state = {"task": None, "last": 0.0, "said": t0, "sweeps": 0, "residual": float("inf")}
        plain = not sys.stderr.isatty()  # logs and pipes get a line every 30 s, not a live bar

        def update(sweeps: int, residual: float) -> None:
            state["sweeps"], state["residual"] = sweeps, residual
            now = time.perf_counter()
            if plain:
                if now - state["said"] >= 30:
                    state["said"] = now
                    self.log(f"{name}: sweep {sweeps}, max|dV| {residual:.2e} (tol {tol:.0e}), {now - t0:.0f} s")
                return
            if now - state["last"] < 0.1:
                return
            state["last"] = now
            if state["task"] is None:
                if now - t0 < self.delay:
                    return
                state["task"] = self._ensure().add_task(name, total=max_sweeps, residual=float("inf"), tol=tol)
            self._progress.update(state["task"], completed=sweeps, residual=residual)

        try:
            yield update
        finally:
            if state["task"] is not None:
                self._progress.update(state["task"], completed=state["sweeps"], residual=state["residual"])
                self._progress.stop_task(state["task"])
            elif plain and time.perf_counter() - t0 >= self.delay:
                self.log(f"{name}: {state['sweeps']} sweeps, max|dV| {state['residual']:.2e} "
                         f"(tol {tol:.0e}), {time.perf_counter() - t0:.1f} s")

    def log(self, message: str) -> None:
        """A line for the user (stderr), above any live progress bar; nothing when quiet."""
        if self.quiet:
            return
        if self._progress is not None:
            self._progress.console.print(message, markup=False, highlight=False)
        else:
            print(message, file=sys.stderr, flush=True)

    def _ensure(self):
        if self._progress is None:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self._progress = Progress(
                TextColumn("{task.description:<28}"), BarColumn(bar_width=20),
                TextColumn("sweep {task.completed:>7.0f}"),
                TextColumn("max|dV| {task.fields[residual]:9.2e} (tol {task.fields[tol]:.0e})"),
                TimeElapsedColumn(), console=Console(file=sys.stderr), transient=False)
            self._progress.start()
        return self._progress

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None


@contextmanager
def counted(name: str, total: int, quiet: bool = False, delay: float = 1.0):
    """Context yielding ``advance() -> None`` for ``total`` items of work (frames, files): a bar on
    stderr once the work has run for ``delay`` seconds; nothing when ``quiet``."""
    if quiet:
        yield lambda: None
        return
    t0 = time.perf_counter()
    state = {"done": 0, "bar": None, "task": None}

    def advance() -> None:
        state["done"] += 1
        if state["bar"] is None:
            if time.perf_counter() - t0 < delay:
                return
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, \
                TimeRemainingColumn

            state["bar"] = Progress(TextColumn(name), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                                    TimeRemainingColumn(), console=Console(file=sys.stderr))
            state["bar"].start()
            state["task"] = state["bar"].add_task(name, total=total)
        state["bar"].update(state["task"], completed=state["done"])

    try:
        yield advance
    finally:
        if state["bar"] is not None:
            state["bar"].stop()
