"""A contact simulation of the RedBot on MuJoCo (issue 12, SPEC 8 and 10: ground contact, impact, slip).

`model` generates the planar model from the robot tables, `simulate` drives it with 20 ms
joint commands, `metrics` turns a run into the verdict numbers, `gaits` reads the
pipeline's gait CSVs, `render` makes offscreen GIFs, `recording` writes the run through
`cpg.record`, `search` makes the physics a GA objective for the readout. docs/physics.md.
"""

import os

# offscreen rendering without a display: EGL on CPU Mesa (read when mujoco is imported)
os.environ.setdefault("MUJOCO_GL", "egl")

from .model import PhysicsSettings, build_mjcf, build_model  # noqa: E402
from .simulate import Commands, Simulator, Trajectory  # noqa: E402

__all__ = ["PhysicsSettings", "build_mjcf", "build_model", "Commands", "Simulator", "Trajectory"]
