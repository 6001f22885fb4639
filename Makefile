# make test: set up .venv (idempotent), install the package editable with its
# test extras, run the whole suite on localhost-only DDS.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export ROS_DOMAIN_ID ?= 71
export AMENT_PREFIX_PATH := $(abspath $(VENV))
PYTEST_ARGS ?=

.PHONY: test venv lint bench clean demo

venv: $(STAMP)

$(STAMP): setup.py setup.cfg package.xml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q $(PYTEST_ARGS) test

# sim_node + policy_node over localhost DDS, bundled Map1 policy, 20 episodes, PNG of the paths.
demo: $(STAMP)
	$(PY) -m curinav_ros.ros.demo --episodes 20 --map map1 --out demo_trajectories.png

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	$(VENV)/bin/curinav bench sim

clean:
	rm -rf build install log *.egg-info
