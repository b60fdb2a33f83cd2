"""cpg.hardware.compare's three-way comparison (plan, physics, robot) and Figure 45's mis-scaled knee on the plant.

Oracles: recordings built here whose answers are known by construction (a copy compares to zero, a copy
shifted by two 20 ms ticks lags 40 ms all run long), the standard topics' own JSON twins (the protobuf
decoder), and the plant without the fault (the mis-scaled knee keeps the swing foot on the floor longer)."""

from pathlib import Path

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.hardware import protocol as p
from cpg.hardware.compare import knee_fault_link_effect, read_standard, three_way, write_three_way
from cpg.hardware.faults import MiscaledJoint
from cpg.hardware.physics_plant import PhysicsPlant, SensorSettings
from cpg.physics import Simulator
from cpg.record import Recorder, read_mcap, run_metadata
from cpg.robot import load_geometry, load_servos

ROOT = Path(__file__).resolve().parents[1]
T = 0.02
N = 300


def _gait(k):
    phase = 2 * np.pi * k / 35
    return {"left_hip": 20 * np.sin(phase), "left_knee": 180 - 40 * np.clip(np.sin(phase), 0, None),
            "right_hip": -20 * np.sin(phase), "right_knee": 180 - 40 * np.clip(-np.sin(phase), 0, None)}


def _write(path, source, shift=0, *, measured=True, switches=True, sha="abc", lag=0):
    """A recording of the gait on the standard topics; its commands `shift` ticks late, measured `lag` ticks behind them."""
    k = np.arange(N)
    cmd = _gait(k - shift)
    meta = {**run_metadata("t", source=source), "controller_sha256": sha}
    with Recorder(path, None, source=source, metadata=meta) as rec:
        if source == "sim":
            rec.log_joint_angles(k * T, cmd)
        else:
            rec.log_joint_states(k * T, "commanded", cmd)
            if measured:
                rec.log_joint_angles(k * T, _gait(k - shift - lag))
            if switches:
                left = (np.sin(2 * np.pi * (k - shift) / 35) < 0).astype(int)
                rec.log_sensors(k * T, switches={"left_foot": left, "right_foot": 1 - left, "left_shin": 0 * k, "right_shin": 0 * k})
    return path


def _table(rows):
    return {(r["quantity"], r["item"]): r for r in rows}


def test_standard_topics_decode_to_the_json_twins(tmp_path):
    rec = _write(tmp_path / "run.mcap", "hardware", lag=1)
    body = read_standard(rec, ("/joints/commanded", "/joints/measured"))
    twin = read_mcap(rec).joints  # /hardware/joints: the measured angles in deg, JSON
    t, measured = body.joints["measured"]
    np.testing.assert_allclose(t, twin.t, atol=1e-9)
    for j in p.JOINTS:
        np.testing.assert_allclose(measured[j], twin.values[j], atol=1e-9)


def test_identical_recordings_compare_to_zero(tmp_path):
    plan = _write(tmp_path / "plan.mcap", "sim")
    body = _write(tmp_path / "physics.mcap", "physics")
    robot = _write(tmp_path / "run.mcap", "hardware")
    t = _table(three_way(plan, body, robot, settle_s=0.5))
    for j in p.JOINTS:
        for k in ("physics", "robot", "robot_vs_physics"):
            assert t[("tracking rms (measured - commanded)", j)][k] == pytest.approx(0.0, abs=1e-9)
        for part in ("start", "end"):
            assert t[(f"commands' lag behind the plan ({part} third)", j)]["robot"] == pytest.approx(0.0, abs=1e-6)
        assert t[("commands - plan rms (time bases aligned)", j)]["robot"] == pytest.approx(0.0, abs=1e-9)
    # one touch-down per 35-tick period per foot, by construction
    for foot in ("left_foot", "right_foot"):
        assert t[("touch-downs per period", foot)]["robot"] == pytest.approx(1.0, abs=0.1)
    assert t[("gait period (plan's left hip)", "")]["plan"] == pytest.approx(35 * T, abs=1e-9)
    write_three_way(three_way(plan, body, robot), tmp_path / "c.csv", tmp_path / "c.md")
    assert (tmp_path / "c.md").read_text().count("\n") > 20


