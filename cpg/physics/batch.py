"""Many GA members' physics runs at once, with the single-run driver's results (issue 24 item 1).

`BatchEvaluator.evaluate` steps every member's own `MjData` of one shared model through the
same hobby-servo law as `Simulator.run` (`servo_torques`, every 1 ms step, setpoint held for
each PWM frame), but in native code: the law is a numba cfunc installed as MuJoCo's control
callback (`mjcb_control`, called inside every `mj_step` where the driver sets `ctrl` before
it), so `mj_step(m, d, nstep)` runs a whole PWM segment of a tick in C with the GIL released;
threads over members (each thread its chunk of members through the whole run: open loop, and a
controller with `tick_members(tick, observations, members)` such as `ControllerPopulation`, whose
chunk's controllers the thread ticks itself, its networks in a compiled call without the GIL;
a plain `controller(tick, observations) -> (members, 4)` degrees is called once per 20 ms tick
for all members at once, the threads meeting at every tick); a member stops at its fall.
Nothing but the servo law and `mj_step` runs: no contact scan, no contact forces, no slip
Jacobians, nothing recorded per step (the GA needs distance, survival and saturation; the
verdict of the best member comes from `Simulator.run`).

Why not the servo law inside MuJoCo's actuators (`<general>` gain/bias with force ranges,
`rollout` over 20 steps): the law's velocity feedback and back-EMF are velocity-dependent
forces, which `implicitfast` integrates implicitly when they are actuator biases, whereas the
driver hands MuJoCo a torque (explicit in the servo's damping); with a ~4 ms servo damping
time constant at 1 ms steps the two discretisations differ by far more than rounding. And
`rollout` returns states without the constraint solver's warm start (`qacc_warmstart` is not
in mjSTATE_FULLPHYSICS), so one call per tick would restart the solver cold every tick.

Identity: per member the same floating-point operations in the same order as the driver (the
callback is `servo_torques` written out per joint, no fast-math; the driver's fall check: the
hip height it reads after a step is the kinematics the next step starts from), the same
`mj_step` on a fresh `initial_state`, so positions and the fall time are bit-identical to
`Simulator.run` (tests/test_physics_batch.py); the evaluator has no randomness and its results
do not depend on the number of threads.

Why one module of about 650 lines (issue 25): the evaluator, the native servo-law callback it installs
and the controller population it ticks between PWM segments share the members' per-run arrays (setpoints,
segment bookkeeping, fall flags, the stacked networks' state) that the cfunc reads by address; the bit
identity with `Simulator.run` rests on that one loop, so it is kept in one file. The population
(`ControllerPopulation`, `_StackedNetworks`) is the part that could move out once the closed-loop work settles.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.robot import JOINTS

from .closed_loop import INPUT_NAMES, checked_controller, drive_level
from .sensors import SAMPLE_NAMES, SensorReader, SensorSettings
from .simulate import Disturbance, Simulator, _mujoco_angles, _redbot_angles

#: a controller for all members at once: (tick index, observations) -> (members, 4) commands in degrees. One that also has
#: `tick_members(tick, observations, members) -> (len(members), 4)` (observations of those members only, rows in their
#: order) and whose members are independent (disjoint members may be ticked from two threads at once) is ticked by each
#: thread for its own chunk: no barrier per tick
Controller = Callable[[int, dict], np.ndarray]


@dataclass
class BatchResult:
    """Per member: metrics of its run (arrays over members) and, if asked, its positions at every tick's end."""

    distance_m: np.ndarray  # along the path at the end of the run (at the fall for a member that fell)
    fell_at_s: np.ndarray  # NaN: did not fall
    simulated_s: np.ndarray  # what was simulated (stops at the fall)
    saturation_pct: np.ndarray  # % of joint-steps at full drive
    final_qpos: np.ndarray  # (members, nq)
    commands_deg: np.ndarray  # (members, ticks, 4) what each member was commanded (a controller's; undefined after the end)
    tick_qpos: np.ndarray | None  # (members, ticks, nq), NaN after a fall; with record_ticks=True

    @property
    def fell(self) -> np.ndarray:
        return ~np.isnan(self.fell_at_s)

    @property
    def speed_m_s(self) -> np.ndarray:
        return self.distance_m / self.simulated_s


