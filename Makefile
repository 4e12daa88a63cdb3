# The verbs users type. Every target sets itself up through `install` (creates .venv once).
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

# One BLAS/OpenMP thread per process: measured 3x faster TD3 than leaving it unset.
export OMP_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1

.PHONY: install test test-fast smoke bench replicate study perf lint experts readme

install: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e '.[test,metadrive]'
	touch $(STAMP)

test: install
	$(BIN)/pytest

test-fast: install
	$(BIN)/pytest -m "not slow"

smoke: install
	$(BIN)/benchsuite run suites/smoke.yaml
	$(BIN)/benchsuite report results/smoke

# The benchmark: suites/bench.yaml on local worker processes (resumable: a second `make bench`
# skips the finished runs), then its leaderboard beside the committed baseline, the verdicts
# of the suite's comparisons, and the plots (results/bench/report/).
bench: install
	$(BIN)/benchsuite run suites/bench.yaml; status=$$?; \
	$(BIN)/benchsuite report results/bench --baseline baselines/bench && exit $$status

# The source paper's experiment on one shared human-intervention dataset per task: collects
# the datasets when missing, runs PVP against PVP_reweight 2:1 and the ratio sweep (resumable),
# then the leaderboard and every ratio against pvp beside the committed baseline, and the
# paper's figures.
replicate: install
	$(BIN)/benchsuite run suites/paper-replication.yaml --workers 2; status=$$?; \
	$(BIN)/benchsuite report results/paper-replication \
		--baseline baselines/paper-replication && exit $$status

# The shipped Optuna study of the human:agent ratio (resumable; storage results/studies/).
study: install
	$(BIN)/benchsuite study run suites/ratio-study.yaml --workers 2

# Training speed of PVP-TD3 against stock SB3 TD3 in one invocation; writes results/perf.json.
perf: install
	$(BIN)/benchsuite perf

# The committed baselines' reports and the README's tables, rewritten from the committed runs.
readme: install
	$(BIN)/python baselines/readme_tables.py

experts: install
	$(BIN)/benchsuite experts --episodes 10

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy
