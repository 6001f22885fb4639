# make test: set up .venv (idempotent), install the package editable with its
# test extras, run the whole suite on localhost-only DDS, in DDS domains of its own:
# CURINAV_TEST_DOMAIN=N uses domains N and N+1 (0..101); unset or empty, each run
# picks a free pair (test/conftest.py), so two suites on one host never share one.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export CURINAV_TEST_DOMAIN ?=
export AMENT_PREFIX_PATH := $(abspath $(VENV))
PYTEST_ARGS ?=

.PHONY: test venv lint bench clean demo heldout-check

venv: $(STAMP)

$(STAMP): setup.py setup.cfg package.xml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q --durations=25 $(PYTEST_ARGS) test

# sim_node + policy_node over localhost DDS, bundled Map1 policy, 20 episodes, PNG of the paths.
demo: $(STAMP)
	$(PY) -m curinav_ros.demo --episodes 20 --map map1 --out demo_trajectories.png

# the full held-out check (the tests regenerate one map per family): all 30 maps, bit for bit
heldout-check: $(STAMP)
	$(VENV)/bin/curinav map heldout --check

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	$(VENV)/bin/curinav bench sim

clean:
	rm -rf build install log *.egg-info
