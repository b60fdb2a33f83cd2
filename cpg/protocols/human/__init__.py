"""A spiking controller whose filtered output follows a human joint (docs/model.md#human-like-controller, thesis 15.2, 16.4).

Network (thesis Figure 54): a half-centre CPG1 <-> CPG2 and six "motor" neurons with
CPG1's parameters except their tonic input: CPG3..CPG5 inhibited by CPG1, CPG6..CPG8 by
CPG2. The joint signal is ``sum_k A_k * spikes_k``, low-passed (two RC stages fc1, fc2;
A = B = 0 in the filter, as the thesis' 20 genes have no place for them) and scaled
into the human joint's range. 20 genes, in `GENE_NAMES` order: a3..a8, the six
inhibitions, A3..A8, fc1, fc2.

Fitness: simulate two periods 0 .. 2T (T = 1/f), scale the filtered signal by the
extremes of its second period, sample that period at the n instants of one human period
and return the mean squared error in deg^2.

Choices where the thesis is silent (docs/human_controller.md):
- the second period is the steps round(T/h) .. the run's last (floor(2T/h)); its
  extremes set the scale (as `cpg.readout.angles` does with scale_from_s = T); sample k of the
  human period (time k/(n f)) is compared with step round((T + k/(n f)) / h);
- the scaling range is the human target's own [min, max], so a perfect shape scores 0;
- a member that diverges or whose weighted sum never moves scores +inf;
- a pruned neuron is removed from the network; in the 20-gene vector its A is set to 0
  (so "the summer ignores it" stays true of the vector) and its a and I are kept as they
  were, unused.

Modules by concern: `network` (gene layout, half-centre, Figure 54 builders), `targets`
(the human joint as a fitness target), `fitness` (`ControllerFitness`), `evolve` (GA,
pruning, refinement), `records` (run records, `JointController`), `combined` (joint and
two-leg controllers, the right leg's shift), `job` (one joint's evolution job, its files), `settings`
(the stage's typed settings, `HumanSettings.from_config`).
"""

from cpg.protocols.human.network import (
    FILTER_GENES, GENE_NAMES, HCO, INHIBITOR, JOINTS, LEGS, MOTOR_NEURONS, N_MOTOR, OTHER_HCO, SUMMER_GENES,
    TONIC_GENES, WEIGHT_GENES, HalfCentre, build_network, hco_from_config, load_initial_genes, load_stage1_row,
    load_table07, motor_gene_indices, population_arrays,
)
from cpg.protocols.human.targets import Target, make_target, samples_per_period
from cpg.protocols.human.fitness import ControllerFitness, Evaluation, Window, fitness_window_steps, mse
from cpg.protocols.human.evolve import (
    JointRun, Optimised, Protocol, PruneRound, Stage, drop_weakest, evolve_joint, joint_rng, optimise, protocol_from_config,
    prune, small_summer_weights, summer_shares,
)
from cpg.protocols.human.records import JointController, controller_from_record, load_run_records, run_record
from cpg.protocols.human.combined import (
    LegShift, combined_controller, combined_network, joint_controller, joint_mapping, neuron_name, right_leg_shift,
)

__all__ = [
    "FILTER_GENES", "GENE_NAMES", "HCO", "INHIBITOR", "JOINTS", "LEGS", "MOTOR_NEURONS", "N_MOTOR", "OTHER_HCO",
    "SUMMER_GENES", "TONIC_GENES", "WEIGHT_GENES", "HalfCentre", "build_network", "hco_from_config",
    "load_initial_genes", "load_stage1_row", "load_table07", "motor_gene_indices", "population_arrays",
    "Target", "make_target", "samples_per_period",
    "ControllerFitness", "Evaluation", "Window", "fitness_window_steps", "mse",
    "JointRun", "Optimised", "Protocol", "PruneRound", "Stage", "drop_weakest", "evolve_joint", "joint_rng", "optimise",
    "protocol_from_config", "prune", "small_summer_weights", "summer_shares",
    "JointController", "controller_from_record", "load_run_records", "run_record",
    "LegShift", "combined_controller", "combined_network", "joint_controller", "joint_mapping", "neuron_name",
    "right_leg_shift",
]