def test_robot_two_ticks_late_lags_40_ms_start_and_end(tmp_path):
    plan = _write(tmp_path / "plan.mcap", "sim")
    body = _write(tmp_path / "physics.mcap", "physics")
    robot = _write(tmp_path / "run.mcap", "hardware", shift=2, lag=1)
    t = _table(three_way(plan, body, robot))
    for j in p.JOINTS:
        for part in ("start", "end"):
            assert t[(f"commands' lag behind the plan ({part} third)", j)]["robot"] == pytest.approx(40.0, abs=1.0)
            assert t[(f"commands' lag behind the plan ({part} third)", j)]["physics"] == pytest.approx(0.0, abs=1.0)
        assert t[("servo lag (measured behind commanded)", j)]["robot"] == pytest.approx(20.0, abs=1.0)
        # aligned by its time base (2 ticks), the robot's commands are the plan's, its angles the physics' one tick later
        assert t[("commands - plan rms (time bases aligned)", j)]["robot"] == pytest.approx(0.0, abs=1e-9)
        lagged = _gait(np.arange(N) - 1)[j] - _gait(np.arange(N))[j]
        assert t[("tracking rms (measured - commanded)", j)]["robot_vs_physics"] == pytest.approx(
            np.sqrt(np.mean(lagged[: N - 2] ** 2)), rel=1e-6)
    assert t[("time base: commands' lag behind the plan (whole run)", "")]["robot"] == 2.0


def test_missing_topics_and_other_controllers_are_one_line_errors(tmp_path):
    plan = _write(tmp_path / "plan.mcap", "sim")
    body = _write(tmp_path / "physics.mcap", "physics")
    for kw, topic in (({"measured": False}, "/joints/measured"), ({"switches": False}, "/sensors/switches")):
        robot = _write(tmp_path / f"run_{topic.replace('/', '_')}.mcap", "hardware", **kw)
        with pytest.raises(UserError, match=f"no {topic} recorded") as e:
            three_way(plan, body, robot)
        assert "\n" not in str(e.value)
    with pytest.raises(UserError, match="different controllers"):
        three_way(plan, body, _write(tmp_path / "other.mcap", "hardware", sha="def"))
    with pytest.raises(UserError, match="no /joints/commanded"):
        three_way(_empty(tmp_path), body, body)


def _empty(tmp_path):
    path = tmp_path / "empty.mcap"
    with Recorder(path, None, source="sim", metadata=run_metadata("t", source="sim")) as rec:
        rec.log_scalars(np.arange(3) * T, "x", {"a": np.zeros(3)})
    return path


@pytest.fixture(scope="module")
def sim():
    return Simulator(load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv"),
                     load_servos(ROOT / "data" / "thesis" / "table01_servos.csv"))


def _pulses(deg):
    return np.rint(p.PULSE_CENTRE_US + (np.asarray(deg) - np.asarray(p.NEUTRAL_DEG)) * p.PULSE_US_PER_DEG).astype(np.int64)


def test_miscaled_knee_maps_120_to_140():
    seen = {}

    class Plant:
        def set_pulse(self, j, us):
            seen[j] = us

    m = MiscaledJoint(Plant(), "right_knee", 120.0, 140.0)
    for deg, reached in ((120.0, 140.0), (180.0, 180.0), (150.0, 160.0)):
        m.set_pulse(3, int(_pulses([0, 180, 0, deg])[3]))
        assert seen[3] == _pulses([0, 180, 0, reached])[3]
    m.set_pulse(1, 1234)
    assert seen[1] == 1234  # the other joints pass untouched
    with pytest.raises(UserError, match="joints are"):
        MiscaledJoint(Plant(), "tail", 120, 140)


def test_knee_fault_on_the_plant_keeps_the_swing_foot_down_longer(sim):
    """3 s of a stepping pattern whose swing knee bends to 120 deg: mis-scaled to 140, the right foot is on the
    floor in more of its commanded swing (the skimming foot of Figure 45) than with the correct knee."""
    from cpg.physics.metrics import commanded_swing
    from cpg.physics.simulate import Commands

    k = np.arange(150)
    phase = 2 * np.pi * k / 50
    deg = np.stack([20 * np.sin(phase), 180 - 60 * np.clip(np.sin(phase), 0, None), -20 * np.sin(phase),
                    180 - 60 * np.clip(-np.sin(phase), 0, None)], axis=1)
    swing = commanded_swing(Commands(deg, T), load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv"), 0.005)[:, 1]
    swing[:25] = False  # the first half period: the robot lands on its feet

    def right_foot_in_swing(faulty):
        plant = PhysicsPlant(sim, SensorSettings(adc_noise_counts=0.0), start_deg=deg[0])
        plant = MiscaledJoint(plant, "right_knee", 120.0, 140.0) if faulty else plant
        closed = []
        for row in _pulses(deg):
            for j in range(4):
                plant.set_pulse(j, int(row[j]))
            plant.advance_tick()
            closed.append(plant.switches() >> 1 & 1)
        return float(np.mean(np.array(closed)[swing]))

    faulty, correct = right_foot_in_swing(True), right_foot_in_swing(False)
    assert faulty > correct + 0.05, (faulty, correct)


def test_knee_fault_link_effect_of_a_run_with_itself_is_nil(tmp_path):
    robot = _write(tmp_path / "run.mcap", "hardware")
    e = knee_fault_link_effect(robot, robot)
    assert e["scuffs_per_s_faulty"] == e["scuffs_per_s_correct"]
    np.testing.assert_equal(e["swing_contact_share_faulty"], e["swing_contact_share_correct"])
    assert e["other_hip_bump_deg"] == 0.0


def test_cli_compare_with_physics_writes_table_and_figure(tmp_path, capsys):
    from cpg.cli import main

    plan = _write(tmp_path / "plan.mcap", "sim")
    body = _write(tmp_path / "physics.mcap", "physics")
    robot = _write(tmp_path / "run.mcap", "hardware", shift=2)
    out = tmp_path / "cmp"
    assert main(["hw", "compare", str(plan), str(robot), "--physics", str(body), "--out", str(out)]) == 0
    rows = (out / "compare_three.csv").read_text().splitlines()
    assert rows[0] == "quantity,item,unit,plan,physics,robot,robot_vs_physics" and len(rows) > 25
    assert "time base: commands' lag behind the plan (whole run),,ticks,,0,2," in rows
    assert (out / "fig_three.png").stat().st_size > 10_000 and (out / "compare_three.md").exists()
    capsys.readouterr()
    bare = _write(tmp_path / "bare.mcap", "physics", switches=False)
    assert main(["hw", "compare", str(plan), str(robot), "--physics", str(bare)]) == 1
    err = capsys.readouterr().err.strip()
    assert "no /sensors/switches recorded" in err and len(err.splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize("extra, message", [
    ([], "--miscale mis-scales a servo of the physics plant: it needs --plant physics"),
    (["--plant", "physics"], "expected JOINT:COMMANDED_DEG:REACHED_DEG"),
])
def test_cli_miscale_errors_are_one_line(extra, message, tmp_path, capsys):
    from cpg.cli import main

    table = tmp_path / "table.csv"
    table.write_text("left_hip_deg,left_knee_deg,right_hip_deg,right_knee_deg\n0,180,0,180\n")
    miscale = "right_knee:120:140" if not extra else "right_knee:x"
    assert main(["hw", "run", "--port", "virtual", "--miscale", miscale, *extra, "--mode", "table", str(table),
                 "--duration", "1", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
