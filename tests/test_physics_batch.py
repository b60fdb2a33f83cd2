"""The batched evaluator (cpg.physics.batch) against the single-run driver: the same bits, member by member."""

from pathlib import Path

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.physics import Commands, PhysicsSettings, Simulator
from cpg.physics.batch import BatchEvaluator
from cpg.robot import JOINTS, load_geometry, load_servos

ROOT = Path(__file__).resolve().parents[1]
GEO = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")
SERVOS = load_servos(ROOT / "data" / "thesis" / "table01_servos.csv")
TICK = 0.02


def gait(duration_s, f=1.0, amp=20.0, knee=40.0, shift_ticks=0):
    t = np.arange(0, duration_s, TICK) + shift_ticks * TICK
    ph = 2 * np.pi * f * t
    return np.stack([amp * np.sin(ph), 180 - knee * np.clip(np.cos(ph), 0, None),
                     -amp * np.sin(ph), 180 - knee * np.clip(-np.cos(ph), 0, None)], axis=1)


def population(duration_s):
    """Members that differ in amplitude, frequency and phase (one nearly standing still)."""
    return np.stack([gait(duration_s), gait(duration_s, f=1.5, amp=30, knee=50), gait(duration_s, amp=2, knee=5),
                     gait(duration_s, f=0.7, shift_ticks=13)])


def driver_reference(sim, commands):
    """Per member: the driver's trajectory (run on 1 s past a fall) and the index of its last step (the fall or the end)."""
    out = []
    for c in commands:
        traj = sim.run(Commands(c, TICK), stop_after_fall_s=1.0)
        last = len(traj.qpos) - 1 if traj.fell_at_s is None else int(round(traj.fell_at_s / traj.dt_s)) - 1
        out.append((traj, last))
    return out


def assert_same_as_driver(sim, commands, res):
    L = sim.settings.pole_length_m
    for i, (traj, last) in enumerate(driver_reference(sim, commands)):
        spt = traj.steps_per_tick
        done = int(np.isfinite(res.tick_qpos[i, :, 0]).sum())  # the ticks the member completed standing
        assert done == (last + 1) // spt
        np.testing.assert_array_equal(res.tick_qpos[i, :done], traj.qpos[spt - 1 : done * spt : spt])
        np.testing.assert_array_equal(res.final_qpos[i], traj.qpos[last])
        assert res.distance_m[i] == L * traj.qpos[last, sim.yaw]
        assert res.simulated_s[i] == pytest.approx((last + 1) * traj.dt_s, abs=1e-12)
        if traj.fell_at_s is None:
            assert np.isnan(res.fell_at_s[i])
        else:
            assert res.fell_at_s[i] == traj.fell_at_s
        assert res.saturation_pct[i] == pytest.approx(100 * traj.saturated[: last + 1].mean(), rel=1e-12)


@pytest.mark.parametrize("settings", [PhysicsSettings(), PhysicsSettings(pwm_period_s=0.04), PhysicsSettings(pwm_period_s=0.03)],
                         ids=["20ms", "dspic_40ms", "30ms_frames_change_mid_tick"])
def test_open_loop_members_are_bit_identical_to_the_driver(settings):
    sim = Simulator(GEO, SERVOS, settings)
    commands = population(1.5)
    with BatchEvaluator(sim) as batch:
        res = batch.evaluate(commands, record_ticks=True)
    assert not res.fell.any()
    assert len(set(res.distance_m.round(6))) == len(commands)  # the members really differ
    assert_same_as_driver(sim, commands, res)


def test_falling_members_stop_at_their_fall_as_the_driver_sees_it():
    sim = Simulator(GEO, SERVOS, PhysicsSettings(pitch="free"))
    commands = population(1.5)
    with BatchEvaluator(sim) as batch:
        res = batch.evaluate(commands, record_ticks=True)
    assert res.fell.all() and len(set(res.fell_at_s)) > 1  # falls at different steps, some mid-tick
    assert (res.simulated_s == res.fell_at_s).all()
    assert_same_as_driver(sim, commands, res)


def test_threads_do_not_change_the_bits():
    sim = Simulator(GEO, SERVOS, PhysicsSettings(pitch="free"))
    commands = np.concatenate([population(1.0), population(1.0)[:, ::-1]])
    with BatchEvaluator(sim, nthread=1) as one, BatchEvaluator(sim, nthread=2) as two:
        a, b = one.evaluate(commands, record_ticks=True), two.evaluate(commands, record_ticks=True)
    for field in ("distance_m", "fell_at_s", "simulated_s", "saturation_pct", "final_qpos", "tick_qpos"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_a_closed_loop_controller_gives_what_the_driver_gives_on_the_commands_it_produced():
    """The controller reads every member's state each tick; replaying its commands in the driver reproduces the run."""
    sim = Simulator(GEO, SERVOS)
    base = population(1.0)
    seen = []

    def controller(tick, obs):
        seen.append(obs["joint_deg"].shape)
        # a reflex: bend the knees more the lower the hips ride, on top of the open-loop gait
        return base[:, tick] - np.array([0, 1, 0, 1]) * 200.0 * (0.2 - obs["hip_height_m"])[:, None]

    with BatchEvaluator(sim, nthread=2) as batch:
        res = batch.evaluate(controller=controller, initial_deg=base[:, 0], ticks=base.shape[1], record_ticks=True)
    assert seen == [(len(base), len(JOINTS))] * (base.shape[1] - 1)
    assert np.abs(res.commands_deg - base).max() > 1.0  # the feedback acted
    assert_same_as_driver(sim, res.commands_deg, res)


def test_bad_input_is_a_user_error():
    sim = Simulator(GEO, SERVOS)
    with BatchEvaluator(sim) as batch:
        with pytest.raises(UserError, match="expected commands"):
            batch.evaluate(np.zeros((2, 10)))
        with pytest.raises(UserError, match="NaN"):
            batch.evaluate(np.full((1, 3, 4), np.nan))
        with pytest.raises(UserError, match="whole number"):
            batch.evaluate(population(0.2), tick_s=0.0205)
        with pytest.raises(UserError, match="either commands"):
            batch.evaluate()
        with pytest.raises(UserError, match="controller must return"):
            batch.evaluate(controller=lambda tick, obs: np.zeros(3), initial_deg=population(0.2)[:, 0], ticks=3)
    with pytest.raises(UserError, match="nthread"):
        BatchEvaluator(sim, nthread=0)


def test_the_native_servo_law_leaves_other_runs_alone():
    """While a batch runs (its control callback installed), a driver run in the same process gives its usual bits, and the batch too."""
    sim = Simulator(GEO, SERVOS)
    probe = Commands(gait(0.3, f=2.0), TICK)
    reference = sim.run(probe).qpos
    during = []

    def controller(tick, obs):
        if tick == 2:
            during.append(Simulator(GEO, SERVOS).run(probe).qpos)
        return population(0.2)[:, tick]

    with BatchEvaluator(sim) as batch:
        res = batch.evaluate(controller=controller, initial_deg=population(0.2)[:, 0], ticks=10, record_ticks=True)
    assert len(during) == 1
    np.testing.assert_array_equal(during[0], reference)
    assert_same_as_driver(sim, res.commands_deg, res)


def test_a_population_of_controller_files_runs_as_the_driver_runs_each_file():
    """The project's controllers ticked per member in the batch = `controller_commands` of the file through the driver."""
    from cpg.model.controller import load_controller
    from cpg.physics.batch import ControllerPopulation
    from cpg.physics.gaits import controller_commands

    path = ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml"
    duration = 1.0
    reference = controller_commands(path, duration)
    ticks = len(reference.angles_deg)
    fell = []
    for pitch in ("locked", "free"):
        sim = Simulator(GEO, SERVOS, PhysicsSettings(pitch=pitch))
        members = ControllerPopulation([load_controller(path)] * 3)
        with BatchEvaluator(sim, nthread=2) as batch:
            res = batch.evaluate(controller=members, initial_deg=members.initial_deg, ticks=ticks, record_ticks=True)
        fell.append(res.fell.all())
        live_ticks = int(np.isfinite(res.tick_qpos[0, :, 0]).sum())
        np.testing.assert_array_equal(res.commands_deg[:, :live_ticks], np.broadcast_to(reference.angles_deg[:live_ticks], (3, live_ticks, 4)))
        assert_same_as_driver(sim, [reference.angles_deg] * 3, res)
    assert fell == [False, True]  # pitch free: the early stop is exercised too


def test_the_compiled_population_tick_is_the_instances_tick():
    """All members' networks in one compiled call: the same commands as each instance's own `tick()`, tick after tick."""
    from cpg.model.controller import load_controller
    from cpg.physics.batch import ControllerPopulation
    from cpg.sim.backends import make_instance

    controllers = [load_controller(ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml")]
    for ctl in controllers:
        members = ControllerPopulation([ctl] * 3)
        assert members.compiled
        own = make_instance(ctl)
        order = [ctl.joint_names.index(j) for j in JOINTS]
        expected = [own.tick().commands_deg[order] for _ in range(40)]
        np.testing.assert_array_equal(members.initial_deg, np.broadcast_to(expected[0], (3, 4)))
        alive = {"alive": np.array([True, True, True])}
        for k in range(1, 40):
            np.testing.assert_array_equal(members(k, alive), np.broadcast_to(expected[k], (3, 4)))
        assert np.ptp(np.array(expected), axis=0).max() > 1.0  # the network moves the joints
