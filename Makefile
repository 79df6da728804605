# shroudfan_sim: one-command set-up, run and test on a fresh machine (Python 3.11, pip).
VENV   ?= .venv
PYTHON ?= python3
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed
SOURCES = $(shell find shroudfan_sim config -name '*.py' -o -name '*.yaml')
# the interface packages built into the venv (tools/build_interfaces.py: tf2_msgs's TFMessage,
# which the PyPI wheels lack, and shroudfan_sim_interfaces), their sources and the builder
INTERFACES = $(shell find interfaces -type f) tools/build_interfaces.py

.PHONY: setup run demo land test test-fast lint bench tune clean

setup: $(STAMP)

$(STAMP): requirements.txt setup.py setup.cfg package.xml $(SOURCES) $(INTERFACES)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) tools/build_interfaces.py   # cmake + rosidl into the venv's prefix (~30 s)
	$(PY) -m pip install --quiet --no-deps --force-reinstall .
	$(VENV)/bin/shroudfan-sim warm   # compile every kernel the nodes use once (numba cache)
	touch $(STAMP)

# The main job: sim_node + trim_node + the example autopilot flying the default scenario,
# with a status line (the pip-only launcher; `make demo` is the same scenario without ROS).
# --duration is sim time: kernel compilation on a first run does not shorten the scenario.
run: setup
	$(VENV)/bin/shroudfan-sim ros --duration 42

demo: setup
	$(VENV)/bin/shroudfan-sim demo

# A deck landing in sea state 4, wind over the deck 15 m/s from 30 deg to starboard:
# ship_node + sim_node + the reference autopilot over ROS topics; prints the landing report
# and writes it with its plot to land_report/ (`shroudfan-sim land` flies it without ROS).
land: setup
	$(VENV)/bin/shroudfan-sim ros --scenario deck-landing --sea-state 4 --wind-over-deck 15,30 --real-time-factor 0 --out land_report

# The whole suite (ROS nodes, command line, physics), after the lint: what .ci/run calls.
# Two pytest-xdist workers (each its own block of ROS domains: test/rosutil.domain_id; the
# tests of one xdist_group on one worker: the colcon workspace is built once), then
# the tests marked serial alone: they measure wall-clock timing or load the machine on purpose.
test: setup lint
	$(PY) -m pytest -q -n 2 --dist loadgroup -m "not serial" --durations=25 test
	$(PY) -m pytest -q -m serial --durations=10 test

# The physics and model tests alone (no ROS processes, no subprocesses): seconds.
test-fast: setup
	$(PY) -m pytest -q -m "not ros and not slow" test

# pyflakes + pycodestyle (ruff) with ament's 99-column limit (ruff.toml).
lint: setup
	$(VENV)/bin/ruff check .

# Every figure of issue 23 in one table with the load average beside each (bench/bench_all.py:
# the campaign, the batch kernels and the rigid body, sim_node, the JSBSim ratios; ~10 min,
# `make bench BENCH=--quick` ~4 min); JSBSim from requirements-bench.txt (not in setup).
BENCH ?=
bench: setup
	$(PY) -m pip install --quiet -r requirements-bench.txt
	$(PY) bench/bench_all.py $(BENCH)

tune: setup
	$(PY) tools/tune_vehicle.py

clean:
	rm -rf $(VENV) build *.egg-info
