# The two commands of the README. Each installs what it needs first.
PYTHON ?= python
PIP ?= $(PYTHON) -m pip

.PHONY: install install-test run test lint bench

install:
	$(PIP) install -q -e .

# marl-eval (whose export test reads ours) pins old versions of what that does not need
install-test:
	$(PIP) install -q -e ".[test]"
	$(PIP) install -q --no-deps id-marl-eval==0.0.4 colorama==0.4.6

run: install
	OMP_NUM_THREADS=2 $(PYTHON) -m phalanx train

# one test process per core (pytest-xdist; every test runs one torch thread)
test: install-test
	$(PYTHON) -m pytest -p no:cacheprovider -n auto tests
	$(PYTHON) -m ruff check .

lint:
	$(PYTHON) -m ruff check . && $(PYTHON) -m ruff format --check .

bench: install
	$(PYTHON) bench/env_throughput.py
