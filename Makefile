# rrp3: the two commands for a fresh machine are `make demo` and `make test`.
# Both run the (idempotent) setup first.
VENV ?= .venv
PY := $(VENV)/bin/python
# Tests and demos stay on this machine unless the user says otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: setup demo test bench model colcon colcon-test clean help

help:
	@echo "make demo   set up, then run the main job (see README)"
	@echo "make test   set up, then run the whole test suite"
	@echo "make bench  set up (with benchmark peers), then run the benchmarks"
	@echo "make model  set up, then print the model's numbers beside the report's"
	@echo "make setup  only the setup (.venv, rrp3_msgs, the rrp3 packages)"
	@echo "make colcon set up, then colcon build into build/ install/ log/ (see README)"
	@echo "make colcon-test  colcon test of the colcon build (after make colcon)"

setup:
	@bash tools/setup.sh

demo: setup
	$(VENV)/bin/rrp3-model-report
	$(VENV)/bin/rrp3-demo

model: setup
	$(VENV)/bin/rrp3-model-report

# The suite in three parts, each run whatever the others gave; either failing
# fails. 1. The single-process tests on every core (pytest-xdist). 2. The
# multi-process tests of src/rrp3_sim/test/integration, two at a time (each in
# a ROS domain of its own; lockstep runs do not depend on timing). 3. The ones
# marked `alone` (realtime timing: control beside busy loops, the watchdog,
# the recorder keeping up; twenty SIGINTs to batches of four realtime nodes; a
# probe following two 1 kHz streams), one at a time with nothing else running.
# TEST_JOBS=1 runs parts 1 and 2 one test at a time.
TEST_JOBS ?= 2
INTEGRATION := src/rrp3_sim/test/integration
test: setup
	@$(PY) -m pytest -n $(TEST_JOBS) --dist load --ignore=$(INTEGRATION); unit=$$?; \
	$(PY) -m pytest -n $(TEST_JOBS) --dist loadgroup -m 'not alone' $(INTEGRATION); multi=$$?; \
	$(PY) -m pytest -m alone $(INTEGRATION); alone=$$?; \
	word() { [ "$$1" = 0 ] && echo passed || echo FAILED; }; \
	echo "[test] single-process: $$(word $$unit); multi-process: $$(word $$multi); alone: $$(word $$alone)"; \
	[ $$unit = 0 ] && [ $$multi = 0 ] && [ $$alone = 0 ]

colcon:
	@bash tools/colcon.sh build

colcon-test:
	@bash tools/colcon.sh test

bench: 
	@bash tools/setup.sh --bench
	$(PY) bench/run_all.py

clean:
	rm -rf build install log $(VENV)
