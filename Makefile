# Fresh machine with only Python:  `make demo`  (main job)  and  `make test`  (test suite).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: venv demo test check lint bench params clean
# the ROS-free packages: ruff and mypy (config in pyproject.toml)
LINT_PKGS := magsat_ros/core magsat_ros/sim magsat_ros/bag magsat_ros/diagnosis magsat_ros/campaign magsat_ros/paper magsat_ros/reconcile

$(STAMP): requirements.txt requirements-bsk.txt setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip==24.3.1
	$(PY) -m pip install --quiet -r requirements.txt
	# Basilisk: an outside authority for tests and the core benchmark (--no-deps: see requirements-bsk.txt)
	$(PY) -m pip install --quiet --no-deps -r requirements-bsk.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation --use-pep517 -e .
	# compile the numba kernels into their on-disk caches now, not at a node's first start
	$(PY) -m magsat_ros.sim.warm
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/magsat demo --out demo_out

# import cycles (0), longest function (<= 120 lines), longest module (<= 600 lines), no exceptions
check:
	$(PYTHON) tools/check_structure.py

lint: $(STAMP)
	$(PY) -m ruff check $(LINT_PKGS)
	$(PY) -m mypy

# -rs: every skip with its reason; test/conftest.py fails the run if the Basilisk tests skip with bsk installed
test: $(STAMP) check lint
	$(PY) -m pytest -q -rs -p no:cacheprovider --durations=25 test

# regenerate config/magsat.yaml, config/tools.yaml and docs/PARAMETERS.md from config/schema.yaml
params: $(STAMP)
	$(VENV)/bin/magsat params --write

bench: $(STAMP)
	$(VENV)/bin/magsat bench core --json

clean:
	rm -rf $(VENV) build install log demo_out
