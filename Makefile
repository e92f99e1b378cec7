# fluidrod — quick start:  make demo   (set up and run the reference case)
#                          make test   (set up and run the tests)
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench docs clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

demo: $(STAMP)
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
