# Bearing test-rig emulator: the two commands of the quick start are `make demo` and
# `make test`. Every target bootstraps what it needs (venv, pinned wheels, colcon build)
# and skips what is already up to date (stamp files: .venv/.stamps/venv for the venv,
# ros_ws/.build-stamp for this tree's workspace, so several clones may share one VENV).
SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
VENV ?= $(ROOT)/.venv
STAMPS := $(VENV)/.stamps
BUILD_STAMP := $(ROOT)/ros_ws/.build-stamp
export VENV

# Everything colcon builds from: a change to any of these rebuilds the workspace.
PKG_SOURCES := $(shell find $(ROOT)/bearing_msgs $(ROOT)/bearing_common $(ROOT)/bearing_bag $(ROOT)/bearing_sim $(ROOT)/bearing_diag \
    $(ROOT)/bearing_foxglove $(ROOT)/bearing_fleet \
    -type f \( -name '*.py' -o -name '*.msg' -o -name '*.xml' -o -name '*.txt' -o -name '*.cfg' \
    -o -name '*.yaml' -o -name '*.csv' -o -name '*.json' \) -not -path '*/test/*' -not -path '*/__pycache__/*' 2>/dev/null)

# Run a command inside the suite's environment (venv + ROS 2 + install space).
IN_ENV := . $(ROOT)/tools/env.sh &&

.PHONY: all bootstrap build lint test test-unit test-integration demo validate bench match sim2real fleet clean distclean help

help:
	@echo "make demo       the main job: the seed's experiment on the node suite, with a report"
	@echo "make test       the lint gate (ruff) and every test (unit and integration)"
	@echo "make validate   model validation against the seed (reports/validation.*)"
	@echo "make sim2real   classifier trained on simulated CWRU-stand records, tested on the real ones (reports/sim2real.*)"
	@echo "make bench      benchmarks (reports/bench.json, reports/bench.md, the README's Measured table)"
	@echo "make match      real CWRU records vs their simulated twins (reports/match.md, reports/match.json)"
	@echo "make fleet      a fleet of rigs from a fleet file: make fleet FLEET=bearing_fleet/config/two_rigs.yaml"
	@echo "make build      bootstrap .venv and colcon build the workspace only"
	@echo "make clean      remove the colcon build/install/log (keeps .venv)"

bootstrap: $(STAMPS)/venv
build: $(BUILD_STAMP)

$(STAMPS)/venv: $(ROOT)/requirements.txt $(ROOT)/requirements-common.txt $(ROOT)/tools/bootstrap.sh $(ROOT)/tools/fix_rosidl_paths.py
	@$(ROOT)/tools/bootstrap.sh venv

# Benchmark-only extras (requirements-bench.txt: the diagnostics' peers, scikit-learn), constrained
# by the suite's pins so they never move numpy/scipy under the tests; make bench and make sim2real.
$(STAMPS)/bench-extras: $(STAMPS)/venv $(ROOT)/requirements-bench.txt
	@$(VENV)/bin/python -m pip install -q -r $(ROOT)/requirements-bench.txt -c $(ROOT)/requirements-common.txt
	@touch $@

$(BUILD_STAMP): $(STAMPS)/venv $(PKG_SOURCES)
	@$(ROOT)/tools/bootstrap.sh build

lint: $(STAMPS)/venv
	@cd $(ROOT) && $(VENV)/bin/ruff check .

# The suite on pytest-xdist workers, each on an isolated ROS_DOMAIN_ID of its own (tests/conftest.py),
# a test module on one worker (its module fixtures built once): two workers, or one on a 1-core
# machine; TEST_WORKERS=0 runs it in this process, serially.
TEST_WORKERS ?= $(shell n=$$(nproc 2>/dev/null || echo 1); [ "$$n" -gt 2 ] && n=2; echo $$n)
PYTEST := python -m pytest -n $(TEST_WORKERS) --dist loadscope

test: $(BUILD_STAMP) lint
	@$(IN_ENV) cd $(ROOT) && $(PYTEST)

test-unit: $(BUILD_STAMP)
	@$(IN_ENV) cd $(ROOT) && $(PYTEST) bearing_common/test bearing_bag/test bearing_sim/test bearing_diag/test bearing_foxglove/test bearing_fleet/test

test-integration: $(BUILD_STAMP)
	@$(IN_ENV) cd $(ROOT) && $(PYTEST) tests

demo: $(BUILD_STAMP)
	@$(IN_ENV) cd $(ROOT) && python tools/demo.py && python tools/measured_table.py

validate: $(BUILD_STAMP)
	@$(IN_ENV) cd $(ROOT) && python tools/validate.py && python tools/measured_table.py

# tools/bench.py regenerates the README's Measured table itself, also after a failed run.
bench: $(BUILD_STAMP) $(STAMPS)/bench-extras
	@$(IN_ENV) cd $(ROOT) && python tools/bench.py

# Each real CWRU record of ../shared/data/real/cwru against its simulated twin (docs/match.md).
match: $(BUILD_STAMP)
	@$(IN_ENV) cd $(ROOT) && python tools/match.py $(MATCH_ARGS) && python tools/measured_table.py
# Trained on simulation only, tested on the real CWRU records (docs/datasets.md); the simulated
# set goes to build/sim2real and is resumed on the next run.
sim2real: $(BUILD_STAMP) $(STAMPS)/bench-extras
	@$(IN_ENV) cd $(ROOT) && python tools/sim2real.py

# A fleet of rigs (docs/fleet.md); Ctrl-C stops every node cleanly. FLEET_ARGS e.g. --duration 60.
FLEET ?= $(ROOT)/bearing_fleet/config/two_rigs.yaml
fleet: $(BUILD_STAMP)
	@$(IN_ENV) cd $(ROOT) && exec rig-run bearing_fleet fleet $(FLEET) $(FLEET_ARGS)

clean:
	rm -rf $(ROOT)/ros_ws/build $(ROOT)/ros_ws/install $(ROOT)/ros_ws/log $(ROOT)/ros_ws/build.log $(BUILD_STAMP)

distclean: clean
	rm -rf $(VENV)
