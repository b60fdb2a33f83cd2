# Documents the stack for `snakemake --sdm conda` (not used on machines without conda;
# the Makefile installs the same pins from pyproject.toml into .venv).
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -e ../..
