"""The closed loop in physics (cpg.physics.closed_loop, cpg.physics.sensors, the batch's sensors): issue 22 items 1 and 6."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.model.controller import controller_from_dict, load_controller
from cpg.model.inputs import input_names
from cpg.physics import Commands, PhysicsSettings, Simulator
from cpg.physics.batch import BatchEvaluator, ControllerPopulation
from cpg.physics.closed_loop import run_closed_loop
from cpg.physics.gaits import controller_commands
from cpg.physics.sensors import SensorReader, SensorSettings, adc_counts
from cpg.physics.simulate import Disturbance
from cpg.robot import JOINTS, load_geometry, load_servos

ROOT = Path(__file__).resolve().parents[1]
GEO = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")
SERVOS = load_servos(ROOT / "data" / "thesis" / "table01_servos.csv")
HUMAN = ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml"
DURATION = 2.0
#: every kind of input, all of them doing nothing: zero gains, zero pulse amplitudes
ZERO = [{"name": "left_foot", "gain": {"CPG1": 0.0}, "pulse": {"edge": "rising", "ticks": 3, "amplitude": {"CPG1": 0.0}}},
        {"name": "right_foot", "pulse": {"edge": "falling", "ticks": 2, "amplitude": {"CPG2": 0.0}}},
        {"name": "left_hip_angle", "gain": {"CPG2": 0.0}}, {"name": "right_knee_angle", "gain": {"CPG1": 0.0}},
        {"name": "drive", "gain": {"CPG1": 0.0, "CPG2": 0.0}}]
#: a phase-reset reflex: the left foot's touch-down kicks the first half-centre neuron
REFLEX = [{"name": "left_foot", "pulse": {"edge": "rising", "ticks": 3, "amplitude": {"CPG1": 3000.0}}}]


def with_inputs(sensors, delay_ticks=None):
    data = copy.deepcopy(load_controller(HUMAN).to_dict())
    data["format_version"] = 2
    data["inputs"] = {"sensors": sensors, **({} if delay_ticks is None else {"delay_ticks": delay_ticks})}
    return controller_from_dict(data, "test.yaml")


@pytest.fixture(scope="module")
def sim():
    return Simulator(GEO, SERVOS)


@pytest.fixture(scope="module")
def open_loop(sim):
    commands = controller_commands(HUMAN, DURATION)
    return commands, sim.run(commands)


def assert_same_trajectory(a, b):
    for field in ("t_s", "qpos", "joint_deg", "setpoint_deg", "command_deg", "torque_nm", "contact", "normal_force_n",
                  "slip_speed_m_s", "points_xz"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    assert a.fell_at_s == b.fell_at_s


def test_zero_inputs_run_the_open_loop_bits(sim, open_loop):
    """Zero gains and amplitudes on every kind of input: the open loop's commands through Simulator.run, bit for bit."""
    commands, reference = open_loop
    run = run_closed_loop(sim, with_inputs(ZERO), duration_s=DURATION, drive=1.5, sensors=SensorSettings(adc_noise_counts=2.0))
    np.testing.assert_array_equal(run.commands.angles_deg, commands.angles_deg)
    assert run.commands.t0_s == commands.t0_s
    assert_same_trajectory(run.trajectory, reference)
    # the same spikes as the open-loop instance
    from cpg.sim.backends import make_instance

    inst = make_instance(load_controller(HUMAN))
    raster = np.concatenate([inst.tick().spikes for _ in range(run.ticks)])
    np.testing.assert_array_equal(run.raster, raster)
    assert run.raster.sum() > 100
    # the sample was given (so the zero really multiplied a level) and the currents are +0.0
    assert (run.sensor_levels[1:, run.input_names.index("drive")] == 1.5).all()
    assert np.isfinite(run.sensor_levels[1:, :-1]).all() and np.isnan(run.sensor_levels[0, :-1]).all()
    assert (run.input_currents == 0.0).all() and not np.signbit(run.input_currents).any()


