"""The virtual RedBot on the physics plant is reproducible run to run (issue 23; the brief: same config, same bits).

Two runs of the same closed-loop controller (its commands depend on what the sensors read, seeded ADC noise
included) through `--plant physics`, the host connecting at once in one and 0.6 s later in the other: the
firmware idles a different number of ticks before START, yet the plant's rows from START (plant.csv) and the
recording (run.mcap: every topic, every sample, the AFTER_STOP_TICKS idle ones after STOP included) agree bit for
bit and in full: the run is SECONDS / 20 ms ticks long in both (the host sends STOP on the sample of the last
tick, not on its wall clock). Oracle: the other run, the planned tick count, and Simulator.run of the pulses
the firmware set, from START. On a scripted link: a lost last-tick sample still ends the run (on the next
one), and samples that stop coming end it at the wall-clock cap, reported incomplete.
"""

import queue
import time
from pathlib import Path

import numpy as np
import pandas as pd

from cpg.hardware import protocol as p
from cpg.hardware.link import Link, open_port
from cpg.hardware.physics_plant import PhysicsPlant, SensorSettings
from cpg.hardware.journal import read_journal
from cpg.hardware.plan import Plan, load_controller_plan
from cpg.hardware.session import AFTER_STOP_TICKS, RetuneStep, run_session, run_status
from cpg.hardware.virtual import VirtualRobot, make_physics_plant
from cpg.physics import Commands
from cpg.record import read_mcap

ROOT = Path(__file__).resolve().parents[1]
CLOSED = ROOT / "tests" / "data" / "firmware" / "human_closed_loop_controller.yaml"
SECONDS = 2.0
N_TICKS = 100  # SECONDS / 20 ms


def one_run(out: Path, connect_after_s: float) -> pd.DataFrame:
    plant = PhysicsPlant(make_physics_plant().sim, SensorSettings(adc_noise_counts=2.0, seed=11))
    with VirtualRobot("host", plant="physics", physics_plant=plant, controller=CLOSED, core_format="float64") as robot:
        time.sleep(connect_after_s)  # the robot idles (and its plant stands) until the host starts the run
        with Link(open_port(robot.port)) as link:
            outcome = run_session(link, load_controller_plan(CLOSED, SECONDS), SECONDS, out,
                                  retune=[RetuneStep(0.0, "drive", 1.5), RetuneStep(1.0, "drive", 0.5)])  # the second on tick 50's sample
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


def recording(mcap: Path) -> dict[str, np.ndarray]:
    """Every series of run.mcap (times and values), by topic."""
    rec = read_mcap(mcap)
    out = {"joints/t": rec.joints.t, **{f"joints/{k}": v for k, v in rec.joints.values.items()}}
    for topic, series in rec.scalars.items():
        out[f"{topic}/t"] = series.t
        out.update({f"{topic}/{k}": v for k, v in series.values.items()})
    return out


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
    assert len(ra) == len(rb) == N_TICKS  # the run's length is its ticks: the same in both, the planned number
    pd.testing.assert_frame_equal(ra, rb, check_exact=True)
    assert ra[[f"{j}_deg" for j in p.JOINTS]].std().min() > 1.0  # the legs moved: the equality means something
    # after STOP the plant steps on (the legs straighten) until the test closes it: the same rows in both, as far as both ran
    ta, tb = (x.iloc[i:].drop(columns="plant_tick").reset_index(drop=True) for x, i in ((a, idle[0]), (b, idle[1])))
    k = min(len(ta), len(tb))
    assert k >= N_TICKS + AFTER_STOP_TICKS
    pd.testing.assert_frame_equal(ta.iloc[:k], tb.iloc[:k], check_exact=True)

    ja, jb = running_joints(tmp_path / "a" / "run.mcap"), running_joints(tmp_path / "b" / "run.mcap")
    assert np.array_equal(ja["run_tick"], np.arange(N_TICKS)) and np.array_equal(jb["run_tick"], np.arange(N_TICKS))
    fa, fb = recording(tmp_path / "a" / "run.mcap"), recording(tmp_path / "b" / "run.mcap")
    assert sorted(fa) == sorted(fb)
    for key in fa:  # in full: the run's samples and the idle ones after STOP
        np.testing.assert_array_equal(fa[key], fb[key], err_msg=key)
    assert len(fa["/hardware/link/t"]) == N_TICKS + AFTER_STOP_TICKS
    for key in ("/hardware/drive/t", "/hardware/drive/drive"):  # the re-tuning too, on a tick, not a wall-clock time
        assert len(fa[key]) == 2, key

    # the oracle: the plant's trajectory from START is Simulator.run of the pulses the firmware set (to plant.csv's 6 decimals)
    s0 = idle[0]
    angles = np.array([[p.pulse_to_deg(float(v), j) for j, v in enumerate(row)]
                       for row in a[[f"pulse_us_{j}" for j in p.JOINTS]].to_numpy()[s0:]])
    traj = make_physics_plant().sim.run(Commands(angles, 0.02))
    at = slice(traj.steps_per_tick - 1, None, traj.steps_per_tick)
    np.testing.assert_allclose(a[[f"{j}_deg" for j in p.JOINTS]].to_numpy()[s0:], traj.joint_deg[at], rtol=0, atol=5e-7)