class BatchEvaluator:
    """A thread pool over one `Simulator`'s model; `evaluate` runs a population, each member from a fresh state."""

    def __init__(self, sim: Simulator, *, nthread: int = 1):
        if not isinstance(nthread, int) or nthread < 1:
            raise UserError(f"physics batch: nthread must be a positive integer, got {nthread!r}")
        self.sim, self.nthread = sim, nthread
        self._pool = ThreadPoolExecutor(max_workers=nthread) if nthread > 1 else None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def evaluate(self, commands_deg: np.ndarray | None = None, *, tick_s: float = 0.02, ticks: int | None = None,
                 initial_deg: np.ndarray | None = None, controller: Controller | None = None,
                 fall_hip_height_m: float = 0.1, fall_pitch_rad: float = 1.0, t0_s: float = 0.0,
                 record_ticks: bool = False, disturbance: Disturbance | Sequence[Disturbance | None] | None = None,
                 sensors: SensorSettings | Sequence[SensorSettings] | None = None) -> BatchResult:
        """Run every member; `commands_deg` (members, ticks, 4) open loop, or `controller` with `initial_deg` (members, 4) and `ticks`.

        Command k of a member acts from t0 + k tick (as `Commands`); a member's run ends at its fall
        (hip below `fall_hip_height_m` or |pitch| above `fall_pitch_rad`, as `Simulator.run`).
        `disturbance`: one `Disturbance` for every member, or one per member (pushes of their own; one slope for
        all, the model's), as `Simulator.run` applies it (the push at its time on the run's axis, `t0_s`).
        A controller's observations include "sensors" (members, len(INPUT_NAMES)): each member's `SensorReader`
        sample (drive NaN), with `sensors` (one setting for all or one per member; default the controller's own
        `sensors`, else `SensorSettings()`); a controller with `reads_sensors` False gets none (no contact forces read).
        """
        sim, m = self.sim, self.sim.model
        if (commands_deg is None) == (controller is None):
            raise UserError("physics batch: give either commands (members, ticks, 4) or a controller, not both or neither")
        if commands_deg is not None:
            cmd = np.asarray(commands_deg, dtype=np.float64)
            if cmd.ndim != 3 or cmd.shape[2] != len(JOINTS) or cmd.shape[0] == 0 or cmd.shape[1] == 0:
                raise UserError(f"physics batch: expected commands (members, ticks, {len(JOINTS)}), got {cmd.shape}")
            if not np.isfinite(cmd).all():
                raise UserError("physics batch: commands contain NaN or infinite values")
            n_members, n_ticks = cmd.shape[:2]
            start = cmd[:, 0]
        else:
            start = np.asarray(initial_deg, dtype=np.float64) if initial_deg is not None else None
            if start is None or start.ndim != 2 or start.shape[1] != len(JOINTS) or len(start) == 0:
                raise UserError(f"physics batch: a controller needs initial_deg (members, {len(JOINTS)}), "
                                f"got {None if start is None else start.shape}")
            if isinstance(ticks, bool) or not isinstance(ticks, (int, np.integer)) or ticks < 1:
                raise UserError(f"physics batch: a controller needs ticks >= 1, got {ticks!r}")
            n_members, n_ticks = len(start), int(ticks)
            cmd = np.empty((n_members, n_ticks, len(JOINTS)))
        dt = float(m.opt.timestep)
        spt = tick_s / dt
        if abs(spt - round(spt)) > 1e-9 or round(spt) < 1:
            raise UserError(f"physics batch: the tick {tick_s!r} s is not a whole number of {dt!r} s steps")
        spt = int(round(spt))
        spf = int(round(sim.settings.pwm_period_s / dt))
        dists = _disturbances(disturbance, n_members)
        slope = sim._slope_forces(dists[0])  # sets the model's gravity (a slope scenario changes the shared model)
        push = [sim._push_schedule(dist, t0_s, dt, n_ticks * spt) for dist in dists]
        external = np.zeros((n_members, n_ticks * spt), dtype=bool)  # steps the driver's `_apply_external` acts on
        for i, schedule in enumerate(push):
            if slope is not None:
                external[i] = True
            elif schedule is not None:
                on = schedule != 0.0
                external[i] = on
                external[i, 1:] |= on[:-1]  # the step after the push: the driver clears the force

        datas = [sim.initial_state(a) for a in start]
        readers = None
        if controller is not None and getattr(controller, "reads_sensors", True):
            chosen = sensors if sensors is not None else getattr(controller, "sensors", None)
            readers = _readers(sim, chosen if chosen is not None else SensorSettings(), n_members)
        chunks = [np.arange(c, n_members, self.nthread) for c in range(min(self.nthread, n_members))]
        run = _Run(sim, datas, fall_hip_height_m, fall_pitch_rad)
        targets = np.empty_like(cmd)  # MuJoCo radians, filled tick by tick with a controller
        if controller is None:
            targets[:] = _mujoco_angles(cmd)
        tick_qpos = np.full((n_members, n_ticks, m.nq), np.nan) if record_ticks else None
        segments = [_pwm_segments(tick, spt, spf) for tick in range(n_ticks)]
        step = _mj_step()

        def run_chunk(members: np.ndarray, ticks: range) -> None:
            """The chunk's members through `ticks`; no other thread touches their rows (open loop: one call per chunk)."""
            for tick in ticks:
                live = members[run.alive[members]]
                if not len(live):
                    return
                first = tick * spt
                for source_tick, n_steps in segments[tick]:
                    run.setpoint[live] = targets[live, source_tick]
                    for i in live:
                        pushed = external[i, first:first + n_steps]
                        if not pushed.any():
                            if not run.state[i, 0]:
                                step(m, datas[i], n_steps)
                            continue
                        schedule = push[i]
                        for k in range(n_steps):  # the driver's external forces, step by step (they read the state)
                            if run.state[i, 0]:
                                break
                            if pushed[k]:
                                sim._apply_external(datas[i], slope, schedule[first + k] if schedule is not None else 0.0)
                            step(m, datas[i], 1)
                    first += n_steps
                run.check_last_step(live)
                if tick_qpos is not None:
                    for i in live[run.alive[live]]:
                        tick_qpos[i, tick] = datas[i].qpos

        def run_all(fn, ticks: range) -> None:
            if self._pool is None:
                fn(np.arange(n_members), ticks)
            else:
                list(self._pool.map(fn, chunks, [ticks] * len(chunks)))

        def run_chunk_closed(members: np.ndarray, ticks: range) -> None:
            """The chunk's members with their own controllers, tick by tick in this thread (no barrier between chunks)."""
            done = 0
            for tick in ticks:
                if not run.alive[members].any():
                    break
                if tick == 0:
                    cmd[members, 0] = start[members]
                else:
                    obs = self._observations(datas, run.alive, readers, members)
                    cmd[members, tick] = _checked(controller.tick_members(tick, obs, members), len(members))
                targets[members, tick] = _mujoco_angles(cmd[members, tick])
                run_chunk(members, range(tick, tick + 1))
                done = tick + 1
            if 0 < done < n_ticks:  # after the chunk's end its members hold their last command (as a fallen member does)
                cmd[members, done:] = cmd[members, done - 1:done]

        with _LOCK:
            run.install()
            try:
                if controller is None:
                    run_all(run_chunk, range(n_ticks))
                elif callable(getattr(controller, "tick_members", None)):
                    run_all(run_chunk_closed, range(n_ticks))
                else:
                    for tick in range(n_ticks):
                        if tick == 0:
                            cmd[:, 0] = start
                        else:
                            cmd[:, tick] = _checked(controller(tick, self._observations(datas, run.alive, readers)), n_members)
                        targets[:, tick] = _mujoco_angles(cmd[:, tick])
                        run_all(run_chunk, range(tick, tick + 1))
                        if not run.alive.any():
                            break
            finally:
                run.uninstall()

        steps = run.state[:, 1]
        final = np.array([run.fall_qpos[i] if run.fallen[i] else datas[i].qpos for i in range(n_members)])
        L = sim.settings.pole_length_m
        distance = L * final[:, sim.yaw] if sim.yaw is not None else np.zeros(n_members)
        return BatchResult(distance_m=distance, fell_at_s=np.where(run.fallen, t0_s + steps * dt, np.nan),
                           simulated_s=steps * dt,
                           saturation_pct=100.0 * run.state[:, 2] / np.maximum(1, steps * len(JOINTS)),
                           final_qpos=final, commands_deg=cmd, tick_qpos=tick_qpos)

    def _observations(self, datas, alive: np.ndarray, readers=None, members: np.ndarray | None = None) -> dict:
        """What a controller may read at a tick, for every member (or for `members`, rows in their order): joint angles
        (RedBot degrees) and speeds, hip height (as the driver reads it after a step: the kinematics that step started
        from), pitch, alive (a fallen member's state is stale), and with `readers` the sensors (INPUT_NAMES columns, NaN
        for a fallen member and for the drive; a fallen member's reader is not read, as its run has ended)."""
        sim = self.sim
        if members is not None:
            alive = alive[members]
            readers = None if readers is None else [readers[i] for i in members]
            datas = [datas[i] for i in members]
        q = np.array([d.qpos[sim.joint_qpos_slice] for d in datas])
        extra = {}
        if readers is not None:
            levels = np.full((len(datas), len(INPUT_NAMES)), np.nan)
            for i in np.flatnonzero(alive):
                levels[i, :len(SAMPLE_NAMES)] = readers[i].levels(datas[i])
            extra["sensors"] = levels
        return {**extra, "joint_deg": _redbot_angles(q),
                "joint_speed_rad_s": np.array([d.qvel[sim.joint_dof_slice] for d in datas]),
                "hip_height_m": np.array([d.site_xpos[sim.hip_site][2] for d in datas]),
                "pitch_rad": (np.array([d.qpos[sim.pitch] for d in datas]) if sim.pitch is not None
                              else np.zeros(len(datas))),
                "alive": alive.copy()}


