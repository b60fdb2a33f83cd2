"""`cpg hw` bad input: one line on stderr, no traceback; exit 2 for bad arguments, 1 for bad files
and ports (cpg.cli's convention). No robot is needed."""

import numpy as np
import pytest

from cpg.cli import main


@pytest.mark.parametrize("argv,message,status", [
    (["hw", "run", "--port", "virtual", "--mode", "table", "nothere.csv", "--duration", "1", "--out", "OUT"],
     "cannot read the playback table", 1),
    (["hw", "run", "--port", "virtual", "--mode", "table", "TABLE", "--duration", "0", "--out", "OUT"],
     "argument --duration: must be a finite number > 0 s, got '0'", 2),
    (["hw", "run", "--port", "/dev/nonexistent-tty", "--mode", "table", "TABLE", "--duration", "1", "--out", "OUT"],
     "--port /dev/nonexistent-tty: cannot open", 1),
    (["hw", "calibrate", "--port", "virtual", "--cal-error", "left_elbow:1:2", "--out", "OUT"],
     "--cal-error 'left_elbow:1:2': expected JOINT:GAIN:OFFSET_DEG", 2),
    (["hw", "run", "--port", "virtual", "--mode", "table", "TABLE", "--duration", "1", "--out", "OUT",
      "--calibration", "TABLE"], "not a calibration file", 1),
    (["hw", "finalise", "OUT"], "cannot read the run journal", 1),
])
def test_bad_input_is_one_line(argv, message, status, tmp_path, capsys):
    table = tmp_path / "table.csv"
    table.write_text("left_hip_deg,left_knee_deg,right_hip_deg,right_knee_deg\n0,180,0,180\n")
    argv = [str(table) if a == "TABLE" else str(tmp_path / "out") if a == "OUT" else a for a in argv]
    assert main(argv) == status
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err


CAL_HEADER = "format: cpg-hardware-calibration\nformat_version: 1\njoints:\n"
CAL_OK = "".join(f"  {j}: {{gain: 1.0, offset_deg: 0.0}}\n" for j in ("left_hip", "left_knee", "right_hip", "right_knee"))


@pytest.mark.parametrize("case,argv,message,status", [
    ("inf duration", ["--duration", "inf"], "argument --duration: must be a finite number > 0 s, got 'inf'", 2),
    ("nan duration", ["--duration", "nan"], "argument --duration: must be a finite number > 0 s, got 'nan'", 2),
    ("ms for s", ["--duration", "1e6"], "argument --duration: '1e6' s is longer than a day", 2),
    ("baud 0", ["--baud", "0"], "argument --baud: the baud rate must lie within 1200 .. 4000000, got '0'", 2),
    ("heartbeat inf", ["--heartbeat", "inf"], "argument --heartbeat: must be a finite number > 0 s", 2),
    ("binary calibration", ["--calibration", "BIN"], "calibration file is not UTF-8 text (byte 0x89", 1),
    ("gain abc", ["--calibration", "CAL:left_knee: {gain: abc, offset_deg: 0}"],
     "joints.left_knee.gain: 'abc' is not a finite number", 1),
    ("gain -0.0", ["--calibration", "CAL:left_knee: {gain: -0.0, offset_deg: 0}"],
     "joints.left_knee.gain: -0.0 is outside 0.5 .. 2", 1),
    ("duplicate joint", ["--calibration", "CAL:left_hip: {gain: 1.5, offset_deg: 0}"],
     "duplicate key 'left_hip' (first given at line 4)", 1),
    ("hip 200 / knee 0", ["TABLE:200,0,0,180"],
     "row 2, left_hip: 200 deg is outside the joint's mechanical range -90 .. 90 deg", 1),
    ("knee past straight", ["TABLE:0,180,0,181"],
     "row 2, right_knee: 181 deg is outside the joint's mechanical range 60 .. 180 deg", 1),
])
def test_run_refuses_bad_input_before_any_work(case, argv, message, status, tmp_path, capsys):
    table = tmp_path / "table.csv"
    table.write_text("left_hip_deg,left_knee_deg,right_hip_deg,right_knee_deg\n0,180,0,180\n")
    extra = []
    for a in argv:
        if a == "BIN":
            (tmp_path / "cal.yaml").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)))
            a = str(tmp_path / "cal.yaml")
        elif a.startswith("CAL:"):
            (tmp_path / "cal.yaml").write_text(CAL_HEADER + CAL_OK.replace("  left_knee: {gain: 1.0, offset_deg: 0.0}\n", "")
                                               + "  " + a[4:] + "\n")
            a = str(tmp_path / "cal.yaml")
        elif a.startswith("TABLE:"):
            table.write_text("left_hip_deg,left_knee_deg,right_hip_deg,right_knee_deg\n" + a[6:] + "\n0,180,0,180\n")
            continue
        extra.append(a)
    if "--duration" not in extra:
        extra += ["--duration", "1"]
    out = tmp_path / "out"
    assert main(["hw", "run", "--port", "virtual", "--mode", "table", str(table), "--out", str(out), *extra]) == status
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert not out.exists()  # refused before any output (and before any robot was started)


@pytest.mark.parametrize("argv,message", [
    (["--knee-deg", "110", "200"], "--knee-deg 110 200: needs LO < HI inside the knees' mechanical range 60 .. 180 deg"),
    (["--hip-deg", "30", "-30"], "--hip-deg 30 -30: needs LO < HI inside the hips' mechanical range -90 .. 90 deg"),
    (["--hip-deg", "-30", "30", "--levels", "1"], "argument --levels: --levels must lie within 2 .. 50, got '1'"),
    (["--settle", "0.5", "--hold", "0.5"], "--settle (0.5 s) must be shorter than --hold (0.5 s)"),
])
def test_calibrate_refuses_a_sweep_it_cannot_do_before_starting_a_robot(argv, message, tmp_path, capsys):
    out = tmp_path / "cal"
    assert main(["hw", "calibrate", "--port", "virtual", "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_compare_out_naming_a_file_is_refused_before_reading_anything(tmp_path, capsys):
    (tmp_path / "taken").write_text("x")
    assert main(["hw", "compare", str(tmp_path / "nothere.mcap"), str(tmp_path), "--out", str(tmp_path / "taken")]) == 2
    err = capsys.readouterr().err.strip()
    assert "--out" in err and "exists and is not a directory" in err and len(err.splitlines()) == 1


def test_a_fit_that_would_make_a_joint_unusable_is_not_written(tmp_path):
    """A dead knee: the sweep moved every joint but one, whose potentiometer stayed put (gain -0.0)."""
    from cpg.errors import UserError
    from cpg.hardware.calibrate import SweepSettings, fit, load_calibration, write_calibration

    commanded = np.tile(np.linspace(110, 175, 6)[:, None], (1, 4))
    measured = commanded * 1.02 + 1.0
    measured[:, 1] = 135.0  # left knee never moved
    joints = fit(commanded, measured)
    assert abs(joints["left_knee"]["gain"]) < 1e-9 and joints["left_hip"]["gain"] == pytest.approx(1.02)
    with pytest.raises(UserError, match=r"joints.left_knee.gain: -?0.0 is outside 0.5 .. 2.*unusable"):
        write_calibration(tmp_path / "calibration.yaml", joints, {}, None, SweepSettings())
    assert not (tmp_path / "calibration.yaml").exists() and not (tmp_path / "calibration.h").exists()
    measured[:, 1] = commanded[:, 1] * 0.98 - 2.0  # a working knee: written, and read back to the same numbers
    joints = fit(commanded, measured)
    write_calibration(tmp_path / "calibration.yaml", joints, {}, None, SweepSettings())
    back = load_calibration(tmp_path / "calibration.yaml")
    assert back["left_knee"]["gain"] == pytest.approx(0.98, abs=1e-6)
    assert back["left_knee"]["offset_deg"] == pytest.approx(-2.0, abs=1e-4)


def test_the_hosts_mechanical_stops_are_the_firmwares():
    """The host refuses what the firmware would clamp: one set of stops, written twice (Python and C)."""
    import re
    from pathlib import Path

    from cpg.hardware.plan import joint_range_deg
    from cpg.hardware.protocol import JOINTS

    text = (Path(__file__).resolve().parents[1] / "firmware" / "link" / "protocol.h").read_text()

    def cdeg(name):
        return [int(v) for v in re.search(rf"#define {name}\s*\{{([^}}]*)\}}", text).group(1).split(",")]

    assert cdeg("LINK_MECH_MIN_CDEG") == [round(joint_range_deg(j)[0] * 100) for j in JOINTS]
    assert cdeg("LINK_MECH_MAX_CDEG") == [round(joint_range_deg(j)[1] * 100) for j in JOINTS]


from hypothesis import example, given, settings, strategies as st  # noqa: E402

_VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**30, 10**30), st.booleans(),
                    st.none(), st.text(max_size=8), st.lists(st.integers(), max_size=2),
                    st.sampled_from(["-0.0", "1e400", ".nan", "0x10", "!!python/none", "{a: 1}", "[1, 2]"]))
