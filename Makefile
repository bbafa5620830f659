# make demo: create .venv if missing, then run a recorded push over ROS 2 in simulation and
# render its snapshots.
# make test: create .venv if missing, then run the test suite (and ruff).
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
PACKAGES := tamp_planner tamp_sim_bridge tamp_ur5_driver tamp_bringup
export AMENT_PREFIX_PATH := $(abspath $(VENV))
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export MUJOCO_GL ?= egl

.PHONY: demo test test-slow load lint env clean

env: $(STAMP)

$(STAMP): ros_ws/requirements.txt $(foreach p,$(PACKAGES),$(p)/setup.py)
	@$(PYTHON) -m venv --help >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq python3-venv; }
	@# EGL for MuJoCo's offscreen renderer (tamp episode --render)
	@ldconfig -p | grep -q 'libEGL.so.1 ' && ldconfig -p | grep -q libEGL_mesa || \
	  { apt-get update -qq && apt-get install -y -qq libegl1 libegl-mesa0 libgl1 libgbm1; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r ros_ws/requirements.txt
	$(PY) -m pip install -q $(foreach p,$(PACKAGES),-e ./$(p))
	touch $@
	@# written back now, not mid-run: this VM keeps dirty pages up to 600 s, and writing
	@# back the environment's 1.1 GB stalls the machine and a recorder's fsync
	@# (results/load/startup_hole/writeback.sh)
	sync

# the run: runs/<stamp>.mcap, its scene runs/<stamp>.scene.yaml, snapshots runs/<stamp>-snapshots/
demo: $(STAMP)
	@run=runs/$$(date +%Y%m%d-%H%M%S); \
	$(PY) bringup_scripts/bringup.py --robot sim --scenario push-high --seed 1 --planner tampc \
	  --record $$run.mcap; status=$$?; \
	if [ -f $$run.mcap ]; then \
	  $(PY) bringup_scripts/snapshots.py $$run.mcap --out $$run-snapshots || \
	    { [ $$status -ne 0 ] || status=1; }; \
	fi; \
	exit $$status

# the live view's test client: Foxglove's own protocol library and CDR reader (npm)
LIVE_CLIENT := tests/ros/live_client
LIVE_STAMP := $(LIVE_CLIENT)/node_modules/.installed

$(LIVE_STAMP): $(LIVE_CLIENT)/package.json $(LIVE_CLIENT)/package-lock.json
	@command -v npm >/dev/null || { apt-get update -qq && apt-get install -y -qq nodejs npm; }
	cd $(LIVE_CLIENT) && npm ci --no-audit --no-fund --loglevel=error
	touch $@
	sync

lint: $(STAMP)
	$(VENV)/bin/ruff check .

test: $(STAMP) $(LIVE_STAMP) lint
	$(VENV)/bin/pytest -m "not slow"

test-slow: $(STAMP) $(LIVE_STAMP)
	$(VENV)/bin/pytest -m slow

# the ROS and driver tests 5 times beside a CPU hog on every core: results/load/summary.md
load: $(STAMP)
	@command -v stress-ng >/dev/null || { apt-get update -qq && apt-get install -y -qq stress-ng; }
	$(PY) tests/ros/under_load.py

clean:
	rm -rf $(VENV) .pytest_cache $(LIVE_CLIENT)/node_modules
