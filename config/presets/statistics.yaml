# Statistics preset: every GA stage repeated over 100 seeds, for distributions instead of one run.
#   snakemake --cores 2 --configfile config/presets/statistics.yaml          # locally
#   snakemake --profile profiles/slurm --configfile config/presets/statistics.yaml   # on SLURM
# Merged over config/config.yaml (Snakemake's --configfile); every other setting stays as there.
# Each seed is its own job and output file, so a killed run continues where it stopped.
stage1:
  # stages 1 and 2 (every stage-2 sweep) with seeds 0 .. 99: one job per seed
  statistics_seeds: 100
human:
  # the whole human-controller protocol with seeds 1 .. 100: one job per joint and seed
  statistics_seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64, 65, 66, 67, 68, 69, 70, 71, 72, 73, 74, 75, 76, 77, 78, 79, 80, 81, 82, 83, 84, 85, 86, 87, 88, 89, 90, 91, 92, 93, 94, 95, 96, 97, 98, 99, 100]
