# Two entry points: `make demo` (set up, then run the demo on the bundled human)
# and `make test` (set up, then run the test suite on both of Blender's Python lines).
PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python

# The second line: Blender 5.1 and later run Python 3.13 (bpy 5.2.3 headless).
PYTHON313 ?= $(shell sh tools/find_python.sh 3.13)
VENV313 ?= .venv313
PY313 := $(VENV313)/bin/python

.PHONY: setup setup313 demo test dist blender-releases clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	sh tools/pip_install.sh $(PY) --quiet --upgrade pip
	sh tools/pip_install.sh $(PY) --quiet -e ".[dev]"
	touch $@

# Without a Python 3.13 the Blender 5.1+ line is left out, and the test that
# runs it says so (it fails under CI=true).
setup313: $(VENV313)/.installed

$(VENV313)/.installed: pyproject.toml
	@if [ -z "$(PYTHON313)" ]; then \
	  echo "warning: no Python 3.13 found: the Blender 5.1+ line (bpy 5.2.3) is not set up and its test will say so."; \
	  echo "  Get one with 'pyenv install 3.13', 'uv python install 3.13' or the system's python3.13 package,"; \
	  echo "  or pass PYTHON313=/path/to/python3.13."; \
	else \
	  set -e; \
	  $(PYTHON313) -m venv $(VENV313); \
	  sh tools/pip_install.sh $(PY313) --quiet --upgrade pip; \
	  sh tools/pip_install.sh $(PY313) --quiet -e ".[dev]"; \
	  touch $@; \
	fi

demo: setup
	$(PY) -m bench.demo --out out/demo

# The release report first (it never fails), so that pytest's summary closes the output.
test: setup setup313
	-$(PY) tools/blender_releases.py
	IB_PYTHON313="$(abspath $(PY313))" $(PY) -m pytest -q

# Installable extension zips, one per Blender Python line and platform, in
# dist/ (wheels cached in ~/.cache/ib-addon-wheels or $IB_WHEEL_CACHE).
dist: setup
	$(PY) tools/build_extension.py --output-dir dist

# The bpy releases on the package index beside the ones the tests run; reports only.
blender-releases: setup
	-$(PY) tools/blender_releases.py

clean:
	rm -rf build dist out .pytest_cache
