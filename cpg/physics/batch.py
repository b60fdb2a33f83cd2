"""Many GA members' physics runs at once, with the single-run driver's results (issue 24 item 1).

`BatchEvaluator.evaluate` steps every member's own `MjData` of one shared model through the
same hobby-servo law as `Simulator.run` (`servo_torques`, every 1 ms step, setpoint held for
each PWM frame), but the law is computed for all members of a thread's chunk in one vectorised
call instead of once per member, the members are split over a thread pool (`mj_step` releases
the GIL), and a member stops at its fall. Between 20 ms controller ticks nothing but the servo
law and `mj_step` runs: no contact scan, no contact forces, no slip Jacobians, nothing recorded
per step (the GA needs distance, survival and saturation; the verdict of the best member comes
from `Simulator.run`). Per tick the members' commands come from an array or from a controller
called once for all members (`controller(tick, observations) -> (members, 4) degrees`).

Why not the servo law inside MuJoCo (`<general>` actuators, `rollout` over 20 steps): the
law's velocity feedback and back-EMF are velocity-dependent forces, which `implicitfast`
integrates implicitly when they are actuator biases, whereas the driver hands MuJoCo a torque
(explicit in the servo's damping); with a 4 ms servo damping time constant at 1 ms steps the
two discretisations differ by far more than rounding, so that model would not give the
single-run driver's results (docs/physics.md, "The batched evaluator").

Identity: per member the same floating-point operations in the same order as `Simulator.run`
(elementwise numpy on (members, 4) rows instead of (4,) rows, the same `mj_step` on a fresh
`initial_state`), so positions and the fall time are bit-identical to the driver's
(tests/test_physics_batch.py); the evaluator has no randomness, and its results do not depend
on the number of threads.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Callable

import numpy as np

from cpg.errors import UserError
from cpg.robot import JOINTS

from .simulate import Simulator, _mujoco_angles, _redbot_angles, servo_torques

#: a controller for all members at once: (tick index, observations) -> (members, 4) commands in degrees
Controller = Callable[[int, dict], np.ndarray]


@dataclass
class BatchResult:
    """Per member: metrics of its run (arrays over members) and, if asked, its positions at every tick's end."""

    distance_m: np.ndarray  # along the path at the end of the run (at the fall for a member that fell)
    fell_at_s: np.ndarray  # NaN: did not fall
    simulated_s: np.ndarray  # what was simulated (stops at the fall)
    saturation_pct: np.ndarray  # % of joint-steps at full drive
    final_qpos: np.ndarray  # (members, nq)
    commands_deg: np.ndarray  # (members, ticks, 4) what each member was commanded (a controller's output; rows after the batch ended undefined)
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
                 record_ticks: bool = False) -> BatchResult:
        """Run every member; `commands_deg` (members, ticks, 4) open loop, or `controller` with `initial_deg` (members, 4) and `ticks`.

        Command k of a member acts from t0 + k tick (as `Commands`); a member's run ends at its fall
        (hip below `fall_hip_height_m` or |pitch| above `fall_pitch_rad`, as `Simulator.run`).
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
            if not isinstance(ticks, int) or ticks < 1:
                raise UserError(f"physics batch: a controller needs ticks >= 1, got {ticks!r}")
            n_members, n_ticks = len(start), ticks
            cmd = np.empty((n_members, n_ticks, len(JOINTS)))
        dt = float(m.opt.timestep)
        spt = tick_s / dt
        if abs(spt - round(spt)) > 1e-9 or round(spt) < 1:
            raise UserError(f"physics batch: the tick {tick_s!r} s is not a whole number of {dt!r} s steps")
        spt = int(round(spt))
        spf = int(round(sim.settings.pwm_period_s / dt))
        sim._slope_forces(None)  # the driver's default gravity (a slope scenario may have changed the shared model)

        datas = [sim.initial_state(a) for a in start]
        chunks = [np.arange(c, n_members, self.nthread) for c in range(min(self.nthread, n_members))]
        state = _State(n_members, n_ticks, m.nq, record_ticks)
        law = (sim.stall, sim.no_load, sim.dead_zone, sim.full_drive, sim.rate)
        targets = np.empty_like(cmd)  # MuJoCo radians, filled tick by tick
        fall = (fall_hip_height_m, fall_pitch_rad, t0_s)

        def run_chunk(members: np.ndarray, tick: int) -> None:
            _step_tick(sim, datas, members, state, targets, tick, spt, spf, law, fall)

        for tick in range(n_ticks):
            if controller is not None:
                if tick == 0:
                    cmd[:, 0] = start
                else:
                    cmd[:, tick] = _checked(controller(tick, self._observations(datas, state)), n_members)
            targets[:, tick] = _mujoco_angles(cmd[:, tick])
            if self._pool is None:
                for members in chunks:
                    run_chunk(members, tick)
            else:
                list(self._pool.map(run_chunk, chunks, [tick] * len(chunks)))
            if not state.alive.any():
                break

        final = np.array([d.qpos for d in datas])
        L = sim.settings.pole_length_m
        distance = L * final[:, sim.yaw] if sim.yaw is not None else np.zeros(n_members)
        return BatchResult(distance_m=distance, fell_at_s=state.fell_at, simulated_s=state.steps * dt,
                           saturation_pct=100.0 * state.saturated / np.maximum(1, state.steps * len(JOINTS)),
                           final_qpos=final, commands_deg=cmd, tick_qpos=state.tick_qpos)

    def _observations(self, datas, state: "_State") -> dict:
        """What a controller may read at a tick, for every member: joint angles (RedBot degrees) and speeds, hip height, pitch, alive."""
        sim = self.sim
        q = np.array([d.qpos[sim.joint_qpos_slice] for d in datas])
        return {"joint_deg": _redbot_angles(q),
                "joint_speed_rad_s": np.array([d.qvel[sim.joint_dof_slice] for d in datas]),
                "hip_height_m": np.array([d.site_xpos[sim.hip_site][2] for d in datas]),
                "pitch_rad": (np.array([d.qpos[sim.pitch] for d in datas]) if sim.pitch is not None
                              else np.zeros(len(datas))),
                "alive": state.alive.copy()}


def _checked(commands: np.ndarray, n_members: int) -> np.ndarray:
    a = np.asarray(commands, dtype=np.float64)
    if a.shape != (n_members, len(JOINTS)) or not np.isfinite(a).all():
        raise UserError(f"physics batch: the controller must return finite ({n_members}, {len(JOINTS)}) degrees, got {a.shape}")
    return a


class _State:
    """Per-member bookkeeping shared by the chunks (each chunk writes only its own members' rows)."""

    def __init__(self, n_members: int, n_ticks: int, nq: int, record: bool):
        self.alive = np.ones(n_members, dtype=bool)
        self.fell_at = np.full(n_members, np.nan)
        self.steps = np.zeros(n_members, dtype=np.int64)
        self.saturated = np.zeros(n_members, dtype=np.int64)
        self.tick_qpos = np.full((n_members, n_ticks, nq), np.nan) if record else None


def _step_tick(sim: Simulator, datas, members, state: _State, targets, tick, spt, spf, law, fall) -> None:
    """One controller tick (spt physics steps) of the chunk's live members: the servo law for all of them, then each one's mj_step."""
    import mujoco

    m, step = sim.model, mujoco.mj_step
    jq, jd, hip_site, pitch = sim.joint_qpos_slice, sim.joint_dof_slice, sim.hip_site, sim.pitch
    fall_hip, fall_pitch, t0 = fall
    dt = float(m.opt.timestep)
    live = members[state.alive[members]]
    s = 0
    while len(live) and s < spt:  # once per fall within the tick: the rest of the tick without the fallen
        ds = [datas[i] for i in live]
        qs = [d.qpos for d in ds]
        qj = [d.qpos[jq] for d in ds]  # views: the step loop reads them in place
        vj = [d.qvel[jd] for d in ds]
        ctrl = [d.ctrl for d in ds]
        hips = [d.site_xpos[hip_site] for d in ds]
        q = np.empty((len(live), len(JOINTS)))
        v = np.empty_like(q)
        rows = range(len(ds))
        while s < spt:
            k = tick * spt + s
            setpoint = targets[live, ((k // spf) * spf) // spt]  # the command in effect when the step's PWM frame began
            for r in rows:
                q[r] = qj[r]
                v[r] = vj[r]
            tau, u = servo_torques(setpoint - q, v, *law)
            state.saturated[live] += (np.abs(u) >= 1.0).sum(axis=1)
            for r in rows:
                ctrl[r][:] = tau[r]
                step(m, ds[r])
            s += 1
            state.steps[live] += 1
            fallen = [r for r in rows if hips[r][2] < fall_hip or (pitch is not None and abs(qs[r][pitch]) > fall_pitch)]
            if fallen:
                state.fell_at[live[fallen]] = t0 + (k + 1) * dt
                state.alive[live[fallen]] = False
                break
        live = live[state.alive[live]]
    if state.tick_qpos is not None:
        for i in live:  # the members still standing completed the tick
            state.tick_qpos[i, tick] = datas[i].qpos
