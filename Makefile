# Fresh machine with only Python:  `make demo`  (main job)  and  `make test`  (test suite).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: venv demo test check bench clean

$(STAMP): requirements.txt requirements-bsk.txt setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip==24.3.1
	$(PY) -m pip install --quiet -r requirements.txt
	# Basilisk: an outside authority for tests and the core benchmark (--no-deps: see requirements-bsk.txt)
	$(PY) -m pip install --quiet --no-deps -r requirements-bsk.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation --use-pep517 -e .
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/magsat demo --out demo_out

# import cycles (0), longest function (<= 120 lines), longest module (<= 600 lines); one module is let through
# while it is being split (its figures are still printed)
check:
	$(PYTHON) tools/check_structure.py --allow magsat_ros/diagnosis/pipeline.py

test: $(STAMP) check
	$(PY) -m pytest -q -p no:cacheprovider test

bench: $(STAMP)
	$(VENV)/bin/magsat bench core --json

clean:
	rm -rf $(VENV) build install log demo_out
