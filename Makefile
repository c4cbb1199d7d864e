# mpsfdm: `make test` sets everything up and runs the suite; `make report` is the main job.
PY      ?= python3
VENV    ?= .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
BUILD   ?= build
REPORT  ?= full
export NUMBA_CACHE_DIR ?= $(abspath $(BUILD))/numba-cache
export MPLBACKEND := Agg

STUDIES := paper pickers convergence lamb crack layouts speed_error stability mps_variants error_budget absorbing
STUDY_SRC := $(wildcard scene/*.py fdm/*.py mps/*.py compare/*.py mpsfdm/*.py mpsfdm/shared/*.py)

.PHONY: all help setup lint test test-quick report paper bench clean $(STUDIES)

all: test

help:
	@echo "make test          set up .venv (first run) and run ruff and the whole test suite"
	@echo "make test-quick    the same without the tests marked slow"
	@echo "make report        run every study and write the report (REPORT=full: build/report/index.html;"
	@echo "                   REPORT=quick: build/report/quick/index.html; the modes never share results)"
	@echo "make STUDY         one study into build/studies/REPORT/STUDY: $(STUDIES)"
	@echo "make bench         FDM and MPS throughput (Devito when the bench extra is installed) -> build/bench/bench.json"
	@echo "make setup | lint | clean"
	@echo "variables: REPORT=full|quick  BUILD=$(BUILD)  VENV=$(VENV)  PY=$(PY)  NUMBA_CACHE_DIR=$(NUMBA_CACHE_DIR)"

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,sweep,export]'
	@# the report's browser test drives Debian's Chromium (tests/helpers/browser.py); root on Debian installs it
	command -v chromium >/dev/null 2>&1 || ! command -v apt-get >/dev/null 2>&1 || [ "$$(id -u)" != 0 ] || \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >/dev/null || \
	  (apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >/dev/null)
	touch $(STAMP)

setup: $(STAMP)

LINTED := scene fdm mps compare studies report mpsfdm tests

lint: $(STAMP)
	$(BIN)/ruff check $(LINTED)

# pytest-xdist: one worker per core (the longest test starts first, tests/conftest.py)
test: lint
	$(BIN)/python -m pytest -q -n auto

test-quick: lint
	$(BIN)/python -m pytest -q -n auto -m "not slow"

# Each study writes build/studies/<mode>/<study>/result.nc (the modes never share results);
# make reruns it only when code changed.
RESULTS := $(BUILD)/studies/$(REPORT)
$(RESULTS)/%/result.nc: $(STAMP) studies/%.py studies/common.py studies/sweep.py $(STUDY_SRC)
	$(BIN)/python -m studies $* --mode $(REPORT) --out $(RESULTS)

paper: $(RESULTS)/paper/result.nc
pickers: $(RESULTS)/pickers/result.nc
convergence: $(RESULTS)/convergence/result.nc
speed_error: $(RESULTS)/speed_error/result.nc
stability: $(RESULTS)/stability/result.nc
mps_variants: $(RESULTS)/mps_variants/result.nc
lamb: $(RESULTS)/lamb/result.nc
crack: $(RESULTS)/crack/result.nc
layouts: $(RESULTS)/layouts/result.nc
error_budget: $(RESULTS)/error_budget/result.nc
absorbing: $(RESULTS)/absorbing/result.nc

$(RESULTS)/speed_error/result.nc: $(RESULTS)/convergence/result.nc $(RESULTS)/lamb/result.nc

# build/report/index.html for the full mode, build/report/quick/index.html for REPORT=quick
REPORT_HTML := $(BUILD)/report/$(if $(filter full,$(REPORT)),,$(REPORT)/)index.html
report: $(foreach s,$(STUDIES),$(RESULTS)/$(s)/result.nc)
	$(BIN)/python -m report --studies $(RESULTS) --out $(REPORT_HTML)

bench: $(STAMP)
	$(BIN)/python -m mpsfdm.suite --out $(BUILD)/bench/bench.json

clean:
	rm -rf $(BUILD) .pytest_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