assert INPUT_NAMES[:len(SAMPLE_NAMES)] == SAMPLE_NAMES  # the observations' sensor columns: the sample, then the drive


def _disturbances(disturbance, n_members: int) -> list:
    """One `Disturbance` (or None) per member; the members share the model, so they share its slope."""
    if disturbance is None or isinstance(disturbance, Disturbance):
        return [disturbance] * n_members
    dists = list(disturbance)
    if len(dists) != n_members or not all(d is None or isinstance(d, Disturbance) for d in dists):
        raise UserError(f"physics batch: disturbance must be one Disturbance or one per member ({n_members}), got {len(dists)} items")
    slopes = {0.0 if d is None else float(d.slope_deg) for d in dists}
    if len(slopes) > 1:
        raise UserError(f"physics batch: the members share one model, so one slope; got slopes {sorted(slopes)} deg")
    return dists


def _readers(sim: Simulator, sensors, n_members: int) -> list[SensorReader]:
    if isinstance(sensors, SensorSettings):
        return [SensorReader(sim, sensors) for _ in range(n_members)]
    settings = list(sensors)
    if len(settings) != n_members or not all(isinstance(x, SensorSettings) for x in settings):
        raise UserError(f"physics batch: sensors must be one SensorSettings or one per member ({n_members}), got {sensors!r}")
    return [SensorReader(sim, x) for x in settings]


