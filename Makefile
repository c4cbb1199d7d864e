# mpsfdm: `make test` sets everything up and runs the suite; `make report` is the main job.
PY      ?= python3
VENV    ?= .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
BUILD   ?= build
REPORT  ?= full
export NUMBA_CACHE_DIR ?= $(CURDIR)/$(BUILD)/numba-cache
export MPLBACKEND := Agg

STUDIES := paper convergence speed_error stability mps_variants
STUDY_SRC := $(wildcard scene/*.py fdm/*.py mps/*.py compare/*.py mpsfdm/*.py)

.PHONY: all setup test report paper bench clean $(STUDIES)

all: test

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,sweep]'
	touch $(STAMP)

setup: $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

# Each study writes build/studies/<study>/result.nc; make reruns it only when code changed.
$(BUILD)/studies/%/result.nc: $(STAMP) studies/%.py $(STUDY_SRC)
	$(BIN)/python -m studies $* --mode $(REPORT) --out $(BUILD)/studies

paper: $(BUILD)/studies/paper/result.nc
convergence: $(BUILD)/studies/convergence/result.nc
speed_error: $(BUILD)/studies/speed_error/result.nc
stability: $(BUILD)/studies/stability/result.nc
mps_variants: $(BUILD)/studies/mps_variants/result.nc

$(BUILD)/studies/speed_error/result.nc: $(BUILD)/studies/convergence/result.nc

report: $(foreach s,$(STUDIES),$(BUILD)/studies/$(s)/result.nc)
	$(BIN)/python -m report --studies $(BUILD)/studies --out $(BUILD)/report/index.html

bench: $(STAMP)
	$(BIN)/python -m mpsfdm.bench --suite --out $(BUILD)/bench/bench.json

clean:
	rm -rf $(BUILD) .pytest_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
