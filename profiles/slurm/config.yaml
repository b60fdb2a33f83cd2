# Snakemake 9 profile for a SLURM cluster: `snakemake --profile profiles/slurm` runs the pipeline
# (and its statistics mode, e.g. `--configfile config/presets/statistics.yaml`) as SLURM jobs
# through snakemake-executor-plugin-slurm (pinned in pyproject.toml, extra "cluster").
# Cores, memory and run time of every job come from the rules' `threads:` and `resources:`;
# the many small per-seed jobs are bundled by their `group:` (group-components below).
# Site settings: add slurm_account and slurm_partition under default-resources below (the plugin
# otherwise guesses the account from sacct and uses the cluster's default partition).
executor: slurm
jobs: 100                       # SLURM jobs in the queue at once
latency-wait: 60                # shared file systems may show outputs late
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true          # a killed run resumes: incomplete outputs are redone, finished ones kept
slurm-logdir: logs/slurm
slurm-init-seconds-before-status-checks: 20
# Threads and resources, one home (issue 25 item 5): a rule states `threads:` / `resources:` only where it
# differs from these defaults. Every rule's measured peak memory is below 500 MB
# (results/benchmarks/<rule>/*.tsv, max_rss). The defaults live here, not in profiles/default: that
# workflow profile is applied with this one, and a default-resources there would replace these
# (site settings included) rather than merge with them.
default-resources:
  mem_mb: 1000
  runtime: 15                   # minutes
# CPUs per job: the rule's threads (Snakemake's default 1 for every job but the hardware runs, which take
# --cores: two 1-thread jobs finish sooner than one 2-thread job, the kernel runs 1.6x on 2 threads). A group
# of seeds runs --cores of them side by side (2 from profiles/default, which Snakemake applies
# after this profile), the rest in series. On bigger nodes pass e.g. --cores 16.
# jobs of one group that SLURM runs as one allocation (one sbatch per bundle, not per seed)
group-components:
  stage_statistics_seeds: 10    # 10 seeds of stages 1+2 per SLURM job
  human_statistics_seeds: 10    # 10 (joint, seed) human-controller runs per SLURM job
