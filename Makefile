# Set-up and entry points. Each target creates .venv when it is missing and installs the
# package (editable, with the dev extra) before it runs.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
REPORT_DIR ?= report

.PHONY: test report bench lint install clean browser

install: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

test: $(STAMP) browser
	$(PY) -m pytest -q

# The browser tests need headless Chromium (Debian package `chromium`). Install it where it is
# missing and we may (root with apt-get); otherwise those tests say how to enable them.
browser:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || \
	  { if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	      echo "installing chromium for the browser tests"; \
	      (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) || \
	      echo "could not install chromium: the browser tests will be skipped (apt-get install chromium)"; \
	    else echo "chromium not found: the browser tests will be skipped (apt-get install chromium)"; fi; }

report: $(STAMP)
	$(VENV)/bin/stewart-pin report --out $(REPORT_DIR)

bench: $(STAMP)
	@for f in benchmarks/bench_*.py; do echo "== $$f"; $(PY) $$f || exit 1; done

lint: $(STAMP)
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) $(REPORT_DIR) build *.egg-info