_JOINT_KEYS = st.sampled_from(["left_hip", "left_knee", "right_hip", "right_knee", "left_elbow", "left_hip"])


@settings(max_examples=150, deadline=None, derandomize=True)
@given(entries=st.lists(st.tuples(_JOINT_KEYS, st.dictionaries(st.sampled_from(["gain", "offset_deg", "bias"]), _VALUES,
                                                                max_size=3)), max_size=6),
       noise=st.one_of(st.none(), st.binary(min_size=1, max_size=40)))
@example(entries=[(j, {"gain": 1.25, "offset_deg": -20.0}) for j in ("left_hip", "left_knee", "right_hip", "right_knee")],
         noise=None)
def test_any_damaged_calibration_is_read_or_refused_in_one_user_error(tmp_path_factory, entries, noise):
    """A calibration file as a user might damage it: read into four joints within the firmware's ranges,
    or refused with a UserError naming the file (never another exception)."""
    import yaml as pyyaml

    from cpg.errors import UserError
    from cpg.hardware.calibrate import GAIN_RANGE, MAX_OFFSET_DEG, load_calibration

    lines = [CAL_HEADER.rstrip("\n")]
    for joint, values in entries:
        body = ", ".join(f"{k}: {v if isinstance(v, str) else pyyaml.safe_dump(v, default_flow_style=True).strip().removesuffix('...').strip()}"
                         for k, v in values.items())
        lines.append(f"  {joint}: {{{body}}}")
    path = tmp_path_factory.mktemp("cal") / "calibration.yaml"
    data = ("\n".join(lines) + "\n").encode()
    path.write_bytes(data if noise is None else data[: len(data) // 2] + noise + data[len(data) // 2:])
    try:
        joints = load_calibration(path)
    except UserError as exc:
        assert str(path) in str(exc) and "\n" not in str(exc)
        return
    assert sorted(joints) == sorted(["left_hip", "left_knee", "right_hip", "right_knee"])
    for v in joints.values():
        assert GAIN_RANGE[0] <= v["gain"] <= GAIN_RANGE[1] and abs(v["offset_deg"]) <= MAX_OFFSET_DEG


_CELLS = st.one_of(st.floats(min_value=-400, max_value=400), st.sampled_from(["", "x", "nan", "inf", "1e400", '"1,2"', "-0"]))


@settings(max_examples=120, deadline=None, derandomize=True)
@given(header=st.lists(st.sampled_from(["left_hip_deg", "left_knee_deg", "right_hip_deg", "right_knee_deg", "tick"]),
                       min_size=0, max_size=6),
       rows=st.lists(st.lists(_CELLS, min_size=0, max_size=6), max_size=5),
       noise=st.one_of(st.none(), st.binary(min_size=1, max_size=20)))
@example(header=["left_hip_deg", "left_knee_deg", "right_hip_deg", "right_knee_deg"], rows=[[10.0, 150.0, -10.0, 170.0]],
         noise=None)
def test_any_damaged_playback_table_is_read_or_refused_in_one_user_error(tmp_path_factory, header, rows, noise):
    """What the robot is sent: a table inside the mechanical stops, or one UserError naming the file."""
    from cpg.errors import UserError
    from cpg.hardware.plan import joint_range_deg, load_table
    from cpg.hardware.protocol import JOINTS

    text = ",".join(header) + "\n" + "".join(",".join(map(str, r)) + "\n" for r in rows)
    data = text.encode() if noise is None else text.encode()[: len(text) // 2] + noise + text.encode()[len(text) // 2:]
    path = tmp_path_factory.mktemp("table") / "table.csv"
    path.write_bytes(data)
    try:
        plan = load_table(path)
    except UserError as exc:
        assert str(path) in str(exc) and "\n" not in str(exc)
        return
    assert len(plan.angles_deg) > 0 and np.all(np.isfinite(plan.angles_deg))
    for k, j in enumerate(JOINTS):
        lo, hi = joint_range_deg(j)
        assert np.all((plan.angles_deg[:, k] >= lo) & (plan.angles_deg[:, k] <= hi))
    plan.table_cdeg()
