# Every target that needs Python bootstraps .venv itself: a stamp keyed on pyproject.toml means the
# install runs once and again only when the dependencies change.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= results/latest

.PHONY: run touch test test-fast lint diagrams dot-available chromium-available bench golden plans video clean

# The install needs Python (>= 3.10, with venv) and pip only: the package is pure Python on Drake's wheel.
$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 10) else "Python >= 3.10 is needed (set PYTHON=...)")'
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

run: $(STAMP)
	$(VENV)/bin/adonis-drake reproduce --out $(OUT) --force

# The paper's controllers with and without touches (results/touch/): Figure 3's touch columns and the
# test of the paper's explanation of 7-8 in claims.md.
touch: $(STAMP)
	$(VENV)/bin/adonis-drake reproduce --touch --out results/touch --force

# The test files run on every core (pytest-xdist), each file in one process: its fixtures are shared.
test: $(STAMP) chromium-available
	DRAKE_DEPRECATION_RUNTIME_SEVERITY=error $(PY) -m pytest -q -n auto --dist loadfile

# The tests that need no whole dance (no `slow` marker): a quick loop while editing.
test-fast: $(STAMP)
	DRAKE_DEPRECATION_RUNTIME_SEVERITY=error $(PY) -m pytest -q -n auto --dist loadfile -m "not slow"

lint: $(STAMP)
	$(VENV)/bin/ruff check adonis_drake tests experiments models

# A Debian package the project needs: installed when missing and we are root, otherwise named.
# $(call ensure-package,command,package,what it is for)
ensure-package = command -v $(1) >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing $(2) ($(3))"; \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -q $(2) >/dev/null || \
	    { apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q $(2) >/dev/null; }; \
	  else \
	    echo "missing '$(1)' ($(3)): install Debian's $(2) package, e.g. sudo apt-get install $(2)"; exit 1; \
	  fi; }

# Graphviz's dot renders the diagrams' DOT text to SVG.
dot-available:
	@$(call ensure-package,dot,graphviz,make diagrams renders SVG with it)

# Headless Chromium opens the playback HTML in a test.
chromium-available:
	@$(call ensure-package,chromium,chromium,make test opens the playback in it)

diagrams: $(STAMP) dot-available
	$(VENV)/bin/adonis-drake diagram --out diagrams

bench: $(STAMP)
	$(VENV)/bin/adonis-drake bench

# The plans of every committed scenario and dance, shipped in data/plans/ (commit them after this).
plans: $(STAMP)
	$(VENV)/bin/adonis-drake plans

# The joint torque and the force field dancing the Macarena side by side (after make run), 30 fps.
video: $(STAMP)
	$(VENV)/bin/adonis-drake video $(OUT)/joint_torque $(OUT)/force_field --out $(OUT)/macarena_side_by_side.mp4

golden: $(STAMP)
	$(PY) -m adonis_drake.app.golden

clean:
	rm -rf $(VENV) results runs .pytest_cache .ruff_cache .hypothesis build *.egg-info
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
