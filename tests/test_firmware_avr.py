"""The AVR's fixed-point assembly (firmware/core/cpg_fixed_avr.S) against Python integers, under simavr.

Every CPG_MULQ entry (shifts 24, 30, 32; the full path and the _n1/_n2 entries with their shorter
paths for operands that fit int24) and the neuron step run on a few thousand random and edge-case
operands in firmware/tests/avr_fixed_test.c; the expected values come from exact Python integer
arithmetic written here (round(a b / 2^s) as floor(a b / 2^s + 1/2), the low 32 bits) and from
`cpg.firmware.fixed.neuron_step` (the core's saturating neuron step in Python, with its count of
saturations: issue 27). The tools (gcc-avr,
avr-libc, simavr) are required: a missing one fails the test, it does not skip it.
"""

from __future__ import annotations

import math
import random
import re
import shutil
import subprocess
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import pytest

from cpg.firmware import fixed as fx

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "firmware" / "core"
PROGRAM = ROOT / "firmware" / "tests" / "avr_fixed_test.c"
SHIFTS = (24, 30, 32)
ENTRIES = ("full", "n1", "n2")
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


def oracle_mulq(a: int, b: int, s: int) -> int:
    """round(a b / 2^s), ties up (the C definition adds 2^(s-1) and shifts), as int32 (low 32 bits)."""
    r = math.floor(Fraction(a * b, 2**s) + Fraction(1, 2))
    return (r + 2**31) % 2**32 - 2**31


def fits24(x: int) -> bool:
    return -(2**23) <= x < 2**23


def mul_vectors(rng: random.Random) -> list[tuple[int, int, int]]:
    """(a, b, op) with op = 3 * shift index + entry index."""
    edges = [0, 1, -1, 2, -2, 127, 128, -128, -129, 255, 256, 32767, 32768, -32768, -32769, 65535, 65536,
             2**23 - 1, 2**23, -(2**23), -(2**23) - 1, 2**24 - 1, 2**24, 2**27, 2**30, INT32_MAX, INT32_MIN,
             INT32_MIN + 1, 0x7F7F7F7F, -0x7F7F7F7F, 0x00FF00FF, 0x55555555, -0x55555555, 0x80FFFF, -0x80FFFF,
             699051, 2796203, -(2**22)]
    out = [(a, b, op) for a in edges for b in edges for op in range(9) if rng.random() < 0.25]
    for s_index, s in enumerate(SHIFTS):   # ties: a b = odd * 2^(s-1), both signs
        for _ in range(40):
            odd = 2 * rng.randrange(1, 2**14) + 1
            i = rng.randrange(0, s - 1)
            a, b = odd << i, 1 << (s - 1 - i)
            if a <= INT32_MAX and b <= INT32_MAX:
                for sa, sb in ((1, 1), (-1, 1), (1, -1), (-1, -1)):
                    out.append((sa * a, sb * b, 3 * s_index + rng.randrange(3)))
    while len(out) < 3000:
        kind = rng.randrange(4)
        wide = lambda: rng.randrange(INT32_MIN, INT32_MAX + 1) >> rng.randrange(0, 31)  # noqa: E731
        narrow = lambda: rng.randrange(-(2**23), 2**23) >> rng.randrange(0, 23)  # noqa: E731
        a = narrow() if kind & 1 else wide()
        b = narrow() if kind & 2 else wide()
        out.append((a, b, rng.randrange(9)))
    return out


