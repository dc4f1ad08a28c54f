# `make demo` and `make test` each set up .venv on a fresh machine first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup demo test test-deep lint bench study clean

# Two pytest workers (one a core here); work stealing keeps them busy to the end, whatever
# the order of the long property tests.
PYTEST := $(BIN)/python -m pytest -q -p no:cacheprovider -n auto --dist worksteal

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test,lint]'
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)
	$(BIN)/swarmsim run scenarios/office.toml --planner cfa --out renders/office.mp4

# The scaling study on a local Dask cluster (one worker per core); rerun to resume.
study: $(STAMP)
	$(BIN)/swarmsim sweep studies/scaling.toml --out results/scaling
	$(BIN)/swarmsim sweep report results/scaling

# Every test, the property tests with the derandomized `fast` hypothesis profile (tests/conftest.py).
test: $(STAMP)
	$(PYTEST)

# The same tests with the `deep` profile: 25 times the examples of `make test`, new inputs
# on every run.
test-deep: $(STAMP)
	$(PYTEST) --hypothesis-profile=deep

lint: $(STAMP)
	$(BIN)/ruff check swarmsim tests benchmarks
	$(BIN)/ruff format --check swarmsim tests benchmarks
	$(BIN)/mypy

bench: $(STAMP)
	# extremitypathfinder (the baseline) pins numpy<2 but runs on numpy 2: no deps (numba,
	# which it uses when importable, is one of ours).
	$(BIN)/pip install --quiet --no-deps extremitypathfinder
	$(BIN)/python benchmarks/bench_geodesic.py
	$(BIN)/python benchmarks/bench_contact.py
	$(BIN)/python benchmarks/bench_spanner.py
	$(BIN)/python benchmarks/bench_cfa.py
	$(BIN)/python benchmarks/bench_exact.py
	$(BIN)/python benchmarks/bench_simulation.py
	$(BIN)/python benchmarks/bench_render.py
	$(BIN)/python benchmarks/bench_contest.py --time-limit 20
	$(BIN)/python benchmarks/bench_sweep.py

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache .hypothesis