class ScriptedLink:
    """What `run_session` uses of a `Link`: a robot that answers at once and streams the given ticks' samples (one
    per wait, none once they are spent), so the run's end is told by the samples alone; the ACKs carry the last tick."""

    disconnected = False

    class stats:
        bad_frames = retries = 0

    def __init__(self, ticks: list[int], running_until: int) -> None:
        self.script = [p.Sample(k, k - 1, p.STATE_TABLE if k <= running_until else p.STATE_IDLE,
                                p.REASON_RUNNING if k <= running_until else p.REASON_HOST_STOP, 0, 0,
                                (512,) * 4, (1500,) * 4, (0, 13500, 0, 13500), 0) for k in ticks]
        self.tick, self.samples = 0, self
        self.sent: list[tuple[int, int]] = []  # (message type, the last tick streamed when it was sent)

    def handshake(self):
        return p.HelloReply(3, 4, 64, 20000, 0, 0, "scripted")

    def command(self, kind, body=b""):
        self.sent.append((kind, self.tick))
        state = p.STATE_IDLE if kind == p.STOP else p.STATE_TABLE  # running on, its samples lost on the link
        return p.Ack(kind, 0, state, p.REASON_RUNNING, self.tick, 0, 0)

    def get(self, timeout):
        if not self.script or not any(kind == p.START for kind, _ in self.sent):
            time.sleep(timeout)
            raise queue.Empty
        s = self.script.pop(0)
        self.tick = s.tick
        return (0.02 * s.tick, s)

    def drain_samples(self):
        return []

    def drain_events(self):
        return []


def scripted_run(tmp_path, ticks, running_until, seconds=0.2):
    link = ScriptedLink(ticks, running_until)
    plan = Plan("table", "constructed", np.tile((0.0, 135.0, 0.0, 135.0), (3, 1)), cyclic=True)
    return link, run_session(link, plan, seconds, tmp_path, record=False)


def test_the_run_ends_on_the_sample_of_its_last_tick_even_if_that_one_is_lost(tmp_path):
    n = 10  # 0.2 s of 20 ms ticks; tick n's sample (the run's last) is lost: STOP goes at the next one's
    link, outcome = scripted_run(tmp_path, [k for k in range(1, n + 8) if k != n], running_until=n + 1)
    assert outcome.ended == "duration" and outcome.lost == 1
    assert [tick for kind, tick in link.sent if kind == p.STOP][-1] == n + 1
    kept = read_journal(tmp_path).samples["tick"]  # the run and AFTER_STOP_TICKS after STOP's tick, no more
    assert np.array_equal(kept, [k for k in range(1, n + 2 + AFTER_STOP_TICKS) if k != n])
    assert run_status(read_journal(tmp_path).events)[0]


def test_samples_that_stop_coming_end_the_run_at_the_wall_clock_cap_as_a_defect(tmp_path):
    link, outcome = scripted_run(tmp_path, list(range(1, 8)), running_until=7)  # 7 of 10 ticks, then silence
    assert outcome.ended.startswith("wall-clock cap: 7 of 10 ticks") and outcome.robot_stopped
    assert not run_status(read_journal(tmp_path).events)[0]
