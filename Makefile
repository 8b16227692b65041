# Fresh machine with only Python:  `make demo`  (main job)  and  `make test`  (test suite).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: venv demo test bench clean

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

test: $(STAMP)
	$(PY) -m pytest -q -p no:cacheprovider test

bench: $(STAMP)
	$(VENV)/bin/magsat bench core --json

clean:
	rm -rf $(VENV) build install log demo_out
