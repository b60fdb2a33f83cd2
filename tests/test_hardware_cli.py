"""`cpg hw` bad input: one line on stderr, no traceback; exit 2 for bad arguments, 1 for bad files
and ports (cpg.cli's convention). No robot is needed."""

import pytest

from cpg.cli import main


@pytest.mark.parametrize("argv,message,status", [
    (["hw", "run", "--port", "virtual", "--mode", "table", "nothere.csv", "--duration", "1", "--out", "OUT"],
     "cannot read the playback table", 1),
    (["hw", "run", "--port", "virtual", "--mode", "table", "TABLE", "--duration", "0", "--out", "OUT"],
     "--duration must be > 0", 2),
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
