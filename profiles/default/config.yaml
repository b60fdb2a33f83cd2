# Applied automatically by Snakemake 9 (workflow-specific profile).
cores: 2
printshellcmds: true
show-failed-logs: true
