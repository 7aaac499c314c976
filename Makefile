# Two commands for a newcomer: `make run` (sim_node on the default scenario, Ctrl-C to stop)
# and `make test` (every test).
# Both create the virtual environment .venv on first use: ROS 2 Kilted wheels from PyPI
# (requirements-ros.txt), pinned tools (requirements-dev.txt) and this package, editable.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# ament_index lookups (rclpy's share/ data) need the venv as a prefix; nothing sets it for us.
export AMENT_PREFIX_PATH := $(abspath $(VENV))$(if $(AMENT_PREFIX_PATH),:$(AMENT_PREFIX_PATH))

.PHONY: venv run simulate test test-quick bench study clean
ROS_ARGS ?=

venv: $(STAMP)

$(STAMP): requirements-ros.txt requirements-dev.txt setup.py
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check \
		-r requirements-ros.txt -r requirements-dev.txt
	# PEP 660 editable install: console scripts in .venv/bin (setup.cfg's [develop]
	# script_dir, which colcon needs, would otherwise send them to .venv/lib/refuel_ros).
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps \
		--no-build-isolation --use-pep517 -e .
	touch $@

run: $(STAMP)
	$(BIN)/sim_node --ros-args --params-file config/sim_node.yaml $(ROS_ARGS)

simulate: $(STAMP)
	$(BIN)/refuel simulate oe_astro_nextsat --out runs/oe_$$(date +%Y%m%d_%H%M%S)

# every test, on every core (pytest-xdist); worksteal evens out the long DDS and process tests
test: $(STAMP)
	$(BIN)/python -m pytest -n auto --dist worksteal

# the tests that need neither DDS nor a subprocess (conftest.py fails one that starts a process)
test-quick: $(STAMP)
	REFUEL_TEST_QUICK=1 $(BIN)/python -m pytest -n auto -m "not ros and not process"

# docs/study.md and docs/study/*.png from scratch (the thesis's chapter 3 with refuel sweep)
study: $(STAMP)
	$(BIN)/python -m refuel_ros.study.report --out docs

bench: $(STAMP)
	$(BIN)/python bench/bench_dynamics.py
	$(BIN)/python bench/bench_environment.py
	$(BIN)/python bench/bench_effectors.py
	$(BIN)/python bench/bench_node.py
	$(BIN)/python bench/bench_study.py

clean:
	rm -rf $(VENV) build install log runs .pytest_cache