def neuron_vectors(rng: random.Random) -> list[tuple[str, dict, int, int, int]]:
    """(name, constants, v, G, inp); the first three are timed: table, outside the table, G = 0."""
    out = []

    def constants(hb: int, decay: int, shift: int) -> dict:
        return {"ha": rng.randrange(-(2**26), 2**26), "hb": hb, "w0": fx.rk4_w(hb), "d": rng.randrange(-(2**28), 2**28),
                "decay": decay, "ginc": 0, "vthresh": 0, "c": 0, "gz_half": 1 << (shift - 1), "reset_steps": 0,
                "link_end": 0, "spike_first": 0, "spike_n": 0, "gz_shift": shift, "has_reset": 0}

    def add(name: str, k: dict, v: int, g: int, inp: int) -> None:
        if all(INT32_MIN <= x <= INT32_MAX for x in (v, g, inp, *k.values())):   # int32 state and constants
            out.append((name, k, v, g, inp))

    def extreme(x: int) -> int:
        return rng.choice([x, INT32_MAX - rng.randrange(2**20), INT32_MIN + rng.randrange(2**20)])

    # the human controller's first neuron (z in the table), a Canonical one (z > 1/2), G = 0
    add("neuron_table", {**constants(1677722, 5282537, 12), "ha": 157286, "d": -18350080}, 160608, 516158485, 0)
    add("neuron_z_wide", {**constants(14610271, 107306, 4), "ha": 1230000, "d": -9446000}, -52000, 420000000, -3000)
    add("neuron_g0", {**constants(1677722, 5282537, 12), "ha": 157286}, -4808153, 0, -133358944)
    # each saturation point of the step on the fast path (0 <= z < 1/2) and the slow one (C)
    base = {**constants(1677722, 5282537, 12), "ha": 157286, "d": -18350080}
    add("sat_v_low", base, INT32_MIN + 1000, 0, -(2**30))                 # v + e P below INT32_MIN, G = 0
    add("sat_v_high", base, INT32_MAX - 1000, 0, 2**30)                   # and above INT32_MAX
    add("sat_e0", {**base, "ha": 2**30 + 5}, 0, 0, 2**30)                 # h a + inp
    add("sat_gz", {**base, "gz_shift": 31, "gz_half": 2**30}, 7, INT32_MAX - 3, 0)   # G + gz_half, fast path
    add("sat_gz_slow", base, 0, INT32_MAX, 0)                             # z = 64: the C step
    add("sat_gd", {**base, "ha": 2**30, "d": INT32_MAX, "gz_shift": 8, "gz_half": 128}, 0, 2**30, 2**30 - 1)
    add("sat_zv", {**base, "ha": -(2**30)}, INT32_MAX - 5, 2**30, -(2**30))   # e - z v, fast path
    add("sat_zv_slow", {**base, "hb": 2**25}, INT32_MAX - 5, 0, -(2**29))    # h b = 2: the C step, G = 0
    while len(out) < 450:   # the vectors stay in the low 64 KB of flash (LPM)
        case = rng.randrange(8)
        shift = rng.randrange(1, 32)
        hb = rng.randrange(0, 2**23) if case != 5 else rng.randrange(-(2**24), 2**26)
        decay = rng.randrange(0, 2**23) if case != 4 else rng.randrange(0, 2**31)
        k = constants(hb, decay, shift)
        if case == 3:
            k["w0"] = rng.randrange(-(2**28), 2**28)   # a W(h b) that does not fit int24 (used while G = 0)
        g = 0 if case in (0, 3) else rng.randrange(-(2**20), 2**29) >> rng.randrange(0, 20)
        if case == 2:   # z just inside / outside the table's ends
            target = rng.choice([0, 1, 2**23 - 1, 2**23, -1, 2**22])
            g = max(1, (target - hb) << shift) if target > hb else g
        v = rng.randrange(-(2**28), 2**28) >> rng.randrange(0, 20)
        inp = rng.randrange(-(2**26), 2**26)
        if case >= 6:   # the int32 ends: saturating somewhere, or not
            k["ha"], k["d"] = extreme(k["ha"]), extreme(k["d"])
            v, inp = extreme(v), extreme(inp)
            g = extreme(g) if case == 7 else g
        add(f"n{len(out)}", k, v, g, inp)
    return out


def c_int(x: int) -> str:
    return f"({x + 1}L - 1L)" if x == INT32_MIN else f"{x}L"


def write_vectors(path: Path, muls, neurons, timed: int) -> None:
    lines = ["/* written by tests/test_firmware_avr.py */", "#include <avr/pgmspace.h>",
             f"#define MUL_N {len(muls)}", f"#define NEURON_N {len(neurons)}", f"#define NEURON_TIMED {timed}",
             "static const int32_t mul_a[MUL_N] PROGMEM = {" + ",".join(c_int(a) for a, _, _ in muls) + "};",
             "static const int32_t mul_b[MUL_N] PROGMEM = {" + ",".join(c_int(b) for _, b, _ in muls) + "};",
             "static const uint8_t mul_op[MUL_N] PROGMEM = {" + ",".join(str(op) for _, _, op in muls) + "};",
             "static const cpg_neuron_q_t neuron_k[NEURON_N] PROGMEM = {"
             + ",".join("{" + ",".join(f".{f} = {c_int(x)}" for f, x in k.items()) + "}" for _, k, _, _, _ in neurons)
             + "};",
             "static const int32_t neuron_vgi[NEURON_N][3] PROGMEM = {"
             + ",".join(f"{{{c_int(v)},{c_int(g)},{c_int(i)}}}" for _, _, v, g, i in neurons) + "};",
             "static const char *const neuron_timed_name[NEURON_TIMED] = {"
             + ",".join(f'"{n}"' for n, _, _, _, _ in neurons[:timed]) + "};",
             "const int32_t cpg_q_w_table[257] = {" + ",".join(c_int(t) for t in fx.W_TABLE) + "};"]
    path.write_text("\n".join(lines) + "\n")


