"""Rendering: frames, videos (MP4, GIF), the plan picture and the wake-time plot."""

from __future__ import annotations

import json
import logging
import subprocess
import sys
import types
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from PIL import Image

from swarmsim.geometry.domain import Domain
from swarmsim.io import OutputError
from swarmsim.render import RenderError, options_from_table, parse_size
from swarmsim.render.frames import COLOURS, FrameRenderer, ramp
from swarmsim.render.plots import makespan_range_png, plan_png, wake_depths, wake_times_png
from swarmsim.render.video import video_times, write_video
from swarmsim.schedule import Leg, Route, Schedule
from swarmsim.simulation.recording import Recording, RecordingError

# -- hand-built recordings -------------------------------------------------------------


def _schedule(robots, steiner, wake, woken_by, routes, radius=0.3) -> Schedule:
    robots = np.asarray(robots, dtype=np.float64)
    steiner = np.asarray(steiner, dtype=bool)
    wake = np.asarray(wake, dtype=np.float64)
    return Schedule(
        planner="hand",
        metric="geodesic",
        robots=robots,
        steiner=steiner,
        awake=(0,),
        radius=radius,
        speed=1.0,
        wake_time=wake,
        woken_by=tuple(woken_by),
        routes=tuple(routes),
        makespan=float(wake[~steiner].max()),
        makespan_all=float(wake.max()),
    )


def tiny(
    *, outer=((0, 0), (10, 0), (10, 10), (0, 10)), steiner=False, radius=0.3, settings=None
) -> Recording:
    """Two robots in a 10 x 10 square with one hole; robot 1 wakes at t = 1.

    Robot 0 (awake) moves from (1.5, 8.5) towards robot 1 at (8.5, 8.5), which never moves.
    The hole is the square (4, 2)-(6, 4).
    """
    dom = Domain(outer, [[(4, 2), (6, 2), (6, 4), (4, 4)]])
    p0, p1 = np.array([1.5, 8.5]), np.array([8.5, 8.5])
    times = np.linspace(0.0, 2.0, 21)
    x0 = p0[0] + np.minimum(times, 1.0) * 6.4
    pos = np.zeros((len(times), 2, 2))
    pos[:, 0, 0] = x0
    pos[:, 0, 1] = p0[1]
    pos[:, 1] = p1
    sched = _schedule(
        [p0, p1],
        [False, steiner],
        [0.0, 1.0],
        [None, 0],
        [Route(0, (Leg(1, np.array([p0, [7.9, 8.5]])),))],
        radius=radius,
    )
    return Recording(
        times=times,
        positions=pos,
        wake_time=np.array([0.0, 1.0]),
        woken_by=np.array([-1, 0]),
        trigger=np.array([0, 1], dtype=np.int8),
        stuck=np.zeros(2, dtype=bool),
        schedule=sched,
        domain=dom,
        settings={"radius": radius, "frame_rate": 10} if settings is None else settings,
    )


def synthetic(n: int = 40, frames: int = 30, seed: int = 0) -> Recording:
    """``n`` robots in a square, woken one after another, moving after they wake."""
    rng = np.random.default_rng(seed)
    dom = Domain([(0, 0), (20, 0), (20, 20), (0, 20)], [[(8, 8), (12, 8), (12, 12), (8, 12)]])
    start = rng.uniform(1, 7, (n, 2))
    wake = np.sort(rng.uniform(0, 10, n))
    wake[0] = 0.0
    times = np.linspace(0, 12, frames)
    vel = rng.normal(0, 0.4, (n, 2))
    dt = np.clip(times[:, None] - wake[None, :], 0, None)
    pos = start[None] + vel[None] * dt[..., None]
    steiner = np.zeros(n, bool)
    steiner[-5:] = True
    routes = [Route(i, (Leg(i + 1, [start[i], start[i + 1]]),)) for i in range(n - 1)]
    sched = _schedule(start, steiner, wake, [None, *range(n - 1)], routes, radius=0.15)
    return Recording(
        times=times,
        positions=pos,
        wake_time=wake,
        woken_by=np.array([-1, *range(n - 1)]),
        trigger=np.ones(n, np.int8),
        stuck=np.zeros(n, bool),
        schedule=sched,
        domain=dom,
        settings={"radius": 0.15},
    )


def _pixel(fr: FrameRenderer, frame: np.ndarray, xy) -> np.ndarray:
    px = fr.layout.to_px(np.asarray(xy, dtype=np.float64))
    return frame[int(px[1]), int(px[0])].astype(int)


