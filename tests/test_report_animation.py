"""Walking animations in the report play at real time, say so, and come as MP4 when that is smaller."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np

from cpg.plots.angles import animate_gait, animation_frames
from cpg.reporting import figure
from cpg.robot import Geometry, pose

TICK_S = 0.02  # the servo tick the stages animate


def gif_delays_cs(path: Path) -> list[int]:
    """Frame delays read straight from the GIF's Graphic Control Extensions (21 F9 04 ...), in 1/100 s."""
    data = path.read_bytes()
    delays, k = [], data.find(b"\x21\xf9\x04")
    while k >= 0:
        delays.append(int.from_bytes(data[k + 4:k + 6], "little"))
        k = data.find(b"\x21\xf9\x04", k + 1)
    return delays


def walk(n: int):
    t = np.arange(n) * TICK_S
    w = 2 * np.pi * 1.5 * t
    return t, pose(20 * np.sin(w), 170 - 20 * np.maximum(0, np.sin(w + 1)), 20 * np.sin(w + np.pi),
                   170 - 20 * np.maximum(0, np.sin(w + 1 + np.pi)), Geometry())


def test_frame_choice_keeps_real_time():
    t = np.arange(50) * TICK_S
    frames, fps = animation_frames(t)
    assert len(frames) == 50 and np.isclose(fps, 50.0)  # every 20 ms sample at 50 frames/s
    frames, fps = animation_frames(t, 25)
    assert len(frames) == 25 and np.isclose(fps, 25.0)  # every second sample, still 1 s of motion per second
    assert np.isclose(len(frames) / fps, len(t) * TICK_S)


def test_gif_plays_at_real_time_and_the_report_shows_the_smaller_mp4(tmp_path):
    t, legs = walk(12)
    kept = animate_gait(t, legs, tmp_path / "walk.gif", "Canonical, 1.5 Hz", fps=25)
    delays = gif_delays_cs(tmp_path / "walk.gif")
    assert delays == [4] * 6  # 6 frames of 40 ms: the 12 samples' 240 ms, not 0.8x as before
    mp4 = tmp_path / "walk.mp4"
    assert kept == mp4 and mp4.stat().st_size < (tmp_path / "walk.gif").stat().st_size
    probe = subprocess.run(["ffprobe", "-v", "error", "-select_streams", "v:0", "-count_frames", "-show_entries",
                            "stream=codec_name,pix_fmt,avg_frame_rate,nb_read_frames", "-of", "json", str(mp4)],
                           capture_output=True, text=True, check=True)
    stream = json.loads(probe.stdout)["streams"][0]
    assert (stream["codec_name"], stream["pix_fmt"], stream["avg_frame_rate"], stream["nb_read_frames"]) == \
        ("h264", "yuv420p", "25/1", "6")
    html = figure(tmp_path / "walk.gif", "one period")
    assert '<video controls loop muted autoplay playsinline' in html and 'src="' + mp4.as_posix() + '"' in html
    mp4.unlink()  # without an MP4 the GIF is shown
    assert '<img src="' + (tmp_path / "walk.gif").as_posix() + '"' in figure(tmp_path / "walk.gif", "one period")


def test_blitted_frames_equal_full_redraws():
    """Each frame (static figure drawn once, the stick figure and time stamp per frame) is the full figure's pixels."""
    import matplotlib.pyplot as plt

    from cpg.plots.angles import _render_frames

    t, legs = walk(6)
    fig, ax = plt.subplots(figsize=(3.2, 3.6))
    ax.set(xlim=(-0.2, 0.2), ylim=(-0.02, 0.24), aspect="equal")
    ax.axhline(0, color="0.5", lw=1)
    line, = ax.plot([], [], "-o", lw=2, ms=3)
    stamp = ax.text(-0.19, 0.225, "", fontsize=7)

    def draw(k):
        pts = legs.left.stick()[k]
        line.set_data(pts[:, 0], pts[:, 1])
        stamp.set_text(f"t = {t[k]:.2f} s")

    frames = _render_frames(fig, (line, stamp), draw, [0, 3, 5])
    for artist in (line, stamp):
        artist.set_animated(False)
    for k, frame in zip([0, 3, 5], frames):
        draw(k)
        fig.canvas.draw()
        np.testing.assert_array_equal(frame, np.asarray(fig.canvas.buffer_rgba()))
    assert not np.array_equal(frames[0], frames[1])  # the figure moved
    plt.close(fig)
