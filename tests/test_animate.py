"""``simulate --animate``: every scenario's run as a GIF (MP4 where ffmpeg is), through one writer;
the frame count, size and timing of the file; the refusals; nothing left by a failed or killed write."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import ROOT, run_cli
from dubins_nav import sim
from dubins_nav.plots import animate as anim

PIL = pytest.importorskip("PIL.Image")
FAST = ["--frames", "4", "--dpi", "25", "--fps", "5"]  # 4 small frames, 200 ms each


@pytest.fixture(scope="module")
def tables(tiny_tables, tracking_tables, tmp_path_factory):
    """The tiny demo tables, a small navigation table and the two chapter 10 tables."""
    nav = tmp_path_factory.mktemp("nav") / "navigation.h5"
    assert run_cli("solve", "navigation", ROOT / "configs/demo/navigation.yaml", "-o", nav, "-q",
                   "--set", "grid.r_w.points=8", "--set", "grid.phi_w.step=45*deg", "--set", "grid.r_o.points=8",
                   "--set", "grid.phi_o.step=45*deg") == 0
    shadow, orbit = tracking_tables
    return {**tiny_tables, "navigation": nav, "shadow": shadow, "orbit": orbit}


# scenario -> (config, {key: table}, extra --set): one short run each
RUNS = {
    "duel": ("ch4_duel_mc.yaml", {"table": "tailchase"}, ["timing.max_time=3"]),
    "intercept": ("ch7_intercept_mc.yaml", {"table": "tailchase"}, ["timing.max_time=3"]),
    "obstacles": ("ch8_fig8.4.yaml", {"waypoint_table": "waypoint", "obstacle_table": "obstacle"},
                  ["timing.max_time=3"]),
    "inspection": ("ch9_team_2v3.yaml", {"table": "inspection"}, ["timing.max_time=5"]),
    "navigation": ("ch11_fig11.3.yaml", {"table": "navigation"}, ["timing.max_time=2"]),
    "urban": ("ch10_fig10.5.yaml", {"avoid_table": "shadow", "orbit_table": "orbit"}, ["timing.max_time=5"]),
}


def _args(name, tables, out, *extra):
    cfg, keys, sets = RUNS[name]
    args = ["simulate", name, ROOT / "configs" / cfg, "-o", out, "-q", "--seed", "3"]
    for s in [f"{k}={tables[t]}" for k, t in keys.items()] + sets:
        args += ["--set", s]
    return [*args, *extra]


def test_every_scenario_has_a_scene():
    assert set(anim.SCENES) == set(sim.SCENARIOS)
    for module in set(anim.SCENES.values()):
        assert callable(getattr(__import__(f"dubins_nav.plots.{module}", fromlist=["scene"]), "scene"))


def test_frame_steps_are_evenly_spread_and_keep_the_first_and_the_last():
    steps = anim.frame_steps(1001, 200)
    assert len(steps) == 200 and steps[0] == 0 and steps[-1] == 1000
    assert np.all(np.diff(steps) >= 5) and np.all(np.diff(steps) <= 6)  # 1000 / 199 = 5.03 steps apart
    assert list(anim.frame_steps(7, 200)) == list(range(7))  # a short run: every step


def _gif_frames(path):
    with PIL.open(path) as im:
        frames = []
        for i in range(im.n_frames):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB"), dtype=int))
        return im.format, im.size, im.info, frames


@pytest.mark.parametrize("name", sim.SCENARIOS)
def test_every_scenario_writes_a_gif_of_its_snapshot_panels(name, tables, tmp_path):
    """The scenario's recorded run (as ``simulate`` records it, without its PNGs) through its
    scene and the shared writer: 4 frames of the expected size, each a new time."""
    from dubins_nav import config
    from dubins_nav.sim import montecarlo, run_folder

    cfg_name, keys, sets = RUNS[name]
    cfg, _ = config.load_as(ROOT / "configs" / cfg_name, [f"{k}={tables[t]}" for k, t in keys.items()] + sets,
                            "scenario", sim.registry(), name)
    module = sim.get(name)
    module.prepare(cfg)
    result = module.run(cfg, montecarlo.run_seed(3, 0), record=True)
    run_folder.write_rows(tmp_path / "series.csv", result.series.rows)
    scene = anim.scene_for(name, tmp_path / "series.csv", result.meta)
    assert len(scene.time) > 4  # so 4 frames are a choice of 4 out of more steps
    anim.write(scene, tmp_path / "animation.gif", frames=4, dpi=25, fps=5, quiet=True)
    fmt, size, info, frames = _gif_frames(tmp_path / "animation.gif")
    w, h = scene.panel_size
    assert fmt == "GIF" and len(frames) == 4 and size == (int(w * scene.panels * 25), int(h * 25))
    assert info["duration"] == 200 and info["loop"] == 0
    assert all(np.abs(a - b).sum() > 0 for a, b in zip(frames, frames[1:]))  # every frame a new time
    assert sorted(p.name for p in tmp_path.iterdir()) == ["animation.gif", "series.csv"]  # no temporary left


def test_simulate_animate_writes_the_replayed_run_into_its_folder(tables, tmp_path):
    out = tmp_path / "replay"
    assert run_cli(*_args("inspection", tables, out, "--runs", "50", "--replay", "7", "--animate", *FAST)) == 0
    meta = json.loads((out / "run.json").read_text())
    assert meta["replay"] == 7
    scene = anim.scene_for("inspection", out / "series.csv", meta)
    assert scene.panels == 2  # sequential and dynamic side by side
    fmt, size, info, frames = _gif_frames(out / "animation.gif")
    assert len(frames) == 4 and size == (int(scene.panel_size[0] * 2 * 25), int(scene.panel_size[1] * 25))
    assert {"series.csv", "trajectories_dynamic.png", "animation.gif"} <= {p.name for p in out.iterdir()}


@pytest.mark.skipif(not anim.available("mp4"), reason="ffmpeg is not installed")
def test_mp4_where_ffmpeg_is(tables, tmp_path):
    out = tmp_path / "mp4"
    assert run_cli(*_args("intercept", tables, out, "--animate", "--animate-format", "mp4", *FAST)) == 0
    head = (out / "animation.mp4").read_bytes()[:12]
    assert head[4:8] == b"ftyp"


@pytest.mark.parametrize("extra, words", [
    (["--animate", "--runs", "3"], ["--animate", "--runs 3", "--replay"]),
    (["--fps", "5"], ["--fps", "--animate"]),
    (["--frames", "9"], ["--frames", "--animate"]),
    (["--animate", "--animate-format", "avi"], ["--animate-format avi", "gif, mp4"]),
], ids=["with-runs", "fps-alone", "frames-alone", "format-unknown"])
def test_refusals_are_one_line_and_write_nothing(extra, words, tables, tmp_path, capsys):
    out = tmp_path / "out"
    assert run_cli(*_args("duel", tables, out, *extra)) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err
    assert all(w in err for w in words), err
    assert not out.exists()


def test_mp4_without_ffmpeg_is_refused_before_the_run(tables, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(anim, "available", lambda fmt: fmt == "gif")
    out = tmp_path / "out"
    assert run_cli(*_args("duel", tables, out, "--animate", "--animate-format", "mp4")) == 2
    err = capsys.readouterr().err
    assert "ffmpeg" in err and "gif" in err and not out.exists()


def _scene(n=6, fail_at=None):
    def draw(axes, k):
        if k == fail_at:
            raise RuntimeError("drawing failed")
        axes[0].plot([0, k], [0, k])

    return anim.Scene(np.arange(n, dtype=float), 1, (2.0, 2.0), draw, "test")


def test_a_failed_write_leaves_no_file(tmp_path):
    path = tmp_path / "a.gif"
    with pytest.raises(RuntimeError, match="drawing failed"):
        anim.write(_scene(fail_at=3), path, dpi=20, quiet=True)
    assert list(tmp_path.iterdir()) == []
    anim.write(_scene(), path, dpi=20, quiet=True)
    with PIL.open(path) as im:
        assert im.n_frames == 6 and im.size == (40, 40)
    assert [p.name for p in tmp_path.iterdir()] == ["a.gif"]


def test_a_gif_too_big_for_memory_is_refused_before_drawing(tmp_path):
    from dubins_nav.atomic import OutputError

    big = anim.Scene(np.arange(5000.0), 2, (10.0, 8.0), lambda axes, k: pytest.fail("drew a frame"), "big")
    with pytest.raises(OutputError, match=r"5000 frames of 6000 x 2400 pixels would hold .* MiB.*--frames or --dpi"):
        anim.write(big, tmp_path / "big.gif", frames=5000, dpi=300, quiet=True)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="needs /proc (Linux)")
def test_sigterm_while_drawing_frames_leaves_no_folder(tables, tmp_path):
    out = tmp_path / "run"
    args = [str(a) for a in _args("duel", tables, out, "--animate", "--frames", "400")]
    args[args.index("timing.max_time=3")] = "timing.max_time=20"
    proc = subprocess.Popen([sys.executable, "-m", "dubins_nav.cli.main", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT, start_new_session=True,
                            env=dict(os.environ, NUMBA_NUM_THREADS="1"))
    staged = lambda: [p for p in tmp_path.iterdir() if p.name.startswith(".run.tmp-")]  # noqa: E731
    t0 = time.monotonic()
    # the snapshot figures are written before the animation: then frames are being drawn
    while not (staged() and (staged()[0] / "controls.png").exists()):
        assert proc.poll() is None and time.monotonic() - t0 < 120, proc.communicate()[1][-2000:]
        time.sleep(0.05)
    time.sleep(0.5)
    assert proc.poll() is None  # 400 frames take longer than that
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM and "Traceback" not in err, err
    assert list(tmp_path.iterdir()) == []


def test_a_write_failing_before_its_first_frame_raises_its_own_error(tmp_path):
    with pytest.raises(RuntimeError, match="drawing failed"):  # not the writer's "no frames"
        anim.write(_scene(fail_at=0), tmp_path / "a.gif", dpi=20, quiet=True)
    assert list(tmp_path.iterdir()) == []
