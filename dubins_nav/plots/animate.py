"""Animations of one recorded run: one shared writer, a small scene per scenario.

A scenario's plots module offers ``scene(series_csv, meta) -> Scene``: the times of the recorded
steps, the panels of its snapshot figure, and ``draw(axes, k)``, which draws step ``k`` with the
snapshot figure's own panel code. :func:`write` picks at most ``frames`` of the steps (evenly
spaced, the first and the last included), draws each on the same figure and writes a GIF
(matplotlib's Pillow writer) or an MP4 (matplotlib's ffmpeg writer, where ffmpeg is installed),
under a temporary name that is renamed into place when the last frame is in.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FORMATS = ("gif", "mp4")
WRITERS = {"gif": "pillow", "mp4": "ffmpeg"}
DEFAULT_FRAMES, DEFAULT_FPS, DEFAULT_DPI = 200, 10, 80
# a GIF's frames stay in memory (RGB, 3 bytes a pixel) until the file is written: refuse beyond this
MAX_GIF_BYTES = 2 << 30


@dataclass(frozen=True)
class Scene:
    """What a scenario animates.

    time: (n,) the recorded steps' times (s); ``draw`` is called with a step index into it.
    panels: the axes in the row (e.g. one per inspection mode); panel_size: (width, height) of
    one, inches. draw(axes, k): draws step k on the freshly cleared axes, limits included.
    title: the figure's title (the snapshot figure's), the same on every frame.
    """

    time: np.ndarray
    panels: int
    panel_size: tuple[float, float]
    draw: Callable[[Sequence, int], None]
    title: str


def panel_size(xs: np.ndarray, ys: np.ndarray, pad: float, width: float = 5.0) -> tuple[float, float]:
    """(width, height) inches of an equal-aspect panel showing ``xs``, ``ys`` (m) plus ``pad``:
    the height follows the data's shape (within 0.45 to 1.3 widths), with room for the titles."""
    dx, dy = np.ptp(xs) + 2 * pad, np.ptp(ys) + 2 * pad
    return width, float(np.clip(width * dy / max(dx, 1e-9), 0.45 * width, 1.3 * width)) + 1.0


def available(fmt: str) -> bool:
    """True when matplotlib can write ``fmt`` here (gif: always, with Pillow; mp4: with ffmpeg)."""
    from matplotlib import animation

    return animation.writers.is_available(WRITERS[fmt])


def frame_steps(n: int, frames: int) -> np.ndarray:
    """At most ``frames`` indices of ``n`` steps, evenly spaced, the first and the last included."""
    if n <= frames:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, frames).round().astype(int))


class _Scenes(Mapping):
    """scenario -> the plots module whose ``scene`` draws its frames: each scenario module's ``SCENE``
    (``sim.Scenario``), read from the scenario registry (no list of its own; imports a scenario's
    module only when its entry is read)."""

    def __getitem__(self, name: str) -> str:
        from ..sim import SCENARIOS

        scene = SCENARIOS.get(name).SCENE
        if scene is None:
            raise KeyError(f"scenario {name!r} declares no SCENE (its animation's plots module)")
        return scene

    def __iter__(self) -> Iterator[str]:
        from ..sim import SCENARIOS

        return iter(SCENARIOS)

    def __len__(self) -> int:
        from ..sim import SCENARIOS

        return len(SCENARIOS)


SCENES: Mapping[str, str] = _Scenes()
"""The registry's view of the scenes (scenario -> plots module), for callers that list them."""


def scene_for(scenario: str, series_csv: Path, meta: dict) -> Scene:
    """The scene of a recorded run of ``scenario`` (its series CSV and its run meta), drawn by the
    plots module its registry entry names (``SCENE``)."""
    module = importlib.import_module(f"{__package__}.{SCENES[scenario]}")
    return module.scene(Path(series_csv), meta)


def _wrap(text: str, width_in: float, points: float) -> str:
    """``text`` broken into lines that fit ``width_in`` inches at ``points`` (a narrower figure
    than the snapshot figure's)."""
    import textwrap

    chars = max(20, int(width_in * 72 / (0.55 * points)))
    return "\n".join(textwrap.fill(line, chars) for line in text.splitlines())


def write(scene: Scene, path: Path, fmt: str = "gif", fps: int = DEFAULT_FPS, frames: int = DEFAULT_FRAMES,
          dpi: int = DEFAULT_DPI, quiet: bool = False) -> Path:
    """Write the animation of ``scene`` to ``path`` (``fmt`` "gif" or "mp4", ``fps`` frames a
    second, at most ``frames`` frames, ``dpi`` pixels an inch); a progress bar on stderr for long
    writes unless ``quiet``. Atomic: a killed or failed write leaves nothing under ``path``.
    Raises OutputError when a GIF's frames would not fit in MAX_GIF_BYTES."""
    import matplotlib
    from matplotlib import animation

    from .. import __version__
    from ..atomic import OutputError
    from ..progress import counted
    from .output import SOFTWARE, pyplot, writing

    path = Path(path)
    steps = frame_steps(len(scene.time), frames)
    w, h = scene.panel_size[0] * scene.panels, scene.panel_size[1]
    held = len(steps) * int(w * dpi) * int(h * dpi) * 3
    if fmt == "gif" and held > MAX_GIF_BYTES:
        raise OutputError(f"{path}: {len(steps)} frames of {int(w * dpi)} x {int(h * dpi)} pixels would hold "
                          f"{held / 2 ** 20:,.0f} MiB in memory; lower --frames or --dpi (or use "
                          "--animate-format mp4); nothing was written")
    plt = pyplot()
    fig, axes = plt.subplots(1, scene.panels, figsize=(w, h), squeeze=False)
    axes = list(axes[0])
    tag = f"{SOFTWARE} {__version__}"
    writer = (animation.PillowWriter(fps=fps) if fmt == "gif"
              else animation.FFMpegWriter(fps=fps, metadata={"comment": tag}))
    try:
        with writing(path, keep_suffix=True) as tmp, counted(f"frames of {path.name}", len(steps), quiet) as done, \
                matplotlib.rc_context({"savefig.bbox": None}):  # a tight box would change the frame size
            writer.setup(fig, str(tmp), dpi)
            try:
                for i, k in enumerate(steps):
                    for ax in axes:
                        ax.clear()
                    scene.draw(axes, int(k))
                    if i == 0:  # one layout for every frame: the panels do not jump
                        fig.suptitle(_wrap(scene.title, w, 9), fontsize=9)
                        fig.tight_layout()
                    writer.grab_frame()
                    done()
            except BaseException:
                _abandon(writer)
                raise
            _finish(writer, path)
    finally:
        plt.close(fig)
    return path


def _abandon(writer) -> None:
    """Drop a write in progress without encoding what it has (``saving()`` would finish it): the
    Pillow writer's frames are let go with it, an ffmpeg process is ended."""
    proc = getattr(writer, "_proc", None)
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.communicate()


def _finish(writer, path: Path) -> None:
    """Encode and close the file; a failing ffmpeg is an OutputError naming ``path``."""
    import subprocess

    from ..atomic import OutputError

    try:
        writer.finish()
    except subprocess.CalledProcessError as exc:
        tail = (exc.stderr or "").strip().splitlines()[-1:] or [f"exit status {exc.returncode}"]
        raise OutputError(f"{path}: ffmpeg failed ({tail[0]}); nothing was written") from None
