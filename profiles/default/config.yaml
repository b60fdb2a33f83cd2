# Applied automatically by Snakemake 9 (workflow-specific profile).
cores: 2
printshellcmds: true
show-failed-logs: true
# The ILP scheduler (pulp is installed) solves a problem each time a job ends: measured as a third of
# Snakemake's own CPU on the default pipeline; greedy picks by priority and is enough for a few cores.
scheduler: greedy