def _lum(rgb) -> float:
    r, g, b = (float(c) for c in rgb)
    return 0.299 * r + 0.587 * g + 0.114 * b


def _saturation(rgb) -> int:
    return int(max(rgb)) - int(min(rgb))


# -- frames ------------------------------------------------------------------------------


def test_frame_shape_and_dtype() -> None:
    fr = FrameRenderer(tiny(), size=(320, 240))
    f = fr.frame(0)
    assert f.shape == (240, 320, 3)
    assert f.dtype == np.uint8
    assert fr.frame(-1).shape == (240, 320, 3)
    assert fr.frame_at(0.55).shape == (240, 320, 3)
    with pytest.raises(IndexError):
        fr.frame(21)


def test_robot_pixel_changes_colour_when_it_wakes() -> None:
    rec = tiny()
    fr = FrameRenderer(rec, size=(200, 200), paths=False)
    before = _pixel(fr, fr.frame_at(0.5), (8.5, 8.5))
    after = _pixel(fr, fr.frame_at(1.5), (8.5, 8.5))
    assert tuple(before) == COLOURS["sleep"]  # grey while asleep
    assert _saturation(after) > 100  # coloured once awake
    # ... by its wake time: 1 is the top of the scale, the ramp's last colour.
    assert np.abs(after - ramp(1.0).astype(int)).max() <= 2
    # Robot 0, awake from the start, has the ramp's first colour at its centre.
    assert np.abs(_pixel(fr, fr.frame(0), (1.5, 8.5)) - ramp(0.0).astype(int)).max() <= 2


def test_domain_is_drawn() -> None:
    fr = FrameRenderer(tiny(), size=(200, 200), paths=False)
    f = fr.frame(0)
    hole = _pixel(fr, f, (5, 3))
    free = _pixel(fr, f, (2, 2))
    assert _lum(hole) < 100
    assert _lum(free) > 230
    assert tuple(free) == COLOURS["free"]
    # The outer wall is a dark line between the free space and the margin.
    px = fr.layout.to_px(np.array([0.0, 5.0]))
    row = f[int(px[1]), :, :].astype(int)
    assert min(_lum(c) for c in row[max(0, int(px[0]) - 2) : int(px[0]) + 3]) < 80


def test_aspect_ratio_kept_with_margins() -> None:
    rec = tiny(outer=((0, 0), (20, 0), (20, 10), (0, 10)))
    fr = FrameRenderer(rec, size=(300, 300), paths=False, label=False)
    f = fr.frame(0).astype(int)
    free = np.all(f == np.array(COLOURS["free"]), axis=-1)
    rows = np.flatnonzero(free.any(axis=1))
    cols = np.flatnonzero(free.any(axis=0))
    h = rows[-1] - rows[0] + 1
    w = cols[-1] - cols[0] + 1
    assert abs(w / h - 2.0) < 0.08
    # Margins above and below the 2:1 domain: whole rows of the margin colour.
    margin = np.all(f == np.array(COLOURS["outside"]), axis=-1)
    assert margin[: rows[0] - 3].all() and margin[rows[-1] + 4 :].all()
    assert rows[0] > 50 and 300 - rows[-1] > 50


def test_steiner_robots_look_different() -> None:
    a = FrameRenderer(tiny(steiner=False, radius=1.0), size=(200, 200), paths=False)
    b = FrameRenderer(tiny(steiner=True, radius=1.0), size=(200, 200), paths=False)
    fa, fb = a.frame(0), b.frame(0)
    px = a.layout.to_px(np.array([8.5, 8.5])).astype(int)
    x, y = px
    pa = fa[y - 12 : y + 13, x - 12 : x + 13].astype(int)
    pb = fb[y - 12 : y + 13, x - 12 : x + 13].astype(int)
    assert np.abs(pa - pb).max() > 40  # disc vs diamond
    # A diamond leaves the corners of its bounding box that a disc of its area covers.
    assert np.abs(pa - pb).sum() > 2000


def test_radius_from_settings_else_schedule_and_never_tiny() -> None:
    big = FrameRenderer(tiny(radius=0.3, settings={"radius": 1.0}), size=(200, 200))
    assert big.radius_px == pytest.approx(1.0 * big.layout.scale)
    fallback = FrameRenderer(tiny(radius=0.5, settings={}), size=(200, 200))
    assert fallback.radius_px == pytest.approx(0.5 * fallback.layout.scale)
    points = FrameRenderer(tiny(radius=0.0, settings={"radius": 0.0}), size=(200, 200))
    assert points.radius_px == 2.0


