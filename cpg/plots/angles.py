"""Figures of the spike-to-angle stage: filter design, network angles, wiring, walking GIF."""

from __future__ import annotations

from functools import partial
import shutil
import subprocess
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cpg.plots.save import save_figure  # noqa: E402


_save = partial(save_figure, dpi=110, crop=True)


def plot_filter_design(t, signal, freqs, psd, fc1_suggested, angles: dict, window, path) -> None:
    """Figures 30-34: difference signal, its PSD, filtered angle without / with A, B."""
    fig, ax = plt.subplots(3, 1, figsize=(9, 8))
    sel = (t >= window[0]) & (t < window[1])
    ax[0].vlines(t[sel][signal[sel] != 0], 0, signal[sel][signal[sel] != 0], lw=0.6)
    ax[0].set(ylabel="CPG1 - CPG2", title="1.5 Hz half-centre difference signal (table07)")
    band = freqs <= 60
    ax[1].semilogy(freqs[band], psd[band])
    ax[1].axvline(fc1_suggested, color="C3", ls="--", label=f"suggested fc1 = {fc1_suggested:.1f} Hz")
    ax[1].axvline(15, color="k", ls=":", label="thesis fc1 = 15 Hz")
    ax[1].set(xlabel="frequency (Hz)", ylabel="PSD", title="Power spectral density")
    ax[1].legend()
    for label, angle in angles.items():
        ax[2].plot(t[sel], angle[sel], label=label)
    ax[2].set(xlabel="time (s)", ylabel="angle (deg)", title="Filtered and scaled (fc1 15 Hz, fc2 1 Hz)")
    ax[2].legend()
    fig.tight_layout()
    _save(fig, path)


def plot_network_angles(run, names, window, title, path) -> None:
    """Spike raster of every neuron over the hip and knee angles of both legs."""
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True, gridspec_kw={"height_ratios": [2, 1, 1]})
    sel = (run.t >= window[0]) & (run.t < window[1])
    steps, neurons = run.result.spikes()
    ts = steps * (run.t[1] - run.t[0])
    keep = (ts >= window[0]) & (ts < window[1])
    ax[0].scatter(ts[keep], neurons[keep], s=2, marker="|", color="k")
    ax[0].set(yticks=range(len(names)), yticklabels=names, title=title)
    for leg, ls in (("left", "-"), ("right", "--")):
        ax[1].plot(run.t[sel], run.angles[f"{leg}_hip"][sel], ls, label=f"{leg} hip")
        ax[2].plot(run.t[sel], run.angles[f"{leg}_knee"][sel], ls, label=f"{leg} knee")
    ax[1].set(ylabel="hip (deg)")
    ax[2].set(ylabel="knee (deg)", xlabel="time (s)")
    for a in ax[1:]:
        a.legend(loc="upper right")
        a.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, path)


def plot_wiring(topology, path, labels: dict | None = None) -> None:
    """Generated wiring diagram: oscillators on top, motor neurons below, inhibitory arrows."""
    net = topology.network
    osc = [n for n in net.names if n.startswith("CPG")]
    motor = [n for n in net.names if n not in osc]
    pos = {n: (i - (len(osc) - 1) / 2, 1.0) for i, n in enumerate(osc)}
    pos |= {n: ((i - (len(motor) - 1) / 2) * 0.8, 0.0) for i, n in enumerate(motor)}
    fig, ax = plt.subplots(figsize=(max(6, len(motor) * 0.9), 3.6))
    for c in net.connections:
        (x0, y0), (x1, y1) = pos[c.source], pos[c.target]
        bend = 0.25 if y0 == y1 else 0.0
        ax.annotate("", (x1, y1), (x0, y0), arrowprops=dict(
            arrowstyle="-[", color="C3" if abs(c.weight) > 2**31 / 8 else "C0", lw=1.0,
            connectionstyle=f"arc3,rad={bend}", shrinkA=12, shrinkB=12))
        name = (labels or {}).get(c.weight, f"{c.weight:.3g}")
        ax.text((x0 + x1) / 2, (y0 + y1) / 2 + bend * 0.6, name, fontsize=6, ha="center", color="0.3")
    for n, (x, y) in pos.items():
        ax.add_patch(plt.Circle((x, y), 0.14, color="gold" if y else "white", ec="k", zorder=3))
        ax.text(x, y, n, ha="center", va="center", fontsize=7, zorder=4)
    ax.set_xlim(min(p[0] for p in pos.values()) - 0.5, max(p[0] for p in pos.values()) + 0.5)
    ax.set_ylim(-0.5, 1.5)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(f"{net.name}: inhibitory links (red: |w| > 2^28)", fontsize=9)
    _save(fig, path)


def plot_application(results: dict, path) -> None:
    """Figures 71-76: hip and knee of both legs for each frequency (two periods)."""
    freqs = sorted(results)
    fig, ax = plt.subplots(len(freqs), 2, figsize=(10, 2.0 * len(freqs)), squeeze=False)
    for r, f in enumerate(freqs):
        t, a = results[f]
        for c, joint in enumerate(("hip", "knee")):
            ax[r, c].plot(t, a[f"left_{joint}"], label="left")
            ax[r, c].plot(t, a[f"right_{joint}"], "--", label="right")
            ax[r, c].set_ylabel(f"{f:g} Hz\n{joint} (deg)")
    ax[0, 0].legend(loc="upper right")
    ax[-1, 0].set_xlabel("time (s)")
    ax[-1, 1].set_xlabel("time (s)")
    fig.tight_layout()
    _save(fig, path)


def animation_frames(t, max_fps: float | None = None) -> tuple[np.ndarray, float]:
    """Indices of the samples to show and the frame rate that plays them at real time.

    Samples ``dt`` apart play at 1/dt frames/s; with ``max_fps`` below that, every k-th
    sample is shown (k = round(1 / (dt * max_fps))) at 1/(k dt) frames/s: still real time.
    GIF frame delays are whole centiseconds, so dt * k should be a multiple of 10 ms.
    """
    t = np.asarray(t, dtype=float)
    if len(t) < 2:
        return np.arange(len(t)), float(max_fps or 1.0)
    dt = float(np.median(np.diff(t)))
    step = 1 if max_fps is None else max(1, int(round(1.0 / (dt * max_fps))))
    return np.arange(0, len(t), step), 1.0 / (dt * step)


def _render_frames(fig, artists, update, frames) -> list[np.ndarray]:
    """RGBA frames of `fig`: the static figure is drawn once, then only `artists` per frame (blitting).

    A full redraw per frame (what `Animation.save` does) spent 2/3 of the Canonical stages'
    time on the same ticks, title and legend.
    """
    canvas = fig.canvas
    for artist in artists:
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    out = []
    for k in frames:
        canvas.restore_region(background)
        update(k)
        for artist in artists:
            artist.axes.draw_artist(artist)
        out.append(np.asarray(canvas.buffer_rgba()).copy())
    return out


def _write_frames(frames: list[np.ndarray], path: Path, fps: float) -> None:
    """A GIF (Pillow) or an H.264 MP4 (ffmpeg) of RGBA frames."""
    from PIL import Image

    if path.suffix.lower() == ".mp4":
        h, w = frames[0].shape[:2]
        # H.264 in yuv420p: plays in every browser; -movflags +faststart lets it start before it has loaded
        cmd = ["ffmpeg", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgba", "-s", f"{w}x{h}",
               "-r", f"{fps:g}", "-i", "-", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "28",
               "-movflags", "+faststart", str(path)]
        subprocess.run(cmd, input=b"".join(f.tobytes() for f in frames), check=True, capture_output=True)
    else:
        images = [Image.fromarray(f, "RGBA") for f in frames]
        images[0].save(path, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0)


def animate_gait(t, pose, path, title="", fps=None) -> Path:
    """Animation of the treadmill-view stick figure, at real time (``fps``: at most that many frames/s).

    The title says the speed. A ``.gif`` path also gets an ``.mp4`` beside it when
    ffmpeg is there and the MP4 is smaller (`cpg.reporting.figure` then shows the MP4);
    returns the smaller file.
    """
    path = Path(path)
    frames, frame_rate = animation_frames(t, fps)
    fig, ax = plt.subplots(figsize=(3.2, 3.6))
    ax.set(xlim=(-0.2, 0.2), ylim=(-0.02, 0.24), aspect="equal")
    ax.set_title(f"{title}\nreal time, {frame_rate:g} frames/s" if title else f"real time, {frame_rate:g} frames/s",
                 fontsize=9)
    ax.axhline(0, color="0.5", lw=1)
    left, = ax.plot([], [], "-o", color="C0", lw=2, ms=3, label="left")
    right, = ax.plot([], [], "-o", color="C1", lw=2, ms=3, label="right")
    stamp = ax.text(-0.19, 0.225, "", fontsize=7)
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()

    def draw(k):
        for line, leg in ((left, pose.left), (right, pose.right)):
            pts = leg.stick()[k]
            line.set_data(pts[:, 0], pts[:, 1])
        stamp.set_text(f"t = {t[k]:.2f} s")

    images = _render_frames(fig, (left, right, stamp), draw, frames.tolist())
    plt.close(fig)
    path.parent.mkdir(parents=True, exist_ok=True)
    _write_frames(images, path, frame_rate)
    kept = path
    if path.suffix.lower() == ".gif" and shutil.which("ffmpeg"):
        mp4 = path.with_suffix(".mp4")
        _write_frames(images, mp4, frame_rate)
        if mp4.stat().st_size < path.stat().st_size:
            kept = mp4
        else:
            mp4.unlink()
    return kept


def plot_filter_comparison(curves: dict, path) -> None:
    """Left hip and knee per frequency with each filter set (curves[label][f] = (t, angles))."""
    labels = list(curves)
    freqs = sorted(curves[labels[0]])
    fig, ax = plt.subplots(len(freqs), 2, figsize=(10, 2.0 * len(freqs)), squeeze=False)
    for r, f in enumerate(freqs):
        for c, joint in enumerate(("hip", "knee")):
            for k, label in enumerate(labels):
                t, a = curves[label][f]
                ax[r, c].plot(t, a[f"left_{joint}"], "-" if k == 0 else "--", label=f"{label} filters")
            ax[r, c].set_ylabel(f"{f:g} Hz\nleft {joint} (deg)")
    ax[0, 1].legend(loc="lower right", fontsize=7)
    ax[-1, 0].set_xlabel("time (s)")
    ax[-1, 1].set_xlabel("time (s)")
    fig.tight_layout()
    _save(fig, path)
