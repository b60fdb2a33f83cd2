"""Firmware export: a controller file as C for the robot's microcontroller (docs/firmware.md).

`export` writes the generated constants around the portable C core of `firmware/`;
`cpg.firmware.build` builds and runs it (host, Cortex-M3 under QEMU, AVR under simavr);
`cpg.firmware.ctypes_backend` is the controller backend ``c``, registered with
`cpg.sim.backends` when this package is imported.
"""

from cpg.firmware.export import FORMATS, ServoCalibration, export, generate
from cpg.firmware.fixed import FixedSettings
from cpg.sim.backends import register_backend


def _c_instance(controller, dtype: str):
    from cpg.firmware.ctypes_backend import CInstance

    return CInstance(controller, dtype)


register_backend("c", _c_instance, ("float64", "float32", "fixed"))

__all__ = ["FORMATS", "FixedSettings", "ServoCalibration", "export", "generate"]
