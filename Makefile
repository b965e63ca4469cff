# Every target that needs Python bootstraps .venv itself: a stamp keyed on pyproject.toml means the
# install runs once and again only when the dependencies change.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= results/latest

.PHONY: run test lint diagrams dot-available chromium-available bench golden clean

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 10) else "Python >= 3.10 is needed (set PYTHON=...)")'
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

run: $(STAMP)
	$(VENV)/bin/adonis-drake reproduce --out $(OUT) --force

test: $(STAMP) chromium-available
	DRAKE_DEPRECATION_RUNTIME_SEVERITY=error $(PY) -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check adonis_drake tests experiments models

# Graphviz's dot renders the DOT text to SVG: installed here when missing and we are root.
dot-available:
	@command -v dot >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing graphviz (for dot)"; \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -q graphviz >/dev/null || \
	    { apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q graphviz >/dev/null; }; \
	  else \
	    echo "make diagrams needs Graphviz's 'dot': install the graphviz package (e.g. sudo apt-get install graphviz)"; exit 1; \
	  fi; }

# Headless Chromium opens the playback HTML in a test: installed here when missing and we are root.
chromium-available:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing chromium (for the playback test)"; \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >/dev/null || \
	    { apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >/dev/null; }; \
	  else \
	    echo "make test needs headless Chromium for the playback test: install Debian's chromium package"; exit 1; \
	  fi; }

diagrams: $(STAMP) dot-available
	$(VENV)/bin/adonis-drake diagram --out diagrams

bench: $(STAMP)
	$(VENV)/bin/adonis-drake bench

golden: $(STAMP)
	$(PY) -m adonis_drake.golden

clean:
	rm -rf $(VENV) results runs .pytest_cache .ruff_cache .hypothesis build *.egg-info
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