def test_frames_stream_and_change_over_time() -> None:
    rec = tiny()
    fr = FrameRenderer(rec, size=(160, 160))
    it = fr.frames()
    assert isinstance(it, types.GeneratorType)
    frames = [f.copy() for f in it]
    assert len(frames) == rec.n_frames == len(fr)
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).sum() > 0
    # The clock label in the band changes too.
    band = fr.layout.band
    assert not np.array_equal(frames[0][:band], frames[5][:band])
    # Rendering the same frame twice gives the same picture (nothing leaks between frames).
    assert np.array_equal(fr.frame(3), fr.frame(3))
    again = [fr.frame(k) for k in (7, 3)][1]
    assert np.array_equal(again, frames[3])


def test_many_robots_and_strays_do_not_break() -> None:
    rec = synthetic(n=60, frames=12)
    pos = np.array(rec.positions)
    pos[:, 3] += 1000.0  # a robot far outside the domain: clamped to the frame
    stray = Recording(
        times=rec.times,
        positions=pos,
        wake_time=rec.wake_time,
        woken_by=rec.woken_by,
        trigger=rec.trigger,
        stuck=rec.stuck,
        schedule=rec.schedule,
        domain=rec.domain,
        settings=rec.settings,
    )
    fr = FrameRenderer(stray, size=(96, 64))
    for f in fr.frames():
        assert f.shape == (64, 96, 3)


def test_parse_size_and_render_table() -> None:
    assert parse_size("640x480") == (640, 480)
    assert parse_size([800, 600]) == (800, 600)
    for bad in (0, (0, 0), (800, 0), "800", "axb", (800.0, 600.0), (10, 10), (1, 2, 3)):
        with pytest.raises(RenderError):
            parse_size(bad)
    assert options_from_table({"size": "320x240", "fps": 24, "speedup": 2}) == {
        "size": (320, 240),
        "fps": 24.0,
        "speedup": 2.0,
    }
    with pytest.raises(RenderError, match=r"render\.szie.*'size'"):
        options_from_table({"szie": [1, 2]})
    with pytest.raises(RenderError, match=r"render\.fps"):
        options_from_table({"fps": 0})


def test_corrupt_recordings_are_refused() -> None:
    rec = tiny()
    pos = np.array(rec.positions)
    pos[4, 1, 0] = np.nan
    bad = Recording(
        times=rec.times,
        positions=pos,
        wake_time=rec.wake_time,
        woken_by=rec.woken_by,
        trigger=rec.trigger,
        stuck=rec.stuck,
        schedule=rec.schedule,
        domain=rec.domain,
        settings=rec.settings,
    )
    with pytest.raises(RenderError, match="robot 1 in frame 4"):
        FrameRenderer(bad)
    times = np.array(rec.times)[::-1]
    backwards = Recording(
        times=times,
        positions=rec.positions,
        wake_time=rec.wake_time,
        woken_by=rec.woken_by,
        trigger=rec.trigger,
        stuck=rec.stuck,
        schedule=rec.schedule,
        domain=rec.domain,
        settings=rec.settings,
    )
    with pytest.raises(RenderError, match="decrease"):
        FrameRenderer(backwards)
    with pytest.raises(RenderError, match="Recording"):
        FrameRenderer("not a recording")  # type: ignore[arg-type]


# -- videos ------------------------------------------------------------------------------


def test_video_times_cover_the_run() -> None:
    ts, speed = video_times(np.linspace(0, 20, 50), fps=10, speedup=None)
    assert speed == pytest.approx(2.0)  # the whole run in about 10 s
    assert ts[0] == 0 and ts[-1] == 20 and len(ts) == 101
    assert np.all(np.diff(ts) > 0)
    ts, _ = video_times(np.linspace(0, 1, 5), fps=4, speedup=0.3)
    assert ts[-1] == 1.0 and len(ts) == 15


def test_gif_reads_back(tmp_path: Path) -> None:
    rec = synthetic()
    out = tmp_path / "run.gif"
    info = write_video(rec, out, fps=30, size=(120, 90), speedup=2.0, progress=False)
    assert info["format"] == "gif"
    assert info["fps"] == 30 and info["frame_delays_cs"] == [3, 4]  # tests/test_gif_rate.py
    frames = iio.imread(out, index=None)
    assert frames.shape == (info["frames"], 90, 120, 3)
    assert info["frames"] == len(video_times(rec.times, 30, 2.0)[0])
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).sum() > 1000
    with Image.open(out) as im:
        durations = []
        for k in range(getattr(im, "n_frames", 1)):
            im.seek(k)
            durations.append(im.info["duration"])
    assert set(durations[:-1]) == {30, 40}
    assert durations[-1] - 1000 in (30, 40)  # the last picture held for 1 s
    # The GIF's colours stay close to the rendered frames (a 256-colour palette).
    # ... at every frame: the delta frames (changed box, unchanged pixels transparent)
    # composite back to the rendered pictures.
    fr = FrameRenderer(rec, (120, 90), trail_time=0.3 * 2.0, flash_time=0.4 * 2.0)
    ts = video_times(rec.times, 30, 2.0)[0]
    for k in (0, len(ts) // 3, len(ts) // 2, len(ts) - 1):
        ref = fr.frame_at(ts[k]).astype(int)
        assert np.abs(frames[k].astype(int) - ref).mean() < 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.gif"]


def test_mp4_reads_back(tmp_path: Path) -> None:
    rec = synthetic()
    out = tmp_path / "run.mp4"
    info = write_video(rec, out, fps=12, size=(128, 96), progress=False, hold=0.5)
    assert info["format"] == "mp4" and info["fps"] == 12
    n_main = len(video_times(rec.times, 12, None)[0])
    assert info["frames"] == n_main + 6
    frames = [f for f in iio.imiter(out, plugin="FFMPEG")]
    assert len(frames) == info["frames"]
    assert frames[0].shape == (96, 128, 3)
    assert np.abs(frames[0].astype(int) - frames[n_main - 1].astype(int)).mean() > 0.5
    assert np.array_equal(frames[-1], frames[-2])  # the hold repeats the last picture
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mp4"]


def test_mp4_odd_size_rounded_up(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    out = tmp_path / "odd.MP4"
    with caplog.at_level(logging.WARNING, logger="swarmsim.render.video"):
        info = write_video(tiny(), out, fps=10, size=(101, 75), progress=False, hold=0)
    assert info["size"] == [102, 76]
    assert "rounded up" in caplog.text
    first = next(iter(iio.imiter(out, plugin="FFMPEG")))
    assert first.shape == (76, 102, 3)


def test_video_from_a_saved_recording(tmp_path: Path) -> None:
    path = tmp_path / "rec.npz"
    tiny().save(path)
    info = write_video(path, tmp_path / "v.gif", fps=10, size=(64, 64), progress=False)
    assert info["frames"] == 101  # 2 time units shown in 10 s at 10 fps, both ends
    assert info["speedup"] == pytest.approx(0.2)


def test_single_frame_recording_and_quiet_progress(tmp_path: Path, capfd) -> None:
    rec = tiny()
    one = Recording(
        times=rec.times[:1],
        positions=rec.positions[:1],
        wake_time=rec.wake_time,
        woken_by=rec.woken_by,
        trigger=rec.trigger,
        stuck=rec.stuck,
        schedule=rec.schedule,
        domain=rec.domain,
        settings=rec.settings,
    )
    # progress=True, but stderr is not a terminal here: no bar.
    gif = write_video(one, tmp_path / "one.gif", size=(64, 64), progress=True)
    mp4 = write_video(one, tmp_path / "one.mp4", fps=10, size=(64, 64), progress=True)
    assert gif["frames"] == 1 and mp4["frames"] == 1 + 10
    assert len(iio.imread(tmp_path / "one.gif", index=None)) == 1
    assert sum(1 for _ in iio.imiter(tmp_path / "one.mp4", plugin="FFMPEG")) == 11
    assert capfd.readouterr().err == ""


def _listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


@pytest.mark.parametrize(
    ("name", "kwargs", "error", "match"),
    [
        ("missing/run.mp4", {}, OutputError, "does not exist"),
        ("missing/run.gif", {}, OutputError, "does not exist"),
        ("run.avi", {}, RenderError, "unknown output type"),
        ("run", {}, RenderError, "unknown output type"),
        ("run.mp4", {"size": (0, 0)}, RenderError, "too small"),
        ("run.gif", {"size": "0x100"}, RenderError, "too small"),
        ("run.mp4", {"fps": 0}, RenderError, "fps"),
        ("run.gif", {"speedup": -1}, RenderError, "speedup"),
    ],
)
def test_bad_video_arguments(tmp_path: Path, name, kwargs, error, match) -> None:
    before = _listing(tmp_path)
    with pytest.raises(error, match=match):
        write_video(tiny(), tmp_path / name, progress=False, **kwargs)
    assert _listing(tmp_path) == before


def test_corrupt_recording_file_leaves_nothing(tmp_path: Path) -> None:
    bad = tmp_path / "rec.npz"
    bad.write_bytes(b"this is not an npz archive")
    with pytest.raises(RecordingError):
        write_video(bad, tmp_path / "out.mp4", progress=False)
    assert _listing(tmp_path) == ["rec.npz"]


@pytest.mark.parametrize("ext", ["mp4", "gif"])
def test_crash_mid_render_leaves_nothing(tmp_path: Path, monkeypatch, ext) -> None:
    calls = {"n": 0}
    original = FrameRenderer._render

    def flaky(self, t, pos):
        calls["n"] += 1
        if calls["n"] > 8:
            raise RuntimeError("boom")
        return original(self, t, pos)

    monkeypatch.setattr(FrameRenderer, "_render", flaky)
    with pytest.raises(RuntimeError, match="boom"):
        write_video(tiny(), tmp_path / f"out.{ext}", fps=10, size=(64, 64), progress=False)
    assert _listing(tmp_path) == []


def test_existing_file_survives_a_failed_render(tmp_path: Path, monkeypatch) -> None:
    out = tmp_path / "out.gif"
    out.write_bytes(b"old")

    def broken(self, t, pos):
        raise KeyboardInterrupt

    monkeypatch.setattr(FrameRenderer, "_render", broken)
    with pytest.raises(KeyboardInterrupt):
        write_video(tiny(), out, size=(64, 64), progress=False)
    assert out.read_bytes() == b"old"
    assert _listing(tmp_path) == ["out.gif"]


# -- pictures ----------------------------------------------------------------------------


def test_plan_png(tmp_path: Path) -> None:
    rec = synthetic(n=12)
    sched = rec.schedule
    assert list(wake_depths(sched)) == list(range(12))
    edges = [[i, (i + 5) % 12] for i in range(12)]
    out = tmp_path / "plan.png"
    info = plan_png(sched, rec.domain, out, spanner_edges=edges, size=(300, 200))
    assert info["depth"] == 11
    with Image.open(out) as im:
        assert im.size == (300, 200) and im.format == "PNG"
        pic = np.asarray(im.convert("RGB")).astype(int)
    # The wake tree's colours are in it: the ramp's hues, not only greys.
    sat = pic.max(axis=-1) - pic.min(axis=-1)
    assert (sat > 80).sum() > 50
    with pytest.raises(RenderError, match="spanner_edges"):
        plan_png(sched, rec.domain, tmp_path / "p2.png", spanner_edges=[[0, 99]])
    with pytest.raises(RenderError, match="unknown output type"):
        plan_png(sched, rec.domain, tmp_path / "plan.jpg")
    with pytest.raises(OutputError):
        plan_png(sched, rec.domain, tmp_path / "nope" / "plan.png")
    assert _listing(tmp_path) == ["plan.png"]


def test_wake_times_png_from_recording_and_report(tmp_path: Path) -> None:
    rec = tiny()
    info = wake_times_png(rec, tmp_path / "a.png")
    assert info == {"path": str(tmp_path / "a.png"), "robots": 2, "never_woken": 0, "late": 0}
    report = {
        "planned_makespan": 3.0,
        "executed_makespan": None,
        "robots": [
            {"index": 0, "steiner": False, "planned": 0.0, "executed": 0.0},
            {"index": 1, "steiner": False, "planned": 2.0, "executed": 2.5},
            {"index": 2, "steiner": True, "planned": 3.0, "executed": None},
        ],
    }
    report = json.loads(json.dumps(report))  # as read back from a Report JSON file
    info = wake_times_png(report, tmp_path / "b.png", size=(400, 300))
    assert info["never_woken"] == 1 and info["late"] == 1
    with Image.open(tmp_path / "b.png") as im:
        assert im.size == (400, 300)
    with pytest.raises(RenderError, match=r"robots\[0\]"):
        wake_times_png({"robots": [{"planned": 1.0}]}, tmp_path / "c.png")
    with pytest.raises(RenderError, match="Report"):
        wake_times_png([1, 2, 3], tmp_path / "c.png")  # type: ignore[arg-type]
    assert _listing(tmp_path) == ["a.png", "b.png"]


def test_makespan_range_png_size_and_refusals(tmp_path: Path) -> None:
    ranges = [0.2, 1.0, 5.0, 60.0]
    info = makespan_range_png(
        ranges,
        {"greedy": [9.0, 8.0, 4.0, 2.0], "cfa": [12.0, 9.0, 1.0, 0.0]},
        tmp_path / "r.png",
        references={"greedy, contact": 9.0},
        reference_of={"greedy, contact": "greedy"},
        marks={"2r": 0.2},
        size=(500, 320),
    )
    assert info == {"path": str(tmp_path / "r.png"), "lines": 2}
    with Image.open(tmp_path / "r.png") as im:
        assert im.size == (500, 320)
    with pytest.raises(RenderError, match="'cfa' has 3 values for 4 ranges"):
        makespan_range_png(ranges, {"cfa": [1.0, 2.0, 3.0]}, tmp_path / "s.png")
    with pytest.raises(RenderError, match="ranges must be finite numbers > 0"):
        makespan_range_png([0.0, 1.0], {"cfa": [1.0, 2.0]}, tmp_path / "s.png")
    assert _listing(tmp_path) == ["r.png"]


# -- boundaries ----------------------------------------------------------------------------


def test_only_render_imports_image_libraries() -> None:
    code = (
        "import sys, swarmsim, swarmsim.cli, swarmsim.report, swarmsim.simulation.recording\n"
        "import swarmsim.render\n"
        "try:\n    import swarmsim.simulation.run\nexcept ImportError:\n    pass\n"
        "bad = [m for m in ('PIL', 'imageio', 'imageio_ffmpeg', 'matplotlib') "
        "if m in sys.modules]\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_render_helpers_live_in_their_own_modules() -> None:
    import ast

    import swarmsim.errors as errors
    import swarmsim.render as render
    from swarmsim.render import options, outputs

    assert render.RenderError is errors.RenderError
    assert render.parse_size is options.parse_size
    assert render.options_from_table is options.options_from_table
    assert render.check_output is outputs.check_output
    # No module of the package imports back from the package's __init__.
    folder = Path(render.__file__).parent
    back = []
    for path in sorted(folder.glob("*.py")):
        if path.name == "__init__.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module == "swarmsim.render":
                back.append(path.name)
            if isinstance(node, ast.Import) and any(
                a.name == "swarmsim.render" for a in node.names
            ):
                back.append(path.name)
    assert back == []
    assert {p.name for p in folder.glob("*.py")} >= {"options.py", "outputs.py"}


def test_check_output_checks_extension_and_folder(tmp_path: Path) -> None:
    from swarmsim.render import check_output

    assert check_output(tmp_path / "a.PNG", (".png",)) == tmp_path / "a.PNG"
    with pytest.raises(RenderError, match=r"unknown output type \(\.jpg\); use one of \.png"):
        check_output(tmp_path / "a.jpg", (".png",))
    with pytest.raises(RenderError, match="no extension"):
        check_output(tmp_path / "a", (".png",))
    with pytest.raises(OutputError, match="does not exist"):
        check_output(tmp_path / "missing" / "a.png", (".png",))
    (tmp_path / "d.png").mkdir()
    with pytest.raises(OutputError, match="is a folder"):
        check_output(tmp_path / "d.png", (".png",))
    assert _listing(tmp_path) == ["d.png"]


def test_renders_a_real_simulation(tmp_path: Path) -> None:
    run = pytest.importorskip("swarmsim.simulation.run")
    import swarmsim

    sc = swarmsim.load_scenario(Path(__file__).parent.parent / "scenarios" / "office.toml")
    inst = sc.instance.replace(radius=0.25)
    rec = run.simulate(inst, swarmsim.plan(inst, method="greedy"))
    info = write_video(rec, tmp_path / "office.gif", fps=10, size=(160, 120), progress=False)
    frames = iio.imread(tmp_path / "office.gif", index=None)
    assert len(frames) == info["frames"]
    # Every robot ends awake: no grey disc centre is left in the last frame.
    fr = FrameRenderer(rec, (400, 300))
    last = fr.frame(-1)
    for xy in rec.positions[-1]:
        assert tuple(_pixel(fr, last, xy)) != COLOURS["sleep"]
    wake_times_png(rec.report(), tmp_path / "wake.png")
    plan_png(rec.schedule, rec.domain, tmp_path / "plan.png")