def test_a_reflex_changes_the_run_and_its_commands_replay_open_loop(sim, open_loop):
    """A foot-switch pulse changes the commands; replayed open loop they give the same trajectory (no second physics)."""
    commands, reference = open_loop
    run = run_closed_loop(sim, with_inputs(REFLEX), duration_s=DURATION)
    assert np.abs(run.commands.angles_deg - commands.angles_deg).max() > 5.0
    assert_same_trajectory(sim.run(run.commands), run.trajectory)
    # the pulse: 3000 into CPG1 for 3 ticks, starting the tick after the sample with the rising edge (delay 1)
    foot = run.sensor_levels[:, run.input_names.index("left_foot")]
    rises = np.flatnonzero((foot[1:-1] == 0.0) & (foot[2:] == 1.0)) + 2
    assert len(rises) >= 1
    cpg1 = run.input_currents[:, run.neuron_names.index("CPG1")]
    expected = np.zeros(run.ticks)
    for r in rises:
        expected[r + 1:r + 4] = 3000.0
    np.testing.assert_array_equal(cpg1, expected)


def test_the_sample_is_the_robots_sensors(sim, open_loop):
    """Switches = normal force above the threshold (the driver's own contact scan), angles within one ADC count."""
    commands, reference = open_loop
    settings = SensorSettings(adc_noise_counts=0.0)
    run = run_closed_loop(sim, with_inputs(ZERO), duration_s=DURATION, sensors=settings)
    spt = reference.steps_per_tick
    end_of_tick = np.arange(spt - 1, len(reference.t_s), spt)[: run.ticks - 1]  # the state sample k + 1 was read from
    names = list(run.input_names)
    for foot, leg in enumerate(("left", "right")):
        closed = run.sensor_levels[1:, names.index(f"{leg}_foot")]
        np.testing.assert_array_equal(closed, (reference.normal_force_n[end_of_tick, foot] > settings.switch_threshold_n) * 1.0)
        assert 0 < closed.sum() < len(closed)  # the foot lands and lifts
    assert (run.sensor_levels[1:, names.index("left_shin")] == 0).all() and (run.sensor_levels[1:, names.index("right_shin")] == 0).all()
    one_count = 270.0 / 1023
    for k, j in enumerate(JOINTS):
        err = run.sensor_levels[1:, names.index(f"{j}_angle")] - reference.joint_deg[end_of_tick, k]
        assert np.abs(err).max() <= one_count / 2 + 1e-9  # rounded to the nearest count
    assert names == list(input_names(JOINTS))


def test_sensor_noise_is_seeded_and_the_plant_reads_the_same_model(sim):
    from cpg.hardware.physics_plant import PhysicsPlant

    d = sim.initial_state(np.array([10.0, 170.0, -10.0, 170.0]))
    noisy = [SensorReader(sim, SensorSettings(adc_noise_counts=3.0, seed=s)) for s in (7, 7, 8)]
    a, b, c = ([r.read(d)["left_hip_angle"] for _ in range(50)] for r in noisy)
    assert a == b and a != c
    assert np.std(a) * 1023 / 270 == pytest.approx(3.0, rel=0.35)  # the noise is in counts
    plant = PhysicsPlant(sim, SensorSettings(adc_noise_counts=1.0, seed=3))
    reader = SensorReader(sim, SensorSettings(adc_noise_counts=1.0, seed=3))
    counts, bits = reader.read_counts(plant.d)
    np.testing.assert_array_equal(plant.adc(), counts)
    assert plant.switches() == bits


def test_delay_ticks_returns_an_earlier_reading(sim):
    d0 = sim.initial_state(np.array([0.0, 180.0, 0.0, 180.0]))
    d1 = sim.initial_state(np.array([30.0, 150.0, -30.0, 150.0]))
    r = SensorReader(sim, SensorSettings(adc_noise_counts=0.0, delay_ticks=1))
    first, second, third = r.read(d0), r.read(d1), r.read(d1)
    assert first == second and abs(third["left_hip_angle"] - 30.0) < 0.3 and abs(first["left_hip_angle"]) < 0.3


@pytest.mark.parametrize("nthread,backend", [(1, "numba"), (2, "numba"), (1, "reference")],
                         ids=["compiled_1_thread", "compiled_2_threads", "one_by_one"])
