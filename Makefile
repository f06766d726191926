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

test: setup
	$(PY) -m pytest

colcon:
	@bash tools/colcon.sh build

colcon-test:
	@bash tools/colcon.sh test

bench: 
	@bash tools/setup.sh --bench
	$(PY) bench/run_all.py

clean:
	rm -rf build install log $(VENV)
