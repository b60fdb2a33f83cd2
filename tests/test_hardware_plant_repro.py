"""The virtual RedBot on the physics plant is reproducible run to run (issue 23; the brief: same config, same bits).

Two runs of the same closed-loop controller (its commands depend on what the sensors read, seeded ADC noise
included) through `--plant physics`, the host connecting at once in one and 0.6 s later in the other: the
firmware idles a different number of ticks before START, yet the plant's rows from START (plant.csv) and the
recording's joint data (run.mcap) agree bit for bit over the ticks both runs ran (the host's STOP comes on
its wall clock, so the runs' lengths may differ by a tick or two). Oracle: the other run, and Simulator.run
of the pulses the firmware set, from START.
"""

import time
from pathlib import Path

import numpy as np
import pandas as pd

from cpg.hardware import protocol as p
from cpg.hardware.link import Link, open_port
from cpg.hardware.physics_plant import PhysicsPlant, SensorSettings
from cpg.hardware.plan import load_controller_plan
from cpg.hardware.session import RetuneStep, run_session
from cpg.hardware.virtual import VirtualRobot, make_physics_plant
from cpg.physics import Commands
from cpg.record import read_mcap

ROOT = Path(__file__).resolve().parents[1]
CLOSED = ROOT / "tests" / "data" / "firmware" / "human_closed_loop_controller.yaml"
SECONDS = 2.0


def one_run(out: Path, connect_after_s: float) -> pd.DataFrame:
    plant = PhysicsPlant(make_physics_plant().sim, SensorSettings(adc_noise_counts=2.0, seed=11))
    with VirtualRobot("host", plant="physics", physics_plant=plant, controller=CLOSED, core_format="float64") as robot:
        time.sleep(connect_after_s)  # the robot idles (and its plant stands) until the host starts the run
        with Link(open_port(robot.port)) as link:
            outcome = run_session(link, load_controller_plan(CLOSED, SECONDS), SECONDS, out,
                                  retune=[RetuneStep(0.0, "drive", 1.5)])
        robot.plant_loop.close()
        assert robot.plant_loop.error is None
        robot.plant_loop.write_csv(out / "plant.csv")
    assert outcome.ended == "duration" and outcome.lost == 0, outcome
    return pd.read_csv(out / "plant.csv")


def from_start(plant: pd.DataFrame) -> pd.DataFrame:
    """The rows of the run: from the first running tick to the last running one."""
    running = plant.firmware_state.to_numpy() == p.STATE_CPG
    first, last = int(np.argmax(running)), len(running) - 1 - int(np.argmax(running[::-1]))
    assert running[first:last + 1].all()
    return plant.iloc[first:last + 1].drop(columns="plant_tick").reset_index(drop=True)


def running_joints(mcap: Path) -> dict[str, np.ndarray]:
    rec = read_mcap(mcap)
    link = rec.scalars["/hardware/link"]
    keep = link.values["state"] == p.STATE_CPG
    out = {"t": link.t[keep], "run_tick": link.values["run_tick"][keep]}
    for topic in ("/hardware/commanded", "/hardware/adc", "/hardware/pulse", "/hardware/switches"):
        series = rec.scalars[topic]
        np.testing.assert_array_equal(series.t, link.t)
        out.update({f"{topic}/{k}": v[keep] for k, v in series.values.items()})
    np.testing.assert_array_equal(rec.joints.t, link.t)
    out.update({f"measured/{k}": v[keep] for k, v in rec.joints.values.items()})
    return out


def test_two_runs_agree_from_start_whenever_the_host_connects(tmp_path):
    a = one_run(tmp_path / "a", 0.0)
    b = one_run(tmp_path / "b", 0.6)
    idle = [int(np.argmax(x.firmware_state.to_numpy() != p.STATE_IDLE)) for x in (a, b)]
    assert idle[1] >= idle[0] + 20, idle  # b idled at least 0.4 s longer: its robot stood longer before START
    for x in (a, b):  # standing: never stepped, the same state in every idle row
        joints = x[[f"{j}_deg" for j in p.JOINTS]].to_numpy()
        assert (joints[:idle[1] if x is b else idle[0]] == joints[0]).all()
    ra, rb = from_start(a), from_start(b)
    n = min(len(ra), len(rb))
    assert n >= 0.5 * SECONDS / 0.02  # most of the run
    pd.testing.assert_frame_equal(ra.iloc[:n], rb.iloc[:n], check_exact=True)
    assert ra.iloc[:n][[f"{j}_deg" for j in p.JOINTS]].std().min() > 1.0  # the legs moved: the equality means something

    ja, jb = running_joints(tmp_path / "a" / "run.mcap"), running_joints(tmp_path / "b" / "run.mcap")
    m = min(len(ja["t"]), len(jb["t"]))
    assert m >= n - 2 and np.array_equal(ja["run_tick"][:m], np.arange(m))
    for key in ja:
        np.testing.assert_array_equal(ja[key][:m], jb[key][:m], err_msg=key)

    # the oracle: the plant's trajectory from START is Simulator.run of the pulses the firmware set (to plant.csv's 6 decimals)
    s0 = idle[0]
    angles = np.array([[p.pulse_to_deg(float(v), j) for j, v in enumerate(row)]
                       for row in a[[f"pulse_us_{j}" for j in p.JOINTS]].to_numpy()[s0:]])
    traj = make_physics_plant().sim.run(Commands(angles, 0.02))
    at = slice(traj.steps_per_tick - 1, None, traj.steps_per_tick)
    np.testing.assert_allclose(a[[f"{j}_deg" for j in p.JOINTS]].to_numpy()[s0:], traj.joint_deg[at], rtol=0, atol=5e-7)
