"""Figures of the physics stage: the thesis GUI's torque plots, a contact run, the knee fault, the physics GA."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

JOINT_ORDER = ("left_hip", "left_knee", "right_hip", "right_knee")


def _save(fig, path) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


def plot_torque_period(analysis, servos: Mapping, period_slice: slice, title: str, path, sim_torque=None) -> None:
    """The thesis GUI's plots over one period: torques (gravity, net, motor vs stall torque), velocities, accelerations.

    `sim_torque` (joint -> per-tick torque) adds the contact simulation's servo torque for comparison.
    """
    fig, ax = plt.subplots(3, 4, figsize=(13, 7.5), sharex=True)
    t = analysis.t_s[period_slice] - analysis.t_s[period_slice][0]
    for c, joint in enumerate(JOINT_ORDER):
        jt = analysis.joints[joint]
        servo = servos[joint]
        a = ax[0, c]
        a.plot(t, jt.gravity_nm[period_slice], label="gravity")
        a.plot(t, jt.net_nm[period_slice], label="net (I alpha)")
        a.plot(t, jt.motor_nm[period_slice], label="motor (glued foot)", lw=2)
        if sim_torque is not None:
            a.plot(t, sim_torque[joint][period_slice], "k--", lw=1, label="servo (contact sim)")
        for s in (1, -1):
            a.axhline(s * servo.max_torque_nm, color="C3", ls=":", lw=1)
        a.set(title=f"{joint} ({servo.model})", ylabel="torque (N m)" if c == 0 else None)
        b = ax[1, c]
        b.plot(t, jt.omega_rad_s[period_slice], color="C4")
        for s in (1, -1):
            b.axhline(s * servo.max_speed_rad_s, color="C3", ls=":", lw=1)
        b.set(ylabel="angular velocity (rad/s)" if c == 0 else None)
        ax[2, c].plot(t, jt.alpha_rad_s2[period_slice], color="C5")
        ax[2, c].set(xlabel="time in period (s)", ylabel="angular acceleration (rad/s²)" if c == 0 else None)
        stance = jt.stance[period_slice]
        for row in ax[:, c]:
            row.fill_between(t, 0, 1, where=stance, transform=row.get_xaxis_transform(), color="0.9", zorder=0)
    ax[0, 0].legend(fontsize=7, loc="best")
    fig.suptitle(f"{title}: glued-foot torque analysis over one period (grey = stance; dotted = servo limit at 6 V)")
    fig.tight_layout()
    _save(fig, path)


def plot_run(traj, title: str, path, seconds: float = 3.0) -> None:
    """A contact run: hip path, support, commanded vs achieved angles, servo torques vs limits."""
    t = traj.t_s
    sel = t <= t[0] + seconds
    fig, ax = plt.subplots(5, 1, figsize=(10, 11), sharex=True)
    ax[0].plot(t[sel], traj.hip_xz[sel, 0], label="distance along the path (m)")
    ax[0].plot(t[sel], traj.hip_xz[sel, 1], label="hip height (m)")
    ax[0].plot(t[sel], traj.pitch_rad[sel], label="torso pitch (rad)")
    ax[0].legend(fontsize=8)
    ax[0].set(title=f"{title}: contact simulation, first {seconds:g} s")
    for k, leg in enumerate(("left", "right")):
        ax[1].plot(t[sel], traj.normal_force_n[sel, k], label=f"{leg} foot normal force")
    ax[1].set(ylabel="N")
    ax[1].legend(fontsize=8)
    for k, joint in enumerate(JOINT_ORDER):
        line, = ax[2].plot(t[sel], traj.joint_deg[sel, k], label=joint)
        ax[2].plot(t[sel], traj.command_deg[sel, k], ls=":", color=line.get_color())
        ax[3].plot(t[sel], traj.torque_nm[sel, k], color=line.get_color(), label=joint)
    ax[2].set(ylabel="deg (dotted = command)")
    ax[2].legend(fontsize=7, ncol=4)
    ax[3].set(ylabel="servo torque (N m)")
    for k, leg in enumerate(("left", "right")):
        ax[4].plot(t[sel], traj.contact[sel, k] + 1.5 * k, label=f"{leg} foot contact")
    ax[4].set(ylabel="contact (offset)", xlabel="time (s)", yticks=[0, 1, 1.5, 2.5], yticklabels=["L off", "L on", "R off", "R on"])
    fig.tight_layout()
    _save(fig, path)


def plot_knee_fault(runs: Mapping, fault: Mapping, path, *, start_s: float, seconds: float) -> None:
    """Figure 45's effect per reading: the faulty knee's foot height and contact, the opposite hip's deviation.

    `runs`: reading -> (faulty, correct) trajectories on one time axis; a run that fell early is shown from its start.
    """
    fig, ax = plt.subplots(3, len(runs), figsize=(6 * len(runs), 7.5), sharex="col", squeeze=False)
    joint = fault["joint"]
    leg = 1 if joint.startswith("right") else 0
    other = 0 if leg == 1 else 2  # the opposite hip's column in JOINT_ORDER
    for c, (pitch, (faulty, correct)) in enumerate(runs.items()):
        end = min(faulty.t_s[-1], correct.t_s[-1])
        t0 = max(faulty.t_s[0], min(start_s, end - seconds))
        n = min(len(faulty.t_s), len(correct.t_s))
        sel = (faulty.t_s[:n] >= t0) & (faulty.t_s[:n] <= t0 + seconds)
        for traj, name, style in ((correct, "correct knee", ":"),
                                  (faulty, f"{joint} {fault['commanded_deg']:g} -> {fault['reached_deg']:g} deg", "-")):
            ticks = traj.t_s[traj.steps_per_tick - 1::traj.steps_per_tick][: len(traj.points_xz)]
            tsel = (ticks >= t0) & (ticks <= t0 + seconds)
            ax[0, c].plot(ticks[tsel], 1000 * traj.points_xz[: len(ticks)][tsel, leg, 2, 1], style, label=name)
            ax[1, c].plot(traj.t_s[:n][sel], traj.contact[:n][sel, leg] + (0.05 if style == "-" else 0), style, label=name)
        ax[2, c].plot(faulty.t_s[:n][sel], faulty.joint_deg[:n][sel, other] - correct.joint_deg[:n][sel, other], color="C1")
        fell = f", faulty run fell at {faulty.fell_at_s:.2f} s" if faulty.fell_at_s is not None else ""
        ax[0, c].set(title=f"pitch {pitch}{fell}", ylabel=f"{'right' if leg else 'left'} sole height (mm)")
        ax[1, c].set(ylabel="foot contact (0/1)")
        ax[2, c].set(ylabel=f"{JOINT_ORDER[other]}: faulty - correct run (deg)", xlabel="time (s)")
        ax[0, c].legend(fontsize=7)
    fig.suptitle("The knee transfer fault (thesis Figure 45): the swing foot skims the floor, the opposite hip bumps")
    fig.tight_layout()
    _save(fig, path)


def plot_search(history: Mapping[str, np.ndarray], label: str, path) -> None:
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(history["generation"], -np.asarray(history["best_fitness"]), "o-")
    ax.set(xlabel="generation", ylabel="objective (speed, penalised) m/s", title=f"physics GA: {label}")
    fig.tight_layout()
    _save(fig, path)


def plot_push_ladder(ladders: Mapping[str, Mapping], path) -> None:
    """Survival % against the push impulse (log axis), one panel per reading, one line per gait and direction.

    ``ladders``: label -> {"pitch": ..., "ladder": `cpg.physics.disturbance.push_ladder` rows}."""
    readings = sorted({v["pitch"] for v in ladders.values()})
    fig, axes = plt.subplots(1, max(len(readings), 1), figsize=(5.5 * max(len(readings), 1), 3.8), squeeze=False, sharey=True)
    for ax, pitch in zip(axes[0], readings):
        for label, v in ladders.items():
            if v["pitch"] != pitch:
                continue
            for direction in v["ladder"]:
                x = [g["impulse_n_s"] for g in direction["rungs"]]
                y = [g["survival_pct"] for g in direction["rungs"]]
                ax.plot(x, y, "o-" if direction["sign"] > 0 else "s--", ms=3, label=f"{label} {direction['direction']}")
        ax.set_xscale("log")
        rungs = sorted({g["impulse_n_s"] for v in ladders.values() if v["pitch"] == pitch for d in v["ladder"] for g in d["rungs"]})
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xticks(rungs, [f"{r:g}" for r in rungs])
        ax.set_xlabel("push impulse at the hip (N s)")
        ax.set_title(f"pitch {pitch}")
        ax.set_ylim(-5, 105)
        ax.axhline(10, color="grey", lw=0.5)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("survival over the phases (%)")
    axes[0][-1].legend(fontsize=6, ncol=2)
    _save(fig, path)