def _checked(commands: np.ndarray, n_members: int) -> np.ndarray:
    a = np.asarray(commands, dtype=np.float64)
    if a.shape != (n_members, len(JOINTS)) or not np.isfinite(a).all():
        raise UserError(f"physics batch: the controller must return finite ({n_members}, {len(JOINTS)}) degrees, got {a.shape}")
    return a


def _pwm_segments(tick: int, spt: int, spf: int) -> list[tuple[int, int]]:
    """A tick's steps as runs of one setpoint: (the tick whose command is in effect, steps), as `pwm_setpoints`."""
    k = tick * spt + np.arange(spt)
    source = ((k // spf) * spf) // spt
    cuts = np.flatnonzero(np.diff(source)) + 1
    return [(int(seg[0]), len(seg)) for seg in np.split(source, cuts)]


def _mj_step():
    import mujoco

    return mujoco.mj_step


class _Run:
    """One evaluation's arrays the callback reads and writes (each member's rows only by the thread stepping it)."""

    def __init__(self, sim: Simulator, datas, fall_hip_height_m: float, fall_pitch_rad: float):
        n = len(datas)
        self.sim, self.datas = sim, datas
        jq0 = int(sim.joint_qpos[0])
        if not np.array_equal(sim.joint_qpos, jq0 + np.arange(len(JOINTS))) or not np.array_equal(
                sim.joint_dof, sim.joint_dof[0] + np.arange(len(JOINTS))):
            raise UserError("physics batch: the model's four joints are not consecutive (the native servo law needs them so)")
        pitch = -1 if sim.pitch is None else int(sim.pitch)
        self.pitch = sim.pitch
        self.table = np.array([[d._address, d.qpos.ctypes.data, d.qvel[sim.joint_dof_slice].ctypes.data, d.ctrl.ctypes.data,
                                d.site_xpos[sim.hip_site].ctypes.data + 16, jq0, pitch] for d in datas], dtype=np.int64)
        self.setpoint = np.zeros((n, len(JOINTS)))
        self.params = np.concatenate([sim.stall, sim.no_load, sim.rate,
                                      [sim.dead_zone, sim.full_drive, fall_hip_height_m, fall_pitch_rad]]).astype(np.float64)
        self.state = np.zeros((n, _STATE_COLS), dtype=np.int64)
        self.prev_hip = np.zeros(n)
        self.fall_qpos = np.full((n, sim.model.nq), np.nan)
        self.fall_hip, self.fall_pitch = fall_hip_height_m, fall_pitch_rad

    @property
    def fallen(self) -> np.ndarray:
        return self.state[:, 0].astype(bool)

    @property
    def alive(self) -> np.ndarray:
        return ~self.fallen

    def install(self) -> None:
        import mujoco

        callback = _native_callback()
        _BLOCK[:] = (len(self.datas), self.table.ctypes.data, self.setpoint.ctypes.data, self.params.ctypes.data,
                     self.state.ctypes.data, self.prev_hip.ctypes.data, self.fall_qpos.ctypes.data, self.sim.model.nq)
        mujoco.set_mjcb_control(callback.ctypes)

    def uninstall(self) -> None:
        import mujoco

        mujoco.set_mjcb_control(None)
        _BLOCK[:] = 0

    def check_last_step(self, members: np.ndarray) -> None:
        """The driver's fall check after a tick's last step (the callback checks each step at the start of the next)."""
        for i in members:
            if self.state[i, 0]:  # fell within the tick: the callback kept its state
                continue
            q = self.datas[i].qpos
            if self.prev_hip[i] < self.fall_hip or (self.pitch is not None and abs(q[self.pitch]) > self.fall_pitch):
                self.state[i, 0] = 1
                self.fall_qpos[i] = q

# the servo law in native code: MuJoCo's control callback (mjcb_control), a numba cfunc -------------------------------
#
# MuJoCo calls `mjcb_control(m, d)` inside every `mj_step`, after the kinematics and velocities of the state the step
# starts from and before the actuator forces: where the driver sets `d.ctrl` before calling `mj_step`. The cfunc finds
# the member whose `MjData` it was handed (a table of addresses; an unknown `MjData` is left alone, so a
# `Simulator.run` elsewhere in the process is unaffected), computes `servo_torques` with the same operations in the
# same order, and does the driver's fall check of the step before (the hip height the driver reads after a step is
# the kinematics the next step starts from; the pitch is the state's). `mj_step(m, d, nstep)` then runs a whole PWM
# segment of a tick in C with the GIL released, so threads over members scale.

#: per member: MjData address; addresses of qpos, the joints' qvel, ctrl, the hip's height (site_xpos z); qpos index of
#: the first joint and of the pitch (-1: locked)
_TABLE_COLS = 7
_STATE_COLS = 3  # fallen, steps started, joint-steps at full drive
_N_PARAMS = 3 * len(JOINTS) + 4  # stall, no-load speed, velocity feedback (per joint); dead zone, full drive, fall hip height, fall pitch
#: what the compiled callback reads (baked into it as this array's address): members, the addresses of the table, setpoints,
#: params, state, previous hip height and fall states, and nq
_BLOCK = np.zeros(8, dtype=np.int64)
_LOCK = threading.Lock()  # one batch at a time per process: the callback and _BLOCK are global
_CALLBACK = None


def _native_callback():
    """Compile (once per process, ~1 s) the control callback; its address constants are this process' `_BLOCK`."""
    global _CALLBACK
    if _CALLBACK is not None:
        return _CALLBACK
    import numba
    from numba import carray, types
    from numba.extending import intrinsic

    def pointer_to(dtype):
        @intrinsic
        def cast(typingctx, addr):
            sig = types.CPointer(dtype)(types.int64)

            def codegen(context, builder, signature, args):
                return builder.inttoptr(args[0], context.get_value_type(types.CPointer(dtype)))
            return sig, codegen
        return cast

    f64, i64 = pointer_to(types.float64), pointer_to(types.int64)
    block_addr = _BLOCK.ctypes.data
    nj = len(JOINTS)

    @numba.cfunc(types.void(types.int64, types.int64), nogil=True)
    def control(m_addr, d_addr):
        block = carray(i64(block_addr), 8)
        n = block[0]
        table = carray(i64(block[1]), (n, _TABLE_COLS))
        j = -1
        for r in range(n):
            if table[r, 0] == d_addr:
                j = r
                break
        if j < 0:
            return
        state = carray(i64(block[4]), (n, _STATE_COLS))
        if state[j, 0]:
            return
        par = carray(f64(block[3]), _N_PARAMS)
        prev_hip = carray(f64(block[5]), n)
        qpos = f64(table[j, 1])
        if state[j, 1] > 0:  # the driver's fall check after the step before
            pitch = table[j, 6]
            if prev_hip[j] < par[3 * nj + 2] or (pitch >= 0 and abs(qpos[pitch]) > par[3 * nj + 3]):
                state[j, 0] = 1
                nq = block[7]
                snapshot = carray(f64(block[6] + 8 * nq * j), nq)
                for k in range(nq):
                    snapshot[k] = qpos[k]
                return
        prev_hip[j] = carray(f64(table[j, 4]), 1)[0]
        q = carray(f64(table[j, 1] + 8 * table[j, 5]), nj)
        v = carray(f64(table[j, 2]), nj)
        ctrl = carray(f64(table[j, 3]), nj)
        setpoint = carray(f64(block[2]), (n, nj))
        dz, full = par[3 * nj], par[3 * nj + 1]
        for k in range(nj):  # servo_torques, operation by operation
            speed = v[k]
            s = (setpoint[j, k] - q[k]) - par[2 * nj + k] * speed
            u = abs(s) - dz
            u = max(u, 0.0)
            u *= np.sign(s) / (full - dz)
            u = min(u, 1.0)
            u = max(u, -1.0)
            stall = par[k]
            tau = u - speed / par[nj + k]
            tau *= stall
            tau = min(tau, stall)
            tau = max(tau, -stall)
            ctrl[k] = tau
            if abs(u) >= 1.0:
                state[j, 2] += 1
        state[j, 1] += 1

    _CALLBACK = control
    return control


class ControllerPopulation:
    """Each member's controller (`cpg.model.controller.Controller`) ticked by its own instance, as `run_closed_loop` does.

    A `Controller` for `BatchEvaluator.evaluate`: `initial_deg` is every member's first tick (the state the run starts
    from and command 0; its sample: the drive alone), each call the next tick of the members still standing (a fallen
    member keeps its last command), with the member's sensor sample (the observations' "sensors", read by the
    evaluator with this population's `sensors` settings) plus the drive (`drive`: None, a level, or a function of
    the time the command starts to act, (tick + 1) servo ticks, as `run_closed_loop`). So a member's run is
    `run_closed_loop` of its controller, bit for bit. With the numba backend and networks of one size, all members
    tick in one compiled call (`_tick_members`: `cpg.sim.stepper._advance`, the one-network kernel, looped over the
    members' stacked arrays, so the bits are the instances'); a member's sensor inputs are heard as
    `InstanceBase.tick` hears them (its delay line, the model's `input_currents`) into its row of the stacked
    external currents. A population without inputs reads no sensors (`reads_sensors` False: a drive is ignored by
    such networks). Otherwise each instance's `tick(sample)` in turn.
    """

    def __init__(self, controllers, *, sensors: SensorSettings | Sequence[SensorSettings] = SensorSettings(), drive=None,
                 backend: str = "numba", tick_s: float = 0.02):
        from cpg.sim.backends import make_instance

        self.instances, self.orders = [], []
        for ctl in controllers:
            self.orders.append(checked_controller(ctl, tick_s))
            self.instances.append(make_instance(ctl, backend=backend))
        if not self.instances:
            raise UserError("physics batch: no controllers")
        self.sensors, self.drive, self.tick_s = sensors, drive, tick_s
        self.reads_sensors = any(inst.input_plan is not None for inst in self.instances)
        level = drive_level(drive, tick_s)
        first = {"drive": level} if level is not None else None
        self.last = np.array([inst.tick(first).commands_deg[order] for inst, order in zip(self.instances, self.orders)])
        self.initial_deg = self.last.copy()
        self.stacked = _StackedNetworks.of(self.instances)
        self._order_rows = np.array(self.orders, dtype=np.int64) if self.stacked is not None else None  # one size: one array

    @property
    def compiled(self) -> bool:
        return self.stacked is not None

    def __call__(self, tick: int, observations: dict) -> np.ndarray:
        self._tick(tick, observations["alive"], observations.get("sensors"))
        return self.last.copy()

    def tick_members(self, tick: int, observations: dict, members: np.ndarray) -> np.ndarray:
        """The next tick of `members` only (observations' rows in their order): what a thread of `BatchEvaluator` calls
        for its chunk. Members are independent: two threads may tick disjoint members at once (the compiled tick runs
        without the GIL, each member's rows are its own)."""
        members = np.asarray(members, dtype=np.int64)
        alive = np.zeros(len(self.instances), dtype=bool)
        alive[members] = observations["alive"]
        levels = observations.get("sensors")
        if levels is not None:
            full = np.full((len(self.instances), levels.shape[1]), np.nan)
            full[members] = levels
            levels = full
        self._tick(tick, alive, levels)
        return self.last[members].copy()

    def _tick(self, tick: int, alive: np.ndarray, levels: np.ndarray | None) -> None:
        """Tick every member marked `alive` (the others keep their last command in `last`)."""
        level = drive_level(self.drive, self.tick_s * (tick + 1))
        if self.stacked is not None:
            if self.stacked.has_inputs:
                self.stacked.hear(levels, level, alive)
            commands = self.stacked.tick(alive)
            idx = np.flatnonzero(alive)
            self.last[idx] = np.take_along_axis(commands[idx], self._order_rows[idx], axis=1)  # each member's JOINTS order
            return
        for i in np.flatnonzero(alive):
            inst, order = self.instances[i], self.orders[i]
            sample = {} if levels is None else {n: float(x) for n, x in zip(INPUT_NAMES, levels[i]) if not np.isnan(x)}
            if level is not None:
                sample["drive"] = level
            self.last[i] = inst.tick(sample or None).commands_deg[order]


class _StackedNetworks:
    """The members' numba instances' parameters and state stacked (padded to the widest), ticked in one compiled call.

    The population owns the state from here on: the instances are not advanced (nor their tick counters)."""

    ARRAYS = ("par", "sources", "n_sources", "w_in", "i_ext", "term_idx", "term_gain", "n_terms", "filt", "scale",
              "v", "g", "t_fire", "out", "fx", "fy", "flast", "fspike")

    @classmethod
    def of(cls, instances) -> "_StackedNetworks | None":
        from cpg.sim.stepper import NumbaInstance

        first = instances[0]
        if not all(isinstance(i, NumbaInstance) and i.dtype == np.float64 and i.n == first.n and i.J == first.J
                   for i in instances):
            return None
        return cls(instances)

    def __init__(self, instances):
        self.instances = instances
        self.arrays = {}
        for name in self.ARRAYS:
            rows = [np.asarray(getattr(inst, name)) for inst in instances]
            shape = tuple(max(r.shape[d] for r in rows) for d in range(rows[0].ndim))
            out = np.zeros((len(rows), *shape), dtype=rows[0].dtype)
            for k, r in enumerate(rows):
                out[(k, *(slice(0, n) for n in r.shape))] = r  # padding: beyond n_sources / n_terms, never read
            self.arrays[name] = out
        self.S = np.array([inst.controller.steps_per_tick for inst in instances], dtype=np.int64)
        self.h = np.array([inst.h for inst in instances], dtype=np.float64)
        self.order = np.array([inst.order for inst in instances], dtype=np.int64)
        self.integrator = np.array([inst.integrator for inst in instances], dtype=np.int64)
        consts = [np.asarray(inst.consts) for inst in instances]
        if any(not np.array_equal(c, consts[0]) for c in consts):
            raise UserError("physics batch: the controllers' numeric constants differ")
        self.consts = np.ascontiguousarray(consts[0])
        self.step = np.array([inst.step for inst in instances], dtype=np.int64)
        self.raster = np.zeros((len(instances), int(self.S.max()), instances[0].n), dtype=np.uint8)
        self.angles = np.zeros((len(instances), 1, instances[0].J))
        self.commands = np.zeros_like(self.angles)
        self.diverged = np.full((len(instances), 2), -1, dtype=np.int64)
        # sensor inputs: each member's delay line and input state taken over from its instance (after its first tick);
        # per tick its levels go through the model's one input term (`cpg.model.inputs.input_currents`) as
        # `InstanceBase.tick` does, into the member's row of the stacked i_ext
        self.inputs = [(i, inst.input_plan, np.array([INPUT_NAMES.index(n) for n in inst.input_plan.names], dtype=np.int64),
                        list(inst.sensor_delay), inst.input_state) for i, inst in enumerate(instances) if inst.input_plan is not None]
        self.has_inputs = bool(self.inputs)

    def hear(self, levels: np.ndarray | None, drive: float | None, alive: np.ndarray) -> None:
        """This tick's samples (members, INPUT_NAMES) plus the drive -> every alive member's i_ext for the tick."""
        from cpg.model.inputs import input_currents

        drive_col = INPUT_NAMES.index("drive")
        i_ext = self.arrays["i_ext"]
        for k, (i, plan, columns, delay, state) in enumerate(self.inputs):
            if not alive[i]:
                continue
            row = np.full(len(INPUT_NAMES), np.nan) if levels is None else levels[i].copy()
            row[drive_col] = np.nan if drive is None else drive
            delay.append(row[columns])
            current, state = input_currents(plan, delay.pop(0), state, np.float64)
            i_ext[i, :len(current)] = current
            self.inputs[k] = (i, plan, columns, delay, state)

    def tick(self, alive: np.ndarray) -> np.ndarray:
        a = self.arrays
        stopped = _tick_members(alive, self.S, self.h, self.order, self.integrator, a["par"], a["sources"], a["n_sources"],
                                a["w_in"], a["i_ext"], a["term_idx"], a["term_gain"], a["n_terms"], a["filt"], a["scale"],
                                a["v"], a["g"], a["t_fire"], a["out"], a["fx"], a["fy"], a["flast"], a["fspike"],
                                self.raster, self.angles, self.commands, self.diverged, self.consts)
        if stopped >= 0:
            from cpg.sim.instance import diverged_error

            raise diverged_error(self.instances[stopped].controller, int(self.step[stopped] + self.diverged[stopped, 0]),
                                 int(self.diverged[stopped, 1]))
        self.step[alive] += self.S[alive]
        return self.commands[:, 0]


_TICK_MEMBERS = None


def _tick_members(*args):
    """One servo tick of every alive member's network (numba: `cpg.sim.stepper._advance` per member, compiled once)."""
    global _TICK_MEMBERS
    if _TICK_MEMBERS is None:
        import numba as nb

        from cpg.sim.stepper import _advance

        @nb.njit(cache=True, error_model="numpy", nogil=True)  # no GIL: two threads' chunks tick at once
        def tick_members(alive, S, h, order, integrator, par, sources, n_sources, w_in, i_ext, term_idx, term_gain,
                         n_terms, filt, scale, v, g, t_fire, out, fx, fy, flast, fspike, raster, angles, commands,
                         diverged, consts):  # pragma: no cover
            no_trace = np.zeros((0, par.shape[1]), dtype=par.dtype)
            for i in range(alive.shape[0]):
                if not alive[i]:
                    continue
                raster[i, :, :] = 0
                stopped = _advance(1, S[i], h[i], order[i], integrator[i], par[i], sources[i], n_sources[i], w_in[i],
                                   i_ext[i], term_idx[i], term_gain[i], n_terms[i], filt[i], scale[i], v[i], g[i],
                                   t_fire[i], out[i], fx[i], fy[i], flast[i], fspike[i], raster[i, :S[i]], angles[i],
                                   commands[i], diverged[i], no_trace, no_trace, consts)
                if stopped >= 0:
                    return i
            return -1

        _TICK_MEMBERS = tick_members
    return _TICK_MEMBERS(*args)
