"""The RedBot on its pole in MuJoCo (issues 12 and 21; thesis chapters 5, 6, 14: contact, impact, slip).

`model` generates the model (torso, servo cases, pole, stumps) from the robot tables and the
stated assumptions, `simulate` drives it with joint commands through hobby servos, `metrics`
turns a run into the verdict, `validation` sets it against the thesis' hardware observations,
`disturbance` is the reusable scenario set, `sensitivity` varies every assumed number, `gaits`
reads the pipeline's gaits, `render` makes offscreen GIFs, `recording` writes runs through
`cpg.record`, `search` makes the physics a GA objective for the readout; `sensors` is the
RedBot's sensor model and `closed_loop` runs a controller that hears it (`batch` runs many
members at once, open or closed loop). docs/physics.md.
"""

import os

# offscreen rendering without a display: EGL on CPU Mesa (read when mujoco is imported)
os.environ.setdefault("MUJOCO_GL", "egl")

from .model import PhysicsSettings, build_mjcf, build_model  # noqa: E402
from .simulate import Commands, Disturbance, Simulator, Trajectory  # noqa: E402

__all__ = ["PhysicsSettings", "build_mjcf", "build_model", "Commands", "Disturbance", "Simulator", "Trajectory"]
