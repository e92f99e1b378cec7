# fluidrod — quick start:  make demo   (set up and run the reference case)
#                          make test   (set up and run the tests)
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
CORE   := $(VENV)/.core
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench docs clean

# the demo needs fluidrod and its core dependencies only (numpy, scipy, matplotlib, pint)
$(CORE): pyproject.toml
	@echo "make: setting up $(VENV) with fluidrod and its core dependencies"
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e .
	touch $(CORE)

# the tests, lint, docs and benchmarks need the extras (CAD, FEM, trials, docs)
$(STAMP): $(CORE) pyproject.toml
	@echo "make: installing the extras for tests, lint and docs (a few minutes on a first run)"
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

demo: $(CORE)
	@echo "make: running the paper's method on the built-in cases -> out/report/"
	$(BIN)/fluidrod reproduce --out out/report

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/mypy src
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -q -n auto

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples
	$(BIN)/mypy src
	$(BIN)/lint-imports

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py --out benchmarks/results.md
	$(BIN)/python benchmarks/calibration.py --out benchmarks/calibration.md

clean:
	rm -rf $(VENV) out site .pytest_cache .mypy_cache .ruff_cache

docs: $(STAMP)
	$(BIN)/mkdocs build --strict