def test_a_batch_member_is_run_closed_loop(nthread, backend):
    """With a push: every member of the batch = run_closed_loop of its controller with its sensor settings, bit for bit
    (the stacked compiled tick with inputs, and each instance's own tick(sample))."""
    sim = Simulator(GEO, SERVOS)
    push = Disturbance(push_n_s=0.6, push_at_s=0.5, push_duration_s=0.1)
    controllers = [with_inputs(REFLEX), with_inputs(ZERO), load_controller(HUMAN)]
    sensors = [SensorSettings(adc_noise_counts=1.0, seed=s) for s in range(3)]
    ticks = 60
    pop = ControllerPopulation(controllers, sensors=sensors, drive=lambda t: 0.5 + t, backend=backend)
    assert pop.compiled == (backend == "numba")
    with BatchEvaluator(sim, nthread=nthread) as batch:
        res = batch.evaluate(controller=pop, initial_deg=pop.initial_deg, ticks=ticks, record_ticks=True, t0_s=0.02,
                             disturbance=push, sensors=sensors)
    assert not res.fell.any()
    finals = []
    for i, ctl in enumerate(controllers):
        run = run_closed_loop(sim, ctl, duration_s=ticks * 0.02, sensors=sensors[i], drive=lambda t: 0.5 + t, disturbance=push,
                              backend=backend)
        traj = run.trajectory
        np.testing.assert_array_equal(res.commands_deg[i], run.commands.angles_deg)
        np.testing.assert_array_equal(res.tick_qpos[i], traj.qpos[traj.steps_per_tick - 1::traj.steps_per_tick])
        np.testing.assert_array_equal(res.final_qpos[i], traj.qpos[-1])
        finals.append(traj.qpos[-1])
    unpushed = run_closed_loop(sim, controllers[2], duration_s=ticks * 0.02)
    assert np.abs(unpushed.trajectory.qpos[-1] - finals[2]).max() > 1e-3  # the push acted
    assert np.abs(res.commands_deg[0] - res.commands_deg[2]).max() > 1.0  # the reflex acted




@pytest.mark.parametrize("pitch", ["locked", "free"])
def test_threads_tick_their_own_members_to_the_same_bits(pitch):
    """A population with sensor inputs, noise and a push per member: each thread ticking its own chunk's controllers
    (no barrier per tick) gives the bits of one thread, of three, and of the barrier path (the same population behind
    a plain callable, ticked for all members by the main thread at every tick); pitch free, each member falls at its own tick."""
    sim = Simulator(GEO, SERVOS, PhysicsSettings(pitch=pitch))
    controllers = [with_inputs(REFLEX), with_inputs(ZERO), load_controller(HUMAN), with_inputs(REFLEX, delay_ticks=2),
                   with_inputs(ZERO)]
    sensors = [SensorSettings(adc_noise_counts=1.5, seed=s) for s in range(len(controllers))]
    pushes = [Disturbance(push_n_s=0.4 * (i - 2), push_at_s=0.1 + 0.02 * i, push_duration_s=0.1) for i in range(len(controllers))]
    ticks = 80

    def evaluate(nthread, plain=False):
        pop = ControllerPopulation(controllers, sensors=sensors, drive=lambda t: 0.5 + t)
        assert pop.compiled and pop.reads_sensors
        ctl = (lambda tick, obs: pop(tick, obs)) if plain else pop
        with BatchEvaluator(sim, nthread=nthread) as batch:
            return batch.evaluate(controller=ctl, initial_deg=pop.initial_deg, ticks=ticks, record_ticks=True, t0_s=0.02,
                                  disturbance=pushes, sensors=sensors)

    one = evaluate(1)
    for other in (evaluate(2), evaluate(3), evaluate(2, plain=True)):
        for field in ("distance_m", "fell_at_s", "simulated_s", "saturation_pct", "final_qpos", "tick_qpos"):
            np.testing.assert_array_equal(getattr(other, field), getattr(one, field))
        live = np.isfinite(one.tick_qpos[:, :, 0])  # a command is the run's while its member stands
        np.testing.assert_array_equal(other.commands_deg[live], one.commands_deg[live])
    if pitch == "free":
        assert one.fell.all() and len(set(one.fell_at_s)) == len(controllers)  # chunks end at different ticks
    else:
        assert np.abs(one.commands_deg[0] - one.commands_deg[1]).max() > 1.0  # the reflex acted


def test_a_batch_slope_is_the_drivers_slope():
    sim = Simulator(GEO, SERVOS)
    commands = controller_commands(HUMAN, 0.6)
    slope = Disturbance(slope_deg=4.0)
    with BatchEvaluator(sim) as batch:
        res = batch.evaluate(commands.angles_deg[None], record_ticks=True, t0_s=commands.t0_s, disturbance=slope)
    traj = sim.run(commands, disturbance=slope)
    np.testing.assert_array_equal(res.tick_qpos[0], traj.qpos[traj.steps_per_tick - 1::traj.steps_per_tick])
    sim._slope_forces(None)


