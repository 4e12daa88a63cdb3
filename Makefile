# The verbs users type. Every target sets itself up through `install` (creates .venv once).
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

# One BLAS/OpenMP thread per process: measured 3x faster TD3 than leaving it unset.
export OMP_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1

.PHONY: install test test-fast smoke bench perf lint experts

install: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e '.[test]'
	touch $(STAMP)

test: install
	$(BIN)/pytest

test-fast: install
	$(BIN)/pytest -m "not slow"

smoke: install
	$(BIN)/benchsuite run suites/smoke.yaml
	$(BIN)/benchsuite report results/smoke

# Until the suites issue lands: the simulated human on five tasks, measured now: the expert's
# own skill, and how its intention rule treats stand-in agents.
BENCH_TASKS := reach-v3 drawer-close-v3 button-press-topdown-v3 door-open-v3 pick-place-v3
bench: install
	$(BIN)/benchsuite experts --tasks $(BENCH_TASKS) --episodes 10
	$(BIN)/benchsuite human calibrate --tasks $(BENCH_TASKS) --steps 1000

# Training speed of PVP-TD3 against stock SB3 TD3 in one invocation; writes results/perf.json.
perf: install
	$(BIN)/benchsuite perf

experts: install
	$(BIN)/benchsuite experts --episodes 10

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
