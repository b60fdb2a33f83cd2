"""Build an exported controller and run it: host program, QEMU Cortex-M3, simavr AVR.

Thin wrappers around `make -C DIR <target>` and the emulators, returning numbers:
instructions per tick on the Cortex-M3 (QEMU ``-icount``: each instruction advances
virtual time by 2^shift ns and the 25 MHz APB timer reads that clock, so instructions =
timer ticks * 40 / 2^shift), cycles per tick on the 16 MHz AVR (Timer5 at clk/1 under
simavr), flash and RAM from ``size``, and the undefined symbols of the tick path's object
files (the no-float proof). A missing tool raises `ToolMissing` naming the Debian package.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cpg.errors import UserError

TARGETS = ("host", "cortex-m3", "avr")
#: tool -> Debian package (tools/system-packages.txt)
PACKAGES = {
    "cc": "gcc", "make": "make", "arm-none-eabi-gcc": "gcc-arm-none-eabi", "arm-none-eabi-nm": "binutils-arm-none-eabi",
    "qemu-system-arm": "qemu-system-arm", "avr-gcc": "gcc-avr", "avr-nm": "binutils-avr", "simavr": "simavr",
}
TARGET_TOOLS = {"host": ("cc", "make"), "cortex-m3": ("arm-none-eabi-gcc", "qemu-system-arm"),
                "avr": ("avr-gcc", "simavr")}
ICOUNT_SHIFT = 10
TIMER_NS = 40  # 25 MHz APB timer
#: undefined symbols that would mean floating point in the tick path
ARM_FLOAT = re.compile(r"^__aeabi_(f|d|[ul]?i2[fd]|[ul]?l2[fd])")
AVR_FLOAT = re.compile(r"^__\w*(sf|df)\w*$|^(sin|cos|exp|log|pow|sqrt|fabs|floor|ceil)f?$")


class ToolMissing(UserError):
    """A compiler or emulator is not installed."""


def missing_tools(target: str) -> list[str]:
    return [t for t in TARGET_TOOLS[target] if shutil.which(t) is None]


def require(target: str) -> None:
    missing = missing_tools(target)
    if missing:
        pkgs = " ".join(sorted({PACKAGES[t] for t in missing}))
        raise ToolMissing(f"cannot build {target}: {', '.join(missing)} not found; install with "
                          f"`apt-get install -y {pkgs}` (see tools/system-packages.txt)")


def make(out_dir: str | Path, target: str, **variables) -> None:
    """`make -C out_dir target`; a failed build raises UserError with the compiler's first error."""
    tool_target = {"host-lib": "host", "dspic-host": "host"}.get(target, target)
    require(tool_target)
    args = ["make", "-s", "-C", str(out_dir), target] + [f"{k}={v}" for k, v in variables.items()]
    proc = subprocess.run(args, capture_output=True, text=True)
    if proc.returncode != 0:
        lines = [ln for ln in (proc.stderr + proc.stdout).splitlines() if "error" in ln.lower()] or [proc.stderr]
        raise UserError(f"firmware build {target} in {out_dir} failed: {lines[0].strip()}")


def run_host(out_dir: str | Path, ticks: int, angles_csv: str | Path, spikes_csv: str | Path) -> None:
    exe = Path(out_dir) / "build" / "host" / "cpg_host"
    proc = subprocess.run([str(exe), str(int(ticks)), str(angles_csv), str(spikes_csv)], capture_output=True, text=True)
    if proc.returncode != 0:
        raise UserError(f"{exe} failed: {proc.stderr.strip()}")


@dataclass(frozen=True)
class BenchResult:
    """Per-tick cost on an emulated target and a checksum of the commands it computed."""

    target: str
    ticks: int
    mean_per_tick: float  # instructions (cortex-m3) or cycles (avr)
    max_per_tick: float
    first_tick: float
    checksum: int
    spikes: int
    unit: str
    saturations: int = 0  # the fixed build's saturated adds/products of v, G or the filter over the run