def test_bad_closed_loop_input_is_one_user_error(sim):
    with pytest.raises(UserError, match="less than one servo tick"):
        run_closed_loop(sim, with_inputs(ZERO), duration_s=0.001)
    with pytest.raises(UserError, match="drive must be a finite number"):
        run_closed_loop(sim, with_inputs(ZERO), duration_s=0.1, drive=lambda t: float("nan"))
    with pytest.raises(UserError, match="adc_noise_counts"):
        SensorSettings(adc_noise_counts=-1.0)
    with pytest.raises(UserError, match="one per member"):
        with BatchEvaluator(sim) as batch:
            pop = ControllerPopulation([with_inputs(ZERO)] * 2)
            batch.evaluate(controller=pop, initial_deg=pop.initial_deg, ticks=3, sensors=[SensorSettings()])


def test_pitch_free_closed_loop_stops_after_the_fall():
    sim = Simulator(GEO, SERVOS, PhysicsSettings(pitch="free"))
    run = run_closed_loop(sim, with_inputs(REFLEX), duration_s=3.0, stop_after_fall_s=0.2)
    assert run.trajectory.fell_at_s is not None
    assert run.ticks == len(run.trajectory.t_s) // run.trajectory.steps_per_tick < 150
    assert_same_trajectory(sim.run(run.commands, stop_after_fall_s=0.2), run.trajectory)
    assert isinstance(run.commands, Commands)


def test_the_recording_has_sensors_input_currents_and_spikes_on_the_runs_timeline(sim, tmp_path):
    from cpg.physics.recording import record_physics
    from cpg.record import read_mcap, run_metadata

    run = run_closed_loop(sim, with_inputs(REFLEX), duration_s=1.0, drive=0.25, sensors=SensorSettings(adc_noise_counts=2.0))
    mcap = tmp_path / "closed.mcap"
    record_physics(run.trajectory, mcap, None, run_metadata("physics", None, None, {}, source="physics"), closed_loop=run)
    rec = read_mcap(mcap)
    sensors = rec.scalars["/physics/sensors"]
    joints_t = rec.scalars["/physics/commands"].t
    np.testing.assert_array_equal(sensors.t, joints_t[:-1])  # sample k + 1 is read at the end of tick k
    np.testing.assert_array_equal(sensors.values["left_foot"], run.sensor_levels[1:, run.input_names.index("left_foot")])
    assert (sensors.values["drive"] == 0.25).all()
    currents = rec.scalars["/physics/input_currents"]
    np.testing.assert_array_equal(currents.t, joints_t)
    assert currents.values["CPG1"].max() == 3000.0
    # the standard sensor topics: what the controller read (noisy counts), as a robot run records them
    adc, angles, switches = (rec.sensors[f"/sensors/{k}"] for k in ("adc", "angles", "switches"))
    np.testing.assert_array_equal(adc.t, sensors.t)
    np.testing.assert_array_equal(np.stack([adc.values[j] for j in JOINTS], axis=1), run.adc_counts[1:])
    for j in JOINTS:
        np.testing.assert_array_equal(angles.values[j], sensors.values[f"{j}_angle"])
    np.testing.assert_array_equal(switches.values["right_foot"], sensors.values["right_foot"])
    truth = adc_counts(run.trajectory.joint_deg[run.trajectory.steps_per_tick - 1::run.trajectory.steps_per_tick][:-1])
    assert 0 < np.abs(run.adc_counts[1:] - truth).max() <= 12  # the noise (2 counts rms) is in the record
    steps, neurons = run.spikes()
    assert len(rec.spikes.times) == len(steps) > 0
    np.testing.assert_allclose(rec.spikes.times, steps * run.h_s, atol=1e-9)


