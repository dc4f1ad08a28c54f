"""GIF frame rate: whole-centisecond delays that play the asked rate on average.

Each GIF is a real one, rendered from a real simulation and read back with Pillow.
"""

from __future__ import annotations

import logging
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import swarmsim
from swarmsim.render.video import GIF_MAX_FPS, gif_delays, gif_frame_rate, write_video


@pytest.fixture(scope="module")
def recording() -> swarmsim.Recording:
    dom = swarmsim.Domain([(0, 0), (10, 0), (10, 10), (0, 10)], [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    inst = swarmsim.Instance(dom, [(1, 1), (9, 1), (9, 9), (1, 9)], awake=(0,), radius=0.2)
    sched = swarmsim.plan(inst, method="greedy")
    swarmsim.verify(sched, inst)
    return swarmsim.simulate(inst, sched)


def durations_ms(path: Path) -> list[int]:
    """Every frame's delay as Pillow reads it back, in milliseconds."""
    out = []
    with Image.open(path) as im:
        for k in range(getattr(im, "n_frames", 1)):
            im.seek(k)
            out.append(int(im.info["duration"]))
    return out


@pytest.mark.parametrize("fps", [30, 25, 24, 12])
def test_gif_plays_the_asked_rate(tmp_path: Path, recording: swarmsim.Recording, fps: int) -> None:
    out = tmp_path / "run.gif"
    span = float(recording.times[-1] - recording.times[0])
    # About 3 s of video: E = 300 cs, so the mean rate is within 1 / 600 of fps.
    info = write_video(
        recording, out, fps=fps, size=(48, 48), speedup=span / 3, progress=False, hold=0
    )
    ms = durations_ms(out)
    assert len(ms) == info["frames"] >= 3 * fps
    assert info["fps"] == info["requested_fps"] == fps
    mean_fps = len(ms) / (sum(ms) / 1000)
    assert abs(mean_fps / fps - 1) < 0.01
    assert abs(mean_fps / fps - 1) <= 1 / (2 * sum(ms) / 10)
    # Frame k starts within half a centisecond of k / fps, with delays of the two whole
    # numbers of centiseconds around 100 / fps.
    starts = np.concatenate([[0], np.cumsum(ms)[:-1]])
    assert np.max(np.abs(starts - 1000 * np.arange(len(ms)) / fps)) <= 5 + 1e-9
    assert set(ms) <= {10 * math.floor(100 / fps), 10 * math.ceil(100 / fps)}
    assert info["frame_delays_cs"] == sorted({d // 10 for d in ms})
    assert info["duration"] == pytest.approx(sum(ms) / 1000)


def test_hold_extends_the_last_frame_only(tmp_path: Path, recording: swarmsim.Recording) -> None:
    out = tmp_path / "run.gif"
    span = float(recording.times[-1] - recording.times[0])
    info = write_video(recording, out, fps=30, size=(48, 48), speedup=span, progress=False)
    ms = durations_ms(out)
    expected = (10 * gif_delays(len(ms), 30)).tolist()
    assert ms[:-1] == expected[:-1]
    assert ms[-1] == expected[-1] + 1000  # hold=1 s by default
    assert info["duration"] == pytest.approx(sum(ms) / 1000)


@pytest.mark.parametrize("fps", [60, 100, 240])
def test_faster_than_50_fps_is_50_said_in_the_info_and_the_log(
    tmp_path: Path, recording: swarmsim.Recording, fps: int, caplog: pytest.LogCaptureFixture
) -> None:
    out = tmp_path / "run.gif"
    span = float(recording.times[-1] - recording.times[0])
    with caplog.at_level(logging.WARNING, logger="swarmsim.render.video"):
        info = write_video(
            recording, out, fps=fps, size=(48, 48), speedup=span, progress=False, hold=0
        )
    ms = durations_ms(out)
    # 2 cs is the shortest delay browsers play as written (they slow 0 and 1 cs to 10 cs).
    assert set(ms) == {20}
    assert info["fps"] == GIF_MAX_FPS == 50 and info["requested_fps"] == fps
    assert len(ms) / (sum(ms) / 1000) == pytest.approx(50, rel=1e-12)
    assert f"cannot play {fps} fps" in caplog.text and "writing 50 fps" in caplog.text


def test_delays_are_error_diffusion_of_the_exact_times() -> None:
    for fps in (30, 29.97, 25, 24, 12, 7.5, 1, 50, 0.5):
        n = 1000
        d = gif_delays(n, fps)
        # Independent: the frame boundaries are the exact times rounded (half up) to
        # centiseconds, in rational arithmetic.
        q = Fraction(str(fps))
        edges = [math.floor(Fraction(100 * k) / q + Fraction(1, 2)) for k in range(n + 1)]
        assert d.tolist() == np.diff(edges).tolist()
        assert d.min() >= 2
    assert gif_frame_rate(30) == 30 and gif_frame_rate(50) == 50 and gif_frame_rate(51) == 50
    assert gif_frame_rate(1e-6) == pytest.approx(100 / 0xFFFF)
    assert set(gif_delays(100, gif_frame_rate(1e-6)).tolist()) == {0xFFFF}
