"""Firmware benchmark: the real-time budget of the generated C core on the emulated targets.

Workload: the controller files given on the command line (default: the test fixtures,
the evolved 16-neuron two-leg human controller, the table04 half-centre and the human controller
with sensor inputs, which gets a sensor sample every tick), exported in
fixed, float32 and float64, and those after --fixed-only (e.g. a pipeline run's Canonical
application controllers) in fixed point alone, built for the Cortex-M3 (QEMU mps2-an385,
-icount shift=10: instruction counts) and the ATmega2560 (simavr, 16 MHz: cycle counts). Each bench
firmware times every tick (cpg_tick + servo writes) over BENCH_TICKS ticks; the checksum
of its commands is compared with the host build. Baseline measured in the same run: the
float32 (soft-float) build of the same controller on the same target; ratios against it.
Goals (issue 10): human controller, fixed point, <= 60,000 Cortex-M3 instructions per
tick (10 % of a 30 MIPS dsPIC30F4011's 600,000 cycles), AVR within 50 % of 320,000 cycles.

Writes reports/benchmarks/firmware.json and firmware.md (with each controller file's sha256).

    .venv/bin/python benchmarks/bench_firmware.py [CONTROLLER ...] [--fixed-only CONTROLLER ...]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cpg.firmware import build, export  # noqa: E402
from cpg.model.controller import load_controller  # noqa: E402

DEFAULT = [ROOT / "tests/data/firmware/human_combined_controller.yaml", ROOT / "tests/data/firmware/half_centre_controller.yaml",
           # the human controller with six sensor inputs (format version 2; issue 22): the bench feeds a
           # sample before every tick (firmware/targets/bench_main.c) and times it with the tick
           ROOT / "tests/data/firmware/human_closed_loop_controller.yaml"]
TICKS = {"cortex-m3": 250, "avr": 25}
M3_GOAL, AVR_CYCLES, AVR_FRACTION = 60_000, 320_000, 0.5


def tool_version(cmd: str) -> str:
    try:
        return subprocess.run([cmd, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        return "missing"


def main(paths: list[Path], fixed_only: list[Path]) -> int:
    rows, sources = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for path in paths + fixed_only:
            ctl = load_controller(path)
            shown = path.resolve().relative_to(ROOT) if path.resolve().is_relative_to(ROOT) else path
            sources[ctl.name] = {"path": str(shown), "sha256": hashlib.sha256(Path(path).read_bytes()).hexdigest()}
            for fmt in ("fixed",) if path in fixed_only else ("fixed", "float32", "float64"):
                d = Path(tmp) / f"{ctl.name}_{fmt}"
                export(ctl, fmt, d, source=path, tolerance_deg=None)   # the benchmark times every format, however far off
                for target, ticks in TICKS.items():
                    build.make(d, target, BENCH_TICKS=ticks)
                    res = (build.run_cortex_m3 if target == "cortex-m3" else build.run_avr)(d)
                    elf = build.size(d / "build" / target / "cpg_bench.elf", target)
                    rows.append({"controller": ctl.name, "neurons": ctl.network.n, "format": fmt, "target": target,
                                 "unit": res.unit, "ticks": res.ticks, "mean": res.mean_per_tick, "max": res.max_per_tick,
                                 "flash": elf.flash, "ram": elf.ram, "checksum": res.checksum,
                                 "float_symbols": len(build.float_symbols(d, target))})
                    print(rows[-1], flush=True)
    for r in rows:
        base = [b for b in rows if b["controller"] == r["controller"] and b["target"] == r["target"]
                and b["format"] == "float32"]
        r["vs_float32"] = r["mean"] / base[0]["mean"] if base else None
    out = ROOT / "reports" / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    meta = {"machine": platform.platform(), "qemu": tool_version("qemu-system-arm"), "simavr": "simavr 1.6 (Debian)",
            "arm_gcc": tool_version("arm-none-eabi-gcc"), "avr_gcc": tool_version("avr-gcc"), "icount_shift": build.ICOUNT_SHIFT,
            "controllers": sources}
    (out / "firmware.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")
    lines = ["# Firmware budget (bench_firmware.py)", "",
             f"Cortex-M3: QEMU mps2-an385, -icount shift={build.ICOUNT_SHIFT}, instructions per 20 ms tick; "
             "AVR: simavr ATmega2560 at 16 MHz, cycles per tick. Tick work = cpg_tick + servo writes. "
             f"Goals: <= {M3_GOAL:,} M3 instructions (fixed, human); AVR <= {AVR_FRACTION:.0%} of {AVR_CYCLES:,} cycles.", "",
             f"Tools: {meta['arm_gcc']}; {meta['avr_gcc']}; {meta['qemu']}.", "",
             "Controllers: " + "; ".join(f"{k} = {v['path']} (sha256 {v['sha256'][:12]})" for k, v in sources.items())
             + ".", "",
             "| controller | neurons | format | target | ticks | mean / tick | worst tick | vs float32 | flash B | RAM B | float calls |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['controller']} | {r['neurons']} | {r['format']} | {r['target']} | {r['ticks']} | "
                     f"{r['mean']:,.0f} {r['unit']} | {r['max']:,.0f} | "
                     f"{'' if r['vs_float32'] is None else format(r['vs_float32'], '.3f')} | {r['flash']:,} | "
                     f"{r['ram']:,} | {r['float_symbols']} |")
    (out / "firmware.md").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("controllers", nargs="*", type=Path, help="fixed, float32 and float64 (default: the fixtures)")
    parser.add_argument("--fixed-only", nargs="*", type=Path, default=[], help="fixed point only")
    args = parser.parse_args()
    sys.exit(main(args.controllers or DEFAULT, args.fixed_only))