def test_dspic_frames_and_falls_in_the_closed_loop():
    """40 ms PWM frames (a frame spans two ticks: the setpoint is the earlier tick's command) replay to the same bits;
    pitch free, a batch member falls where run_closed_loop falls and is the same up to its fall."""
    dspic = Simulator(GEO, SERVOS, PhysicsSettings(pwm_period_s=0.04))
    run = run_closed_loop(dspic, with_inputs(REFLEX), duration_s=1.0)
    assert_same_trajectory(dspic.run(run.commands), run.trajectory)
    spt = run.trajectory.steps_per_tick
    np.testing.assert_array_equal(run.trajectory.setpoint_deg[spt:2 * spt], run.trajectory.command_deg[:spt])  # tick 1 holds command 0
    free = Simulator(GEO, SERVOS, PhysicsSettings(pitch="free"))
    controllers = [with_inputs(REFLEX), load_controller(HUMAN)]
    pop = ControllerPopulation(controllers)
    ticks = 100
    with BatchEvaluator(free) as batch:
        res = batch.evaluate(controller=pop, initial_deg=pop.initial_deg, ticks=ticks, record_ticks=True, t0_s=0.02)
    assert res.fell.all()
    for i, ctl in enumerate(controllers):
        traj = run_closed_loop(free, ctl, duration_s=ticks * 0.02).trajectory
        assert res.fell_at_s[i] == traj.fell_at_s
        done = int(np.isfinite(res.tick_qpos[i, :, 0]).sum())
        assert done >= 5
        np.testing.assert_array_equal(res.tick_qpos[i, :done], traj.qpos[spt - 1:done * spt:spt])


def test_phase_shift_of_known_crossings():
    from cpg.physics.closed_loop import phase_shift, upward_crossings

    T = 0.8
    t = np.arange(0, 8, 0.01)
    ref = upward_crossings(t, np.sin(2 * np.pi * t / T))
    np.testing.assert_allclose(np.diff(ref), T, atol=1e-3)
    assert phase_shift(ref, ref - 0.1 * T, 1.0, T) == pytest.approx(0.1)  # earlier crossings: advanced
    assert phase_shift(ref, ref + 0.6 * T, 1.0, T) == pytest.approx(0.4)  # a lag of 0.6 periods is an advance of 0.4
    assert np.isnan(phase_shift(ref, ref, 100.0, T))


def test_phase_response_open_loop_is_zero_and_closed_loop_is_its_runs(sim):
    """An open-loop network cannot hear a push: every shift is exactly 0. The reflex's curve is what run_closed_loop's
    runs with the same pushes give (one batch, a push per member)."""
    from cpg.physics.closed_loop import phase_response, phase_shift, upward_crossings

    kw = {"period_s": 1 / 1.5, "push": Disturbance(push_n_s=0.5, push_duration_s=0.06), "push_after_s": 1.0, "phases": 3,
          "measure_periods": 2}
    blind = phase_response(sim, load_controller(HUMAN), **kw)
    assert not blind.fell.any() and (blind.shift_periods == 0.0).all()
    prc = phase_response(sim, with_inputs(REFLEX), nthread=2, **kw)
    assert not prc.fell.any() and np.abs(prc.shift_periods).max() > 0.02  # the reflex hears the push
    duration = 1.0 + (1 + 2.0 + 2) / 1.5
    ref = run_closed_loop(sim, with_inputs(REFLEX), duration_s=duration)
    t = ref.sensor_t_s  # when each command starts to act
    for k, at in enumerate(prc.push_at_s):
        run = run_closed_loop(sim, with_inputs(REFLEX), duration_s=duration,
                              disturbance=Disturbance(push_n_s=0.5, push_at_s=at, push_duration_s=0.06))
        start = at + 2.0 / 1.5
        cross = upward_crossings(t, run.commands.joint("left_hip"))
        expected = phase_shift(upward_crossings(t, ref.commands.joint("left_hip")), cross[cross <= start + 2 / 1.5], start, 1 / 1.5)
        assert prc.shift_periods[k] == expected


def test_the_generated_c_runs_the_same_closed_loop(sim):
    """The firmware's C core (float64) in the loop: the numba closed loop's trajectory and spikes, bit for bit."""
    import cpg.firmware  # noqa: F401  (registers the "c" backend)

    c = run_closed_loop(sim, with_inputs(REFLEX), duration_s=1.5, backend="c")
    numba = run_closed_loop(sim, with_inputs(REFLEX), duration_s=1.5)
    assert_same_trajectory(c.trajectory, numba.trajectory)
    np.testing.assert_array_equal(c.raster, numba.raster)
    assert np.isnan(c.input_currents).all()  # the C backend does not expose its input term
    assert np.abs(numba.commands.angles_deg - controller_commands(HUMAN, 1.5).angles_deg).max() > 1.0
