# Two commands do all the set-up on a fresh machine: `make run` and `make test`.
# Both create .venv at the repo root (and reinstall when pyproject.toml changes).
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
BIN := $(VENV)/bin

.PHONY: run test test-all test-durations coverage bench lint format clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

run: $(STAMP)  ## the main job on its embedded default: exact MaxEnt IRL on a gridworld
	$(BIN)/gac-train

test: $(STAMP)  ## the fast tier (minutes): all but @pytest.mark.integration, slow and gpu
	$(BIN)/python -m pytest -q

test-all: $(STAMP)  ## the full suite, gpu excluded (`pytest -m gpu` on a CUDA machine); CI runs it
	$(BIN)/python -m pytest -q -m 'not gpu'

MARKERS ?= not gpu
test-durations: $(STAMP)  ## seconds per test file and tier (MARKERS='...' for a selection)
	$(BIN)/python -m pytest -q -m '$(MARKERS)' --durations-by-file

coverage: $(STAMP)  ## line coverage of gac/ by the fast tier, then by the full suite
	COVERAGE_FILE=.coverage.fast $(BIN)/python -m pytest -q --cov --cov-report=
	COVERAGE_FILE=.coverage.all $(BIN)/python -m pytest -q -m 'not gpu' --cov --cov-report=
	@echo "line coverage of gac/: fast tier" \
	  "$$(COVERAGE_FILE=.coverage.fast $(BIN)/coverage report --format=total)%, full suite" \
	  "$$(COVERAGE_FILE=.coverage.all $(BIN)/coverage report --format=total)%"

BENCH_STAMP := $(VENV)/.installed-bench

$(BENCH_STAMP): $(STAMP)
	$(BIN)/pip install --quiet -e '.[dev,bench]'
	touch $(BENCH_STAMP)

bench: $(BENCH_STAMP)  ## benchmarks (installs the bench extra: SB3); results go to bench/results/
	mkdir -p bench/results
	$(BIN)/python -m bench.run_all

lint: $(STAMP)
	$(BIN)/ruff check gac tests bench
	$(BIN)/ruff format --check gac tests bench

format: $(STAMP)
	$(BIN)/ruff format gac tests bench
	$(BIN)/ruff check --fix gac tests bench

clean:
	rm -rf $(VENV) .pytest_cache .coverage*
