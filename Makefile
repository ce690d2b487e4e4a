# hfvlab: set-up, the paper's study, and the test suite. Needs only python3 (>= 3.11).
# The install leaves byte-compiling to the first import: it halves the install's time
# (docs/decisions.md).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install demo test lint bench clean

install: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --no-compile --disable-pip-version-check -e '.[dev]'
	@touch $(STAMP)

demo: install
	$(BIN)/hfvlab trim --vehicle parker2007 --V 7700 --h 85000
	$(BIN)/hfvlab fixed-time --out results/fixed_time
	$(BIN)/hfvlab bounds scenarios/paper.toml
	$(BIN)/hfvlab reproduce --out results/paper --draws 8
	$(BIN)/hfvlab run scenarios/paper.toml --controller lqr --out results/paper/lqr --plot

# The suite is compile-bound and XLA compiles on about one core, so it runs in one pytest
# worker per core (at most 4; docs/decisions.md). No test collected is still exit code 5.
test: install
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -q -n auto --maxprocesses=4

lint: install
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples
	$(BIN)/lint-imports

bench: install
	$(BIN)/python benchmarks/engine.py
	$(BIN)/python benchmarks/study.py
	$(BIN)/python benchmarks/montecarlo.py

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache
