# spm_pin: two commands set everything up on a fresh machine (Python 3.11+ with venv):
#   make study   - install into .venv and run the paper's design study (results/...)
#   make test    - install into .venv (with the dev tools) and run lint, type check and the tests
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STUDY ?= studies/wu2014-optimization.toml

.PHONY: study validation test lint typecheck pytest bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@

study: $(VENV)/.installed
	$(BIN)/spm-pin study run $(STUDY)

validation: $(VENV)/.installed
	$(BIN)/spm-pin simulate studies/wu2014-validation.toml --out results/validation

lint: $(VENV)/.installed
	$(BIN)/ruff check spm_pin urdf_templates tests benchmarks
	$(BIN)/ruff format --check spm_pin urdf_templates tests benchmarks

typecheck: $(VENV)/.installed
	$(BIN)/mypy

pytest: $(VENV)/.installed
	$(BIN)/python -m pytest -q

test: lint typecheck pytest

bench: $(VENV)/.installed
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .mypy_cache .ruff_cache