@dataclass
class AvrRun:
    results: list[tuple[str, int]]
    cycles: dict[str, int]


def run_program(tmp: Path, muls, neurons, timed: int) -> AvrRun:
    for tool, package in (("avr-gcc", "gcc-avr"), ("simavr", "simavr")):
        assert shutil.which(tool), f"{tool} not found: install {package} (tools/system-packages.txt)"
    write_vectors(tmp / "avr_fixed_vectors.h", muls, neurons, timed)
    elf = tmp / "avr_fixed_test.elf"
    subprocess.run(["avr-gcc", "-mmcu=atmega2560", "-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", f"-I{tmp}",
                    f"-I{CORE}", "-Wl,--gc-sections", str(PROGRAM), str(CORE / "cpg_fixed_avr.S"), "-o", str(elf)], check=True)
    proc = subprocess.run(["simavr", "-m", "atmega2560", "-f", "16000000", str(elf)], capture_output=True,
                          text=True, timeout=600)
    text = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)
    assert "done" in text, text[-500:]
    results = [(m.group(1), int(m.group(2), 16)) for m in re.finditer(r"^([mvgs]) ([0-9a-f]{8})", text, re.M)]
    cycles = {m.group(1): int(m.group(2)) for m in re.finditer(r"^cycles (\w+) (\d+)", text, re.M)}
    return AvrRun(results, cycles)


def u32(x: int) -> int:
    return x % 2**32


@pytest.fixture(scope="module")
def avr_run(tmp_path_factory):
    rng = random.Random(20240610)
    muls, neurons = mul_vectors(rng), neuron_vectors(rng)
    run = run_program(tmp_path_factory.mktemp("avr_fixed"), muls, neurons, timed=3)
    return muls, neurons, run


def test_the_vectors_cover_every_path(avr_run):
    muls, neurons, _ = avr_run
    for op in range(9):
        ours = [(a, b) for a, b, o in muls if o == op]
        assert sum(fits24(a) and fits24(b) for a, b in ours) > 50 and sum(not fits24(b) for a, b in ours) > 50
        assert sum(fits24(b) and not fits24(a) for a, b in ours) > 50
    assert any(a == INT32_MIN and b == INT32_MIN for a, b, _ in muls)
    ties = [(a, b, SHIFTS[o // 3]) for a, b, o in muls if (a * b) % 2 ** SHIFTS[o // 3] == 2 ** (SHIFTS[o // 3] - 1)]
    assert len(ties) > 100 and any(a * b < 0 for a, b, _ in ties)
    zs = [k["hb"] + ((g + k["gz_half"]) >> k["gz_shift"]) for _, k, _, g, _ in neurons if g != 0]
    assert sum(0 <= z < 2**23 for z in zs) > 100 and sum(z >= 2**23 for z in zs) > 50 and sum(z < 0 for z in zs) > 10
    assert sum(g == 0 for _, _, _, g, _ in neurons) > 50
    assert sum(not fits24(k["decay"]) for _, k, _, g, _ in neurons if g) > 30
    assert sum(not fits24(k["w0"]) for _, k, _, g, _ in neurons if g == 0) > 10
    events = [_python_step(k, v, g, inp)[2] for _, k, v, g, inp in neurons]
    assert sum(e > 0 for e in events) > 60 and sum(e == 0 for e in events) > 300 and max(events) >= 2


def _python_step(k: dict, v: int, g: int, inp: int) -> tuple[int, int, int]:
    ops = fx.Saturating()
    vn, gn = fx.neuron_step(k, v, g, inp, ops)
    return vn, gn, ops.events


def test_avr_mulq_equals_exact_integer_rounding(avr_run):
    muls, _, run = avr_run
    got = [x for tag, x in run.results if tag == "m"]
    assert len(got) == len(muls)
    bad = [(a, b, SHIFTS[op // 3], ENTRIES[op % 3], hex(x), hex(u32(oracle_mulq(a, b, SHIFTS[op // 3]))))
           for (a, b, op), x in zip(muls, got) if x != u32(oracle_mulq(a, b, SHIFTS[op // 3]))]
    assert not bad, f"{len(bad)} of {len(muls)} differ, first: {bad[:5]}"


def test_the_oracle_is_the_c_definition():
    """The Python oracle (exact rationals) and the exporter's mulq (the C formula in Python) agree."""
    rng = random.Random(7)
    for _ in range(20000):
        a, b, s = rng.randrange(INT32_MIN, 2**31), rng.randrange(INT32_MIN, 2**31) >> rng.randrange(31), rng.randrange(1, 63)
        assert oracle_mulq(a, b, s) == fx.mulq(a, b, s)
    assert oracle_mulq(3, 1, 1) == 2 and oracle_mulq(-3, 1, 1) == -1   # ties go up, also below zero


def test_avr_neuron_step_equals_the_python_neuron_step(avr_run):
    _, neurons, run = avr_run
    got = [x for tag, x in run.results if tag in "vgs"]
    assert len(got) == 3 * len(neurons)
    bad = []
    for (name, k, v, g, inp), vn, gn, sat in zip(neurons, got[0::3], got[1::3], got[2::3]):
        want = _python_step(k, v, g, inp)
        if (vn, gn, sat) != (u32(want[0]), u32(want[1]), want[2]):
            bad.append((name, k, v, g, inp, hex(vn), hex(gn), sat, want))
    assert not bad, f"{len(bad)} of {len(neurons)} differ, first: {bad[:3]}"


def test_w_table_interpolation_is_within_its_bound():
    """rk4_w (the core's W = P(z) - 1) against the polynomial: table part <= 1.6e-7 + rounding."""
    for z in list(range(0, 2**23, 4099)) + [2**23 - 1]:
        exact = Fraction(z, 2**24)
        poly = (-exact / 2 + exact**2 / 6 - exact**3 / 24) * 2**24
        # linear interpolation lies above a convex W by at most 2^-18 / 24 = 2.67 LSB; the table's and the
        # product's roundings add at most half an LSB each
        assert -1.0 <= fx.rk4_w(z) - poly <= 3.67
    for z in (2**23, 2**24, 3 * 2**24, 4 * 2**24 - 1, -(2**20)):   # Horner outside the table
        exact, x = Fraction(z, 2**24), abs(Fraction(z, 2**24))
        # roundings: each product 1/2 LSB, the constants 1/24 and 1/6 1/3 LSB, carried through z, z^2, z^3
        bound = x**3 / 3 + 5 * x**2 / 6 + x / 2 + Fraction(1, 2)
        assert abs(fx.rk4_w(z) - (-exact / 2 + exact**2 / 6 - exact**3 / 24) * 2**24) <= bound


def test_cycles_are_reported(avr_run):
    """Not a timing assertion: the counts (pytest -s prints them; docs/firmware.md) exist."""
    _, _, run = avr_run
    print("AVR cycles per call:", run.cycles)
    assert {"c_int64_s28", "full_s24", "n1_s24", "n2_s24", "neuron_table", "neuron_g0"} <= set(run.cycles)


def _variant_jacobi_ifa_links(ctl):
    """The human controller in Jacobi order, every third neuron plain IFA, and more links per neuron."""
    from dataclasses import replace

    from cpg.model.network import Connection

    net = ctl.network
    neurons = tuple(replace(nr, t_reset=None) if i % 3 == 2 else nr for i, nr in enumerate(net.neurons))
    extra = tuple(Connection("CPG2", nr.name, -500.0) for nr in net.neurons[3:9])
    return replace(ctl, network=replace(net, neurons=neurons, connections=net.connections + extra, order="jacobi"))


@pytest.mark.parametrize("variant", ["human_variant", "half_centre"])
def test_avr_network_update_matches_the_host_build(variant, tmp_path):
    """cpg_avr_network_update (the AVR's loop in assembly) against the portable C on the host: the Q16
    commands of 12 ticks and the spike count agree, on networks the human controller does not cover:
    Jacobi order, plain IFA next to IFA2, several links into a neuron; 2 neurons and the adaptive filter
    (the half-centre stops oscillating in Jacobi order, so it runs as it is)."""
    import numpy as np
    import pandas as pd

    from cpg.firmware import build, export
    from cpg.model.controller import load_controller

    data = ROOT / "tests" / "data" / "firmware"
    if variant == "human_variant":
        ctl = _variant_jacobi_ifa_links(load_controller(data / "human_combined_controller.yaml"))
    else:
        ctl = load_controller(data / "half_centre_controller.yaml")
    export(ctl, "fixed", tmp_path, range_duration_s=10.0)
    build.make(tmp_path, "host")
    build.make(tmp_path, "avr", BENCH_TICKS=12)
    build.run_host(tmp_path, 12, tmp_path / "a.csv", tmp_path / "s.csv")
    angles, spikes = pd.read_csv(tmp_path / "a.csv"), pd.read_csv(tmp_path / "s.csv")
    q16 = np.round(angles[[c for c in angles.columns if c.endswith("_deg")]].to_numpy() * 65536).astype(np.int64)
    avr = build.run_avr(tmp_path)
    assert len(spikes) > 0
    assert (avr.checksum, avr.spikes) == (build.host_checksum(q16), len(spikes))
