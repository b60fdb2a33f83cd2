# Two entry points (see README): `make pipeline` and `make test`.
# Both create the virtual environment .venv on first use, from pinned versions
# (direct dependencies in pyproject.toml, everything below them in constraints.txt).
PYTHON ?= python3.11
VENV := .venv
STAMP := $(VENV)/.installed
CORES ?= 2

SYSTEM_STAMP := $(VENV)/.system-packages

$(SYSTEM_STAMP): tools/system-packages.txt tools/install_system_packages.sh
	bash tools/install_system_packages.sh
	mkdir -p $(VENV) && touch $(SYSTEM_STAMP)

$(STAMP): pyproject.toml constraints.txt $(SYSTEM_STAMP)
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet -c constraints.txt -e '.[test,pipeline,cluster]'
	$(VENV)/bin/rerun analytics disable >/dev/null 2>&1 || true
	touch $(STAMP)

.PHONY: install pipeline test benchmark clean
install: $(STAMP)

pipeline: $(STAMP)
	$(VENV)/bin/snakemake --cores $(CORES)

test: $(STAMP)
	$(VENV)/bin/python -m pytest -n $(CORES) tests

benchmark: $(STAMP)
	$(VENV)/bin/python benchmarks/run_all.py

clean:
	rm -rf results logs .snakemake
