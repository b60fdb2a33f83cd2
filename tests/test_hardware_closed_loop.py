"""A closed-loop (format 2) controller on the chip: the firmware reads its switches and ADCs each tick and
feeds them to the generated cpg_inputs() (firmware/virtual/core_slot.c), on the host build and the
Cortex-M3 under QEMU, with the MuJoCo RedBot as the body (--plant physics).

Oracle: the Python reference instance (numba, float64) fed the sensor trace the firmware itself reported
in its SAMPLEs (the ADC counts decoded by `cpg.robot.servos.adc_to_deg`, the switch bits, the drive the
host set): the float64 core gives the same spikes tick for tick and the same commands to the link's
centidegree; the fixed-point core stays within 1 deg. The controller is
tests/data/firmware/human_closed_loop_controller.yaml: the human combined controller with a foot-switch
pulse reflex (a rising foot switch resets that side's half-centre neuron), the hips' measured angles and a
tonic drive (a hand-written reflex, not an evolved one: the evolved closed loop of issue 22 may land
later; this one exercises every kind of input the firmware must hear).
"""

from pathlib import Path

import numpy as np

from cpg.hardware import protocol as p
from cpg.hardware.journal import read_journal
from cpg.hardware.link import Link, open_port
from cpg.hardware.physics_plant import PhysicsPlant, SensorSettings
from cpg.hardware.plan import load_controller_plan
from cpg.hardware.session import RetuneStep, run_session
from cpg.hardware.virtual import VirtualRobot, make_physics_plant, range_trace
from cpg.model.controller import load_controller
from cpg.robot.servos import adc_to_deg
from cpg.sim.backends import make_instance

ROOT = Path(__file__).resolve().parents[1]
CLOSED = ROOT / "tests" / "data" / "firmware" / "human_closed_loop_controller.yaml"
DRIVE = 1.5


def sensor_trace(s, drive: float) -> list[dict]:
    """The sample of run tick k as the Python interface takes it: the readings the firmware took at the
    start of tick k + 1 (after tick k's command), decoded by the host's one definition."""
    trace = []
    for i in range(1, len(s["tick"])):
        sample = {f"{j}_angle": adc_to_deg(int(s[f"adc_{j}"][i]), k) for k, j in enumerate(p.JOINTS)}
        sample.update({name: float((int(s["switches"][i]) >> b) & 1) for b, name in enumerate(p.SWITCHES)})
        sample["drive"] = drive
        trace.append(sample)
    return trace


def run_closed_loop(target: str, fmt: str, out: Path, seconds: float):
    plant = PhysicsPlant(make_physics_plant().sim, SensorSettings())  # 0.5 counts of ADC noise: the trace is what the chip read
    with VirtualRobot(target, plant="physics", physics_plant=plant, controller=CLOSED, core_format=fmt) as robot:
        with Link(open_port(robot.port)) as link:
            outcome = run_session(link, load_controller_plan(CLOSED, seconds), seconds, out, record=False,
                                  retune=[RetuneStep(0.0, "drive", DRIVE)])
        robot.plant_loop.close()
        assert robot.plant_loop.error is None
    assert outcome.ended == "duration" and outcome.lost == 0, outcome
    s = read_journal(out).samples
    running = s["state"] == p.STATE_CPG
    s = {k: np.asarray(v)[running] for k, v in s.items()}
    assert np.array_equal(s["run_tick"], np.arange(len(s["tick"])))  # every running tick, in order
    return s


def reference(s, drive: float):
    inst = make_instance(load_controller(CLOSED), "numba")
    outs = [inst.tick(x) for x in sensor_trace(s, drive)]
    commands = np.array([o.commands_deg for o in outs])
    bits = np.array([int(sum(1 << int(i) for i in np.flatnonzero(o.spikes.any(axis=0)))) for o in outs], dtype=np.uint64)
    return commands, bits


def chip_commands(s, ctl):
    return np.stack([s[f"command_cdeg_{j}"] for j in p.JOINTS], axis=1)[:-1] / 100.0, \
        [ctl.joint_names.index(j) for j in p.JOINTS]


def test_float64_chip_hears_its_sensors_as_the_reference_does(tmp_path):
    s = run_closed_loop("host", "float64", tmp_path / "run", 4.0)
    ctl = load_controller(CLOSED)
    commands, bits = reference(s, DRIVE)
    chip, cols = chip_commands(s, ctl)
    np.testing.assert_array_equal(s["spikes"].astype(np.uint64)[:-1], bits)
    # the core hands the link Q16.16 degrees (one step 2^-16 deg), the link rounds them to its centidegree
    assert np.max(np.abs(chip - commands[:, cols])) <= 0.005 + 2.0 ** -16
    assert len(np.unique(s["switches"])) > 1  # the feet touched the floor and left it: the reflex had edges
    open_loop = make_instance(load_controller(ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml"),
                              "numba").run(len(s["tick"]) - 1).raster
    open_bits = np.array([int(sum(1 << int(i) for i in np.flatnonzero(open_loop[k * 10:(k + 1) * 10].any(axis=0))))
                          for k in range(len(s["tick"]) - 1)], dtype=np.uint64)
    assert not np.array_equal(open_bits, bits)  # the inputs act


def test_fixed_point_chip_under_qemu_is_the_fixed_point_core_fed_its_trace(tmp_path):
    """The Cortex-M3's commands are the generated fixed-point core's own (the "c" backend built for the host, fed the
    same trace through its cpg_inputs) to the link's centidegree: the chip hears what the host's model hears. Against
    float64 the fixed-point format is within 1 deg while it does not saturate (the virtual build sizes the formats on
    the controller's 60 s physics walk, `range_trace`; the host core here is sized on the same: docs/firmware.md)."""
    import cpg.firmware  # noqa: F401  (registers the "c" backend)
    from cpg.firmware.ctypes_backend import CInstance

    s = run_closed_loop("m3", "fixed", tmp_path / "run", 4.0)
    ctl = load_controller(CLOSED)
    trace = sensor_trace(s, DRIVE)
    fixed = CInstance(ctl, "fixed", sensor_trace=range_trace(ctl))
    own = np.array([fixed.tick(x).commands_deg for x in trace])
    chip, cols = chip_commands(s, ctl)
    assert np.max(np.abs(chip - own[:, cols])) <= 0.005 + 1e-9
    commands, _ = reference(s, DRIVE)
    assert fixed.saturations() == 0
    assert np.max(np.abs(chip - commands[:, cols])) <= 1.0


def test_the_chips_adc_decoding_is_the_hosts_for_every_count(tmp_path):
    """firmware/link/sensors.h against cpg.robot.servos.adc_to_deg: every count of both neutral angles, the double
    bit for bit, the Q16.16 the nearest value (what the fixed-point core's level would be from the host's float)."""
    import struct
    import subprocess

    src = tmp_path / "decode.c"
    src.write_text('#include <stdio.h>\n#include <string.h>\n#include "sensors.h"\nint main(void) {\n'
                   '  const int16_t neutral[2] = {0, 13500};\n  for (int n = 0; n < 2; n++)\n'
                   '    for (int a = 0; a <= LINK_ADC_MAX; a++) {\n      double d = link_adc_deg(neutral[n], (uint16_t)a);\n'
                   '      unsigned long long bits; memcpy(&bits, &d, 8);\n'
                   '      printf("%llx %ld\\n", bits, (long)link_adc_q16(neutral[n], (uint16_t)a));\n    }\n  return 0;\n}\n')
    exe = tmp_path / "decode"
    subprocess.run(["cc", "-std=c11", "-Wall", "-Werror", "-ffp-contract=off", f"-I{ROOT / 'firmware' / 'link'}",
                    "-o", str(exe), str(src)], check=True)
    lines = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    rows = list(zip(lines[0::2], lines[1::2]))
    for k, (bits, q16) in enumerate(rows):
        joint, count = (0 if k < 1024 else 1), k % 1024
        host = adc_to_deg(count, joint)
        assert struct.unpack("<d", int(bits, 16).to_bytes(8, "little"))[0] == host
        assert abs(int(q16) - host * 65536) <= 0.5 + 1e-6


def test_the_dspic_hal_reads_table03s_switch_pins(tmp_path):
    """hal_switches_read on the dsPIC30F4011 (registers as variables, firmware/hal/dspic30f4011_regs.h): each switch
    closed alone (its pin low, the rest high) gives its bit; the pins are table03's (feet 27/28 = RF5/RF4, shins 10/9 =
    RB8/RB7) and the pins are inputs after hal_init."""
    import csv
    import subprocess

    with open(ROOT / "data" / "thesis" / "table03_dspic_pins.csv") as f:
        pins = {r["signal"]: int(r["pin_number"]) for r in csv.DictReader(f) if r["function"] == "switch"}
    port_bit = {27: ("PORTF", 5), 28: ("PORTF", 4), 10: ("PORTB", 8), 9: ("PORTB", 7)}  # dsPIC30F4011 40-pin PDIP
    src = tmp_path / "sw.c"
    src.write_text('#include <stdio.h>\n#include "hal.h"\n#include "dspic30f4011_regs.h"\n'
                   '#define DEF(name) volatile uint16_t name;\nDSPIC_REGISTERS(DEF)\nvoid dspic_wait_hook(void) {}\n'
                   'int main(int argc, char **argv) {\n  (void)argc; hal_init();\n  printf("%u %u\\n", (unsigned)TRISF, (unsigned)TRISB);\n'
                   '  for (int k = 1; k + 1 < argc; k += 2) {\n    PORTF = 0xFFFF; PORTB = 0xFFFF;\n'
                   '    if (argv[k][4] == \'F\') PORTF &= (uint16_t)~(1u << atoi(argv[k + 1])); else PORTB &= (uint16_t)~(1u << atoi(argv[k + 1]));\n'
                   '    printf("%u\\n", (unsigned)hal_switches_read());\n  }\n  return 0;\n}\n')
    src.write_text(src.read_text().replace("#include <stdio.h>", "#include <stdio.h>\n#include <stdlib.h>"))
    exe = tmp_path / "sw"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", f"-I{ROOT / 'firmware' / 'hal'}", "-o", str(exe),
                    str(src), str(ROOT / "firmware" / "hal" / "hal_dspic30f4011.c")], check=True)
    args = [x for name in p.SWITCHES for x in (port_bit[pins[name]][0], str(port_bit[pins[name]][1]))]
    out = subprocess.run([str(exe), *args], capture_output=True, text=True, check=True).stdout.split()
    trisf, trisb = int(out[0]), int(out[1])
    assert trisf & 0x30 == 0x30 and trisb & 0x180 == 0x180
    assert [int(v) for v in out[2:]] == [1 << k for k in range(len(p.SWITCHES))]
