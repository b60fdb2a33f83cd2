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
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from cpg.robot import JOINTS

from .sensors import SWITCH_THRESHOLD_N, adc_counts, decoded_deg  # the one sensor model (the threshold: an assumed microswitch force)
from .simulate import LEGS, Trajectory


def tick_samples(traj: Trajectory) -> slice:
    return slice(traj.steps_per_tick - 1, None, traj.steps_per_tick)


def record_physics(traj: Trajectory, mcap_path: str | Path | None, rrd_path: str | Path | None,
                   metadata: Mapping[str, str]) -> None:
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
        log_standard_sensors(rec, t, traj, at)


def log_standard_sensors(rec, t, traj: Trajectory, at: slice) -> None:
    """The standard /sensors and /contacts topics (`cpg.record.standard`), as a robot run has them: the switches by the
    sensor model's rule (the shins never touch), the potentiometers' counts without noise and the angles they decode to."""
    feet = {f"{leg}_foot": (traj.normal_force_n[at, k] > SWITCH_THRESHOLD_N).astype(np.int64) for k, leg in enumerate(LEGS)}
    shins = np.zeros(len(t), dtype=np.int64)
    counts = adc_counts(traj.joint_deg[at])
    rec.log_sensors(t, switches={**feet, "left_shin": shins, "right_shin": shins},
                    adc_counts={j: counts[:, k] for k, j in enumerate(JOINTS)},
                    angles_deg={j: angle for j, angle in zip(JOINTS, decoded_deg(counts).T)})
    rec.log_contacts(t, {leg: traj.normal_force_n[at, k] for k, leg in enumerate(LEGS)},
                     {leg: traj.tangential_force_n[at, k] for k, leg in enumerate(LEGS)})
