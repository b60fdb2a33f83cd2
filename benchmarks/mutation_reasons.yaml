# Why each surviving mutant of benchmarks/mutation.py is kept (reports/benchmarks/mutation.md).
# One entry per survivor: its module, operator (as cosmic-ray names it) and the source line it
# changes; reason: EQUIVALENT (cannot change behaviour) or HOLE (a gap in the tests), with why.
# Run of 2026-12-22 on af6f77a (seed 0).
- module: cpg/robot/torques.py
  operator: core/ReplaceBinaryOperator_BitOr_LShift
  source: "def servo_margins(analysis: TorqueAnalysis, servos: Mapping[str, Servo], period_s: float | None = None,"
  reason: "EQUIVALENT: an annotation; with `from __future__ import annotations` it is never evaluated"
- module: cpg/hardware/virtual.py
  operator: core/ReplaceBinaryOperator_BitOr_Mul
  source: "def __init__(self, target: str = \"host\", settings: ServoSettings | None = None, *,"
  reason: "EQUIVALENT: an annotation, never evaluated"
- module: cpg/physics/validation.py
  operator: core/ReplaceBinaryOperator_BitOr_LShift
  source: "def dspic_commands(controller_path: str | Path, duration_s: float, frame_s: float, backend: str = \"numba\") -> Commands:"
  reason: "EQUIVALENT: an annotation, never evaluated"
- module: cpg/hardware/session.py
  operator: core/ReplaceComparisonOperator_Eq_LtE
  source: "return self.last is not None and self.step(s) == 0"
  reason: "EQUIVALENT: step() is a distance modulo the tick counter's range, never negative once a sample was seen"
- module: cpg/readout/filter.py
  operator: core/ReplaceTrueWithFalse
  source: "@dataclass(frozen=True)"
  reason: "EQUIVALENT in behaviour: nothing assigns to a Ripple; frozen only guards against a future misuse"
- module: cpg/hardware/compare.py
  operator: core/NumberReplacer
  source: "scores[lag] = (a * b).sum() / denom if denom > 0 else -np.inf"
  reason: "HOLE (near-equivalent): denom is the product of two deviations in degrees over hundreds of ticks, far above 1 whenever a joint moves; only a joint that barely moves (< ~0.05 deg) would be scored differently, and no test compares one"
- module: cpg/hardware/compare.py
  operator: core/NumberReplacer
  source: "jitter = float(np.std(np.diff(s[\"host_time_s\"])[np.diff(s[\"tick\"]) == 1]) * 1e3)"
  reason: "HOLE: the arrival jitter is only reported (hardware benchmark, hw compare's text); no test feeds a journal with known arrival times and checks it"
- module: cpg/hardware/link.py
  operator: core/ReplaceBinaryOperator_Add_BitXor
  source: "deadline = time.monotonic() + self.ack_timeout_s"
  reason: "HOLE in this job's test set only: Link runs only in tests/test_hardware_virtual.py (a virtual robot, minutes per run, left out here), which fails at once on it (TypeError in every command)"
- module: cpg/hardware/link.py
  operator: core/NumberReplacer
  source: "def __init__(self, port, *, ack_timeout_s: float = 0.1, retries: int = 10) -> None:"
  reason: "HOLE (timing only): a longer ACK timeout changes only how long a lost ACK is waited for; the fault tests (virtual robot, outside this set) pass with either"
- module: cpg/hardware/plan.py
  operator: core/ReplaceComparisonOperator_Eq_Lt
  source: "if len(angles) == 0:"
  reason: "HOLE: no test feeds a playback table with a header and no rows (tests/test_hardware_cli.py, not in this set, has none either)"
- module: cpg/hardware/virtual.py
  operator: core/ReplaceBinaryOperator_Div_LShift
  source: "out = root / digest.hexdigest()[:16]"
  reason: "HOLE in this job's test set only: build_virtual runs only in the virtual-robot tests (left out here: minutes per run), which fail at once on it (TypeError)"
