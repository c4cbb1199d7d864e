# mpsfdm: `make test` sets everything up and runs the suite; `make report` is the main job.
PY      ?= python3
VENV    ?= .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
BUILD   ?= build
REPORT  ?= full
export NUMBA_CACHE_DIR ?= $(abspath $(BUILD))/numba-cache
export MPLBACKEND := Agg

# the study list (STUDIES) and the results each study reads come from the one registration,
# studies/registry.py (stdlib only, so that make can read it before the environment exists)
RESULTS := $(BUILD)/studies/$(REPORT)
include $(BUILD)/studies.mk
$(BUILD)/studies.mk: studies/registry.py
	@mkdir -p $(BUILD)
	$(PY) studies/registry.py make > $@
STUDY_SRC := $(wildcard scene/*.py fdm/*.py mps/*.py compare/*.py mpsfdm/shared/*.py)

.PHONY: all help setup lint test test-quick test-full report studies paper bench coverage clean $(STUDIES)

all: test

help:
	@echo "make test          set up .venv (first run) and run ruff and the whole test suite"
	@echo "make test-quick    the same without the tests marked slow"
	@echo "make test-full     the long forms of the coverage and off-grid checks (tests marked full)"
	@echo "make report        run every study and write the report (REPORT=full: build/report/index.html;"
	@echo "                   REPORT=quick: build/report/quick/index.html; REPORT=smoke: the smallest runs,"
	@echo "                   build/report/smoke/index.html; the modes never share results)"
	@echo "make STUDY         one study into build/studies/REPORT/STUDY: $(STUDIES)"
	@echo "make studies       every study (make -j runs them side by side; make report runs JOBS = the cores at once)"
	@echo "make bench         FDM and MPS throughput (Devito when the bench extra is installed) -> build/bench/bench.json"
	@echo "make coverage      verify's error band over a drawn corpus of exact cases -> build/coverage/coverage.md"
	@echo "make setup | lint | clean"
	@echo "variables: REPORT=full|quick|smoke  BUILD=$(BUILD)  VENV=$(VENV)  PY=$(PY)  NUMBA_CACHE_DIR=$(NUMBA_CACHE_DIR)"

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
	$(BIN)/python -m pytest -q -n auto -m "not slow and not full"

# the long forms of the coverage and off-grid checks (tests marked full; about 45 CPU minutes)
test-full: lint
	$(BIN)/python -m pytest -q -n auto -m full

# Each study writes build/studies/<mode>/<study>/result.nc (the modes never share results);
# make reruns it only when code changed.
$(RESULTS)/%/result.nc: $(STAMP) studies/%.py studies/common.py studies/sweep.py studies/text.py $(STUDY_SRC)
	$(BIN)/python -m studies $* --mode $(REPORT) --out $(RESULTS)

$(STUDIES): %: $(RESULTS)/%/result.nc

# build/report/index.html for the full mode, build/report/<mode>/index.html for REPORT=quick or smoke
REPORT_HTML := $(BUILD)/report/$(if $(filter full,$(REPORT)),,$(REPORT)/)index.html
# every study's runs first, in one sweep (studies/prefetch.py): the studies then find them in the
# run cache, and no study's own sweep ends on one busy worker while the others wait
PREFETCHED := $(RESULTS)/runs/prefetched
$(PREFETCHED): $(STAMP) $(wildcard studies/*.py) $(STUDY_SRC)
	$(BIN)/python -m studies.prefetch --mode $(REPORT) --out $(RESULTS)
	@mkdir -p $(dir $@)
	touch $@

# then the studies, as many at once as the machine has cores (they read the run cache; the order
# between them is studies.mk's), each on its share of the cores: OpenBLAS's and numba's threads
# spin at their barriers, and a study's two threads beside another study's (or the stability
# study's two dask workers) took layouts from 87 s to over 6 min in the full build
CORES := $(shell nproc 2>/dev/null || echo 1)
JOBS ?= $(CORES)
SHARE := $(shell echo $$(( $(CORES) / $(JOBS) > 1 ? $(CORES) / $(JOBS) : 1 )))
report: $(PREFETCHED)
	OPENBLAS_NUM_THREADS=$(SHARE) OMP_NUM_THREADS=$(SHARE) NUMBA_NUM_THREADS=$(SHARE) $(MAKE) --no-print-directory -j$(JOBS) studies
	$(BIN)/python -m report --studies $(RESULTS) --out $(REPORT_HTML)

# the longest first, so that no long study starts last beside an idle core: stability (its own
# solver calls, not runs, so not prefetched), then claims, which mps_variants needs, then the
# analysis-heavy mps_variants, layouts and convergence; make may still take the others before
# mps_variants while it waits for claims (clean full build of 7fc4be1: stability 218 s on one
# core, the other eleven about 250 s on the other, mps_variants last)
FIRST_STUDIES := stability claims mps_variants layouts convergence
studies: $(foreach s,$(FIRST_STUDIES) $(filter-out $(FIRST_STUDIES),$(STUDIES)),$(RESULTS)/$(s)/result.nc)

bench: $(STAMP)
	$(BIN)/python -m mpsfdm.suite --out $(BUILD)/bench/bench.json

# verify over generated exact cases (tests/helpers/exact_cases.py): seed, Lamb cases, plane pulses
COVERAGE ?= 5 5 4
coverage: $(STAMP)
	$(BIN)/python tests/helpers/exact_cases.py $(COVERAGE) $(BUILD)/coverage

clean:
	rm -rf $(BUILD) .pytest_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
