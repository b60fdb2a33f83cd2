"""Offscreen GIFs of a physics run (MUJOCO_GL=egl by default, see `cpg.physics`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cpg.errors import UserError

from .simulate import Simulator, Trajectory


def render_frames(sim: Simulator, traj: Trajectory, *, start_s: float, seconds: float, fps: float, playback: float,
                  width: int, height: int, title: str = "") -> list:
    """PIL images of the run from `start_s` for `seconds` of simulated time, `playback` x real time.

    The camera follows the hips from the side; each frame is labelled with the title, the
    playback speed and the simulated time.
    """
    import mujoco
    from PIL import Image, ImageDraw

    if fps <= 0 or playback <= 0 or seconds <= 0:
        raise UserError("physics video: fps, playback and seconds must be > 0")
    frame_dt = playback / fps
    times = start_s + frame_dt * np.arange(int(np.floor(seconds / frame_dt)) + 1)
    times = times[times <= traj.t_s[-1] + 1e-9]
    rows = np.clip(np.searchsorted(traj.t_s, times - 1e-9), 0, len(traj.t_s) - 1)
    m = sim.model
    d = mujoco.MjData(m)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.distance, camera.azimuth, camera.elevation = 0.75, 90.0, -8.0
    frames = []
    try:
        renderer = mujoco.Renderer(m, height, width)
    except Exception as exc:  # noqa: BLE001  (no GL: say which variable to set)
        raise UserError(f"physics video: cannot open an offscreen GL context (MUJOCO_GL={__import__('os').environ.get('MUJOCO_GL')}): {exc}") from None
    try:
        for t, k in zip(times, rows):
            d.qpos[:] = traj.qpos[k]
            mujoco.mj_forward(m, d)
            camera.lookat[:] = [traj.hip_world[k, 0], traj.hip_world[k, 1], 0.12]
            camera.azimuth = 90.0 + float(np.degrees(traj.heading_rad[k]))  # side view, turning with the pole
            renderer.update_scene(d, camera)
            image = Image.fromarray(renderer.render())
            ImageDraw.Draw(image).text((4, 4), f"{title}  playback {playback:g}x  t = {t:.2f} s", fill=(255, 255, 255))
            frames.append(image)
    finally:
        renderer.close()
    return frames


def write_gif(frames: list, path: str | Path, fps: float) -> None:
    if not frames:
        raise UserError(f"{path}: no frames to write")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)), loop=0, optimize=False)