- module: cpg/hardware/session.py
  operator: core/ReplaceBinaryOperator_Mul_Pow
  source: "time.sleep(3 * TICK_S)  # so that the recording ends with the robot's own word that it stopped"
  reason: "HOLE (timing only): 3**0.02 s = 1.02 s instead of 60 ms after a stop; run_session is exercised only by the virtual-robot tests, outside this set"
- module: cpg/readout/scaling.py
  operator: core/ReplaceComparisonOperator_Gt_NotEq
  source: "top = np.where(top > 0, top, 1.0)"
  reason: "HOLE: no test scales a joint whose filtered signal never goes positive (a window maximum below 0), where the mutant flips the angle's sign"
- module: cpg/readout/angles.py
  operator: core/ReplaceBinaryOperator_Sub_BitXor
  source: "return idx * h - start_s, {k: v[idx] for k, v in self.angles.items()}"
  reason: "HOLE: AngleRun.servo_samples (used by the canonical_application rule) is tested only for its input errors, never for the samples it returns"
- module: cpg/readout/angles.py
  operator: core/ReplaceBinaryOperator_Div_LShift
  source: "k0 = int(round(start_s / h))"
  reason: "HOLE: as above, servo_samples' values are never checked"
- module: cpg/readout/angles.py
  operator: core/ReplaceBinaryOperator_Mul_Pow
  source: "t = np.arange(result.raster.shape[1]) * net.h"
  reason: "HOLE in this job's test set only: run_angles' time axis is read by the 1.5 Hz gait tests of tests/test_angles.py, deselected here (20-40 s per run)"
- module: cpg/readout/angles.py
  operator: core/ReplaceComparisonOperator_LtE_Gt
  source: "if not (_is_real(scale_from_s) and math.isfinite(scale_from_s) and 0 <= scale_from_s < duration_s):"
  reason: "HOLE in this job's test set only: the mutant refuses every run_angles call, which only the deselected 1.5 Hz gait tests make"
- module: cpg/readout/angles.py
  operator: core/ReplaceComparisonOperator_IsNot_Is
  source: "if run.v is not None:"
  reason: "HOLE in this job's test set only: record_controller_run's traces are checked by the recording tests (tests/test_record*.py), not in this set"
- module: cpg/physics/model.py
  operator: core/ReplaceBinaryOperator_Add_Mul
  source: "return iyy + self.torso_mass_kg * (h / 2) ** 2"
  reason: "HOLE: the torso's pitch inertia about the hip (parallel-axis term) is not constrained by the physics tests at this commit (issue 28 item 1, helper A)"
- module: cpg/physics/validation.py
  operator: core/ReplaceBinaryOperator_Div_Mod
  source: "return Commands(rows, tick_s, t0_s=tick_s), 1.0 / (len(angles) * tick_s)"
  reason: "HOLE: the table replay's frequency (1 / (rows x tick)) is not checked by a test"
- module: cpg/physics/metrics.py
  operator: core/ReplaceBinaryOperator_BitAnd_RShift
  source: "scuff_time = float((contact_w & swing).sum() / in_swing) if in_swing else 0.0"
  reason: "HOLE: no constructed gait with a known scuff time (a swing foot on the ground); the mutant counts ground contact outside swing instead"
- module: cpg/physics/evaluate.py
  operator: core/ReplaceBinaryOperator_Add_LShift
  source: "return GaitRun(commands, traj, metrics, glued, margins, judged, slice(first, first + period))"
  reason: "HOLE: GaitRun's judged window is used only by the report and figures; no test reads it"
- module: cpg/physics/disturbance.py
  operator: core/NumberReplacer
  source: "disturbance=sc.disturbance, stop_after_fall_s=0.2)"
  reason: "HOLE: no test checks how long a disturbed run goes on after a fall (0.2 s); the mutant stops it at the fall"
