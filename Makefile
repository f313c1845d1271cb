# Every user entry point. Targets install the environment they need, so a fresh clone
# needs no manual step: `make test` creates .venv from requirements.lock on first use.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BENCH_DIR := .benchmarks

.PHONY: install test lint format bench clean

install: $(STAMP)

# A new top-level package needs a new editable install, hence the __init__ files.
$(STAMP): requirements.lock pyproject.toml $(wildcard */__init__.py)
	@command -v $(PYTHON) >/dev/null || { echo "error: $(PYTHON) not found (Python 3.11 is required)"; exit 1; }
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $(STAMP)

## test: unit, property and checker tests (the README's test command)
test: $(STAMP)
	$(PY) -m pytest -n 2 --benchmark-disable -q

## lint: ruff lint and format check
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: $(STAMP)
	$(VENV)/bin/ruff check --fix .
	$(VENV)/bin/ruff format .

## bench: pytest-benchmark speed tests; JSON saved under .benchmarks/
bench: $(STAMP)
	mkdir -p $(BENCH_DIR)
	$(PY) -m pytest tests/benchmarks -p no:xdist --benchmark-only \
		--benchmark-columns=median,iqr,ops,rounds --benchmark-sort=name \
		--benchmark-autosave --benchmark-storage=$(BENCH_DIR) \
		--benchmark-json=$(BENCH_DIR)/latest.json
	$(PY) tests/benchmarks/summarise.py $(BENCH_DIR)/latest.json

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis
