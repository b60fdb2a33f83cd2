"""Firmware export: a controller file as C for the robot's microcontroller (docs/firmware.md).

`export` writes the generated constants around the portable C core of `firmware/`;
`cpg.firmware.build` builds and runs it (host, Cortex-M3 under QEMU, AVR under simavr);
`cpg.firmware.ctypes_backend` is the controller backend ``c``.
"""

from cpg.firmware.export import FORMATS, ServoCalibration, export, generate
from cpg.firmware.fixed import FixedSettings

__all__ = ["FORMATS", "FixedSettings", "ServoCalibration", "export", "generate"]