_LINE = re.compile(r"ticks=(\d+) sum=(\d+) max=(\d+) first=(\d+) check=(\d+) spikes=(\d+)(?: saturations=(\d+))?")


def _parse(target: str, text: str, scale: float, unit: str) -> BenchResult:
    m = _LINE.search(text)
    if not m:
        raise UserError(f"{target} bench printed no result line: {text.strip()[-200:]!r}")
    ticks, total, worst, first, check, spikes, saturations = (int(x or 0) for x in m.groups())
    return BenchResult(target, ticks, total * scale / ticks, worst * scale, first * scale, check, spikes, unit,
                       saturations)


def run_cortex_m3(out_dir: str | Path, timeout_s: float = 600) -> BenchResult:
    require("cortex-m3")
    elf = Path(out_dir) / "build" / "cortex-m3" / "cpg_bench.elf"
    proc = subprocess.run(
        ["qemu-system-arm", "-M", "mps2-an385", "-nographic", "-monitor", "none", "-serial", "none",
         "-semihosting-config", "enable=on,target=native", "-icount", f"shift={ICOUNT_SHIFT}", "-kernel", str(elf)],
        capture_output=True, text=True, timeout=timeout_s)
    return _parse("cortex-m3", proc.stderr + proc.stdout, TIMER_NS / 2.0**ICOUNT_SHIFT, "instructions")


def run_avr(out_dir: str | Path, timeout_s: float = 1200) -> BenchResult:
    require("avr")
    elf = Path(out_dir) / "build" / "avr" / "cpg_bench.elf"
    proc = subprocess.run(["simavr", "-m", "atmega2560", "-f", "16000000", str(elf)],
                          capture_output=True, text=True, timeout=timeout_s)
    text = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)
    return _parse("avr", text, 1.0, "cycles")


def host_checksum(commands_q16: np.ndarray) -> int:
    """The bench's checksum (check = check * 31 + q16, uint32) of (ticks, joints) Q16 commands."""
    check = 0
    for value in np.asarray(commands_q16, dtype=np.int64).reshape(-1):
        check = (check * 31 + int(value)) & 0xFFFFFFFF
    return check


def tick_path_objects(target: str) -> tuple[str, ...]:
    """The object files of the tick path (the AVR adds its multiply in assembly)."""
    return ("cpg_core.o", "cpg_params.o") + (("cpg_fixed_avr.o",) if target == "avr" else ())


def undefined_symbols(out_dir: str | Path, target: str) -> list[str]:
    """Undefined symbols of the tick path's object files (`tick_path_objects`)."""
    nm = {"cortex-m3": "arm-none-eabi-nm", "avr": "avr-nm", "host": "nm"}[target]
    objs = [str(Path(out_dir) / "build" / target / f) for f in tick_path_objects(target)]
    proc = subprocess.run([nm, "-u", *objs], capture_output=True, text=True, check=True)
    return sorted({ln.split()[-1] for ln in proc.stdout.splitlines() if ln.strip() and not ln.endswith(":")})


def float_symbols(out_dir: str | Path, target: str) -> list[str]:
    pattern = ARM_FLOAT if target == "cortex-m3" else AVR_FLOAT
    return [s for s in undefined_symbols(out_dir, target) if pattern.search(s)]


@dataclass(frozen=True)
class Size:
    flash: int  # text + data
    ram: int  # data + bss


def size(path: str | Path, target: str) -> Size:
    """Flash and RAM of an object file or ELF (Berkeley `size`)."""
    tool = {"cortex-m3": "arm-none-eabi-size", "avr": "avr-size", "host": "size"}[target]
    proc = subprocess.run([tool, str(path)], capture_output=True, text=True, check=True)
    text, data, bss = (int(x) for x in proc.stdout.splitlines()[1].split()[:3])
    return Size(text + data, data + bss)


def tick_path_size(out_dir: str | Path, target: str) -> Size:
    parts = [size(Path(out_dir) / "build" / target / f, target) for f in tick_path_objects(target)]
    return Size(sum(p.flash for p in parts), sum(p.ram for p in parts))
