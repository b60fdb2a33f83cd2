# Two entry points (see README): `make pipeline` and `make test`.
# Both create the virtual environment .venv on first use, from the exact versions
# in constraints.txt (pyproject.toml holds the compatible ranges).
PYTHON ?= python3.11
VENV := .venv
STAMP := $(VENV)/.installed
CORES ?= 2

# Debian packages by group (tools/system-packages.txt): the pipeline needs rendering and the
# firmware tools; the tests also the browser and the one-node SLURM cluster.
SYSTEM_PIPELINE := $(VENV)/.system-pipeline
SYSTEM_TEST := $(VENV)/.system-test

$(SYSTEM_PIPELINE): tools/system-packages.txt tools/install_system_packages.sh
	bash tools/install_system_packages.sh pipeline firmware
	mkdir -p $(VENV) && touch $@

$(SYSTEM_TEST): tools/system-packages.txt tools/install_system_packages.sh
	bash tools/install_system_packages.sh pipeline firmware test cluster
	mkdir -p $(VENV) && touch $@

$(STAMP): pyproject.toml constraints.txt $(SYSTEM_PIPELINE)
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet -c constraints.txt -e '.[test,pipeline,cluster]'
	$(VENV)/bin/rerun analytics disable >/dev/null 2>&1 || true
	touch $(STAMP)

.PHONY: install pipeline test benchmark mutation clean
install: $(STAMP)

pipeline: $(STAMP)
	$(VENV)/bin/snakemake --cores $(CORES)

test: $(STAMP) $(SYSTEM_TEST)
	$(VENV)/bin/python -m pytest -n $(CORES) tests

benchmark: $(STAMP)
	$(VENV)/bin/python benchmarks/run_all.py

# mutation testing (benchmarks/mutation.py): a seeded sample of mutants per package, tens of minutes
mutation: $(STAMP)
	$(VENV)/bin/pip install --quiet -c constraints.txt -e '.[mutation]'
	$(VENV)/bin/python benchmarks/mutation.py

clean:
	rm -rf results logs .snakemake
