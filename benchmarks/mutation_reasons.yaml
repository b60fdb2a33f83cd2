# Why each surviving mutant of benchmarks/mutation.py is kept (reports/benchmarks/mutation.md).
# One entry per survivor: its module, operator (as cosmic-ray names it) and the source line it
# changes; reason: an equivalent mutant (cannot change behaviour) or a hole left open, with why.
[]
