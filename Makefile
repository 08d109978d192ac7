# One entry point for a fresh machine: `make test` builds .venv, installs hitab
# with its test tools (and Debian's Chromium for the browser tests when run as
# root), then runs lint, types and the whole test suite.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: test install browser lint types demo serve

$(BIN)/hitab: pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(BIN)/hitab

install: $(BIN)/hitab

# Debian packages the tests use: Chromium for the browser tests, Weka for the
# live comparison of C45 with J48 (both skipped, with a reason, when absent).
browser:
	@missing=""; \
	[ -x /usr/bin/chromium ] || missing="$$missing chromium"; \
	[ -f /usr/share/java/weka.jar ] || missing="$$missing weka"; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	  else echo "some tests need Debian's$$missing: sudo apt-get install$$missing"; fi; \
	fi

lint: install
	$(BIN)/ruff check src tests benchmarks

types: install
	$(BIN)/mypy

test: install browser lint types
	$(BIN)/pytest -q

demo: install
	$(BIN)/hitab demo servo

serve: install
	$(BIN)/hitab serve
