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

browser:
	@if [ ! -x /usr/bin/chromium ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else echo "browser tests need Debian's chromium: sudo apt-get install chromium"; fi; \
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
