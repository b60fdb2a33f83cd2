"""A physics run written through `cpg.record` with source ``physics`` (MCAP + rerun .rrd).

One sample per 20 ms servo tick (the state at the tick's end), on the gait's own time
axis (`Commands.t0_s` onwards), so a physics recording lines up with the spike recording
of the run that made the commands. Topics (below /physics/):
- robot/legs: the stick figure (hip, knee, sole per leg, x forward, y up, m);
- joints: achieved joint angles, RedBot conventions (deg); commands: commanded angles (deg);
- torques: servo torques (N m, + = towards a larger joint angle);
- contacts: per foot normal and tangential force (N) and contact flag (0/1);
- switches: the foot switches the RedBot has (table03, pins 27/28): 1 while the foot's normal
  force exceeds `SWITCH_THRESHOLD_N`;
- body: distance along the path, hip height (m), torso pitch about the pole (rad and deg);
and the standard topics every body shares (docs/recordings.md): /sensors/switches, /sensors/adc,
/sensors/angles (noise-free counts) and /contacts.

A closed-loop run (`cpg.physics.closed_loop.ClosedLoopRun`, given as ``closed_loop``) adds, on the
same time axis (issue 22 item 6):
- sensors: the sample the controller was given at each tick (`INPUT_NAMES`: switches 0/1, the
  angles as decoded from the noisy counts (deg), the drive), stamped when it was read (the end of
  the tick before; tick 0 has no reading and is not written; the drive only if one was given);
- input_currents: each neuron's external current during a tick (the input term), stamped at the
  tick's end as the commands (not written when the backend does not expose it: the C backend);
- the standard /sensors/... topics hold what its controller read (noisy counts, after the sensor
  delay, stamped when read) instead of the trajectory's noise-free readings;
- spikes: the controller's spikes, update u at u h from the run's start (as a simulation's
  recording; the physics' time axis is the network's plus nothing: command k acts from (k+1) ticks).
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from cpg.robot import JOINTS

from .sensors import SWITCH_THRESHOLD_N, SWITCHES, adc_counts, decoded_deg  # the one sensor model (the threshold: an assumed microswitch force)
from .simulate import LEGS, Trajectory


def tick_samples(traj: Trajectory) -> slice:
    return slice(traj.steps_per_tick - 1, None, traj.steps_per_tick)


def record_physics(traj: Trajectory, mcap_path: str | Path | None, rrd_path: str | Path | None,
                   metadata: Mapping[str, str], closed_loop=None) -> None:
    from cpg.record import Recorder

    at = tick_samples(traj)
    t = traj.t_s[at]
    n = len(t)
    legs = {leg: traj.points_xz[:n, k] for k, leg in enumerate(LEGS)}
    with Recorder(mcap_path, rrd_path, source="physics", metadata=metadata) as rec:
        rec.log_stick_figure(t, legs)
        rec.log_joint_angles(t, {j: traj.joint_deg[at, k] for k, j in enumerate(JOINTS)},
                             effort_nm={j: traj.torque_nm[at, k] for k, j in enumerate(JOINTS)})
        rec.log_joint_states(t, "commanded", {j: traj.command_deg[at, k] for k, j in enumerate(JOINTS)})
        rec.log_scalars(t, "commands", {j: traj.command_deg[at, k] for k, j in enumerate(JOINTS)}, units="deg")
        rec.log_scalars(t, "torques", {j: traj.torque_nm[at, k] for k, j in enumerate(JOINTS)}, units="N m")
        contacts = {}
        for k, leg in enumerate(LEGS):
            contacts[f"{leg}_normal_N"] = traj.normal_force_n[at, k]
            contacts[f"{leg}_tangential_N"] = traj.tangential_force_n[at, k]
            contacts[f"{leg}_contact"] = traj.contact[at, k].astype(np.float64)
        rec.log_scalars(t, "contacts", contacts, units="N (flags 0/1)")
        rec.log_scalars(t, "switches", {f"{leg}_foot": (traj.normal_force_n[at, k] > SWITCH_THRESHOLD_N).astype(np.float64)
                                        for k, leg in enumerate(LEGS)}, units="0/1")
        rec.log_scalars(t, "body", {"hip_x_m": traj.hip_xz[at, 0], "hip_height_m": traj.hip_xz[at, 1],
                                    "pitch_rad": traj.pitch_rad[at], "pitch_deg": np.degrees(traj.pitch_rad[at])},
                        units="m, rad, deg")
        log_standard_sensors(rec, t, traj, at, closed_loop)
        if closed_loop is not None:
            log_closed_loop(rec, t, closed_loop)


def log_standard_sensors(rec, t, traj: Trajectory, at: slice, closed_loop=None) -> None:
    """The standard /sensors and /contacts topics (`cpg.record.standard`), as a robot run has them: the switches by the
    sensor model's rule (the shins never touch), the potentiometers' counts without noise and the angles they decode to;
    for a closed-loop run the sensors its controller read (noisy, delayed), stamped when read (ticks 1 ..)."""
    if closed_loop is None:
        feet = {f"{leg}_foot": (traj.normal_force_n[at, k] > SWITCH_THRESHOLD_N).astype(np.int64) for k, leg in enumerate(LEGS)}
        shins = np.zeros(len(t), dtype=np.int64)
        switches = {**feet, "left_shin": shins, "right_shin": shins}
        counts, read_t = adc_counts(traj.joint_deg[at]), t
    else:
        n = min(len(t), closed_loop.ticks)
        counts, bits, read_t = closed_loop.adc_counts[1:n], closed_loop.switch_bits[1:n], t[:n - 1]
        switches = {name: (bits >> k) & 1 for k, name in enumerate(SWITCHES)}
    if len(read_t):
        rec.log_sensors(read_t, switches=switches, adc_counts={j: counts[:, k] for k, j in enumerate(JOINTS)},
                        angles_deg={j: angle for j, angle in zip(JOINTS, decoded_deg(counts).T)})
    rec.log_contacts(t, {leg: traj.normal_force_n[at, k] for k, leg in enumerate(LEGS)},
                     {leg: traj.tangential_force_n[at, k] for k, leg in enumerate(LEGS)})


def log_closed_loop(rec, t: np.ndarray, run) -> None:
    """/physics/sensors, /physics/input_currents and /physics/spikes of a closed-loop run (see the module docstring);
    `t` are the trajectory's tick ends (tick k ends at t[k])."""
    n = min(len(t), run.ticks)
    levels = run.sensor_levels[1:n]
    series = {name: levels[:, k] for k, name in enumerate(run.input_names) if len(levels) and np.isfinite(levels[:, k]).all()}
    if series:
        rec.log_scalars(t[:n - 1], "sensors", series, units="switches 0/1, angles deg, drive level")
    currents = run.input_currents[:n]
    if np.isfinite(currents).all():
        rec.log_scalars(t[:n], "input_currents", {name: currents[:, k] for k, name in enumerate(run.neuron_names)},
                        units="the network's current units (i_ext of dv/dt)")
    steps, neurons = run.spikes()
    keep = steps < n * run.steps_per_tick
    rec.log_spikes(steps[keep] * run.h_s, neurons[keep], list(run.neuron_names))
