# Two entry points: `make demo` (set up, then run the demo on the bundled human)
# and `make test` (set up, then run the test suite).
PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python

.PHONY: setup demo test dist clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[dev]"
	touch $@

demo: setup
	$(PY) -m bench.demo --out out/demo

test: setup
	$(PY) -m pytest -q

# Installable extension zips, one per platform, in dist/ (wheels cached in
# ~/.cache/ib-addon-wheels or $IB_WHEEL_CACHE).
dist: setup
	$(PY) tools/build_extension.py --output-dir dist

clean:
	rm -rf build dist out .pytest_cache
