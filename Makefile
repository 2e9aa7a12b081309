# CoKitting: `make demo` runs the main job, `make test` the whole suite (CI), `make quick` the
# fast part of it while developing.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: demo test quick lint bench clean system-packages

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@ $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/cokit demo

lint: $(VENV)/.installed-test
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/mypy src
	$(BIN)/lint-imports

# Debian packages the tests need, installed with one apt-get when run as root (as CI is):
# chromium for the browser tests (never a browser downloaded by Playwright), postgresql for
# the run store's PostgreSQL test (it starts its own throw-away server; under CI a missing
# server fails that test). Elsewhere the tests that need them are skipped, saying why.
system-packages:
	@missing=""; \
	[ -x /usr/bin/chromium ] || missing="$$missing chromium"; \
	command -v initdb >/dev/null || ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 \
		|| missing="$$missing postgresql"; \
	if [ -z "$$missing" ]; then :; \
	elif [ "$$(id -u)" = 0 ]; then \
		echo "installing Debian's$$missing for the tests"; \
		DEBIAN_FRONTEND=noninteractive apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	else \
		echo "missing$$missing and this is not root: the tests that need them will be" \
			"skipped (install with: sudo apt-get install$$missing)"; \
	fi

test: $(VENV)/.installed-test lint system-packages
	$(BIN)/python -m pytest

# The tests not marked slow, each property on a few examples, stopping at the first failure,
# on $(QUICK_WORKERS) processes (pytest-xdist): no lint, no browser, no subprocesses beyond a
# few. Not a substitute for `make test`. Bytecode is cached even where the environment says
# not to (PYTHONDONTWRITEBYTECODE): else every process compiles src and tests again.
QUICK_WORKERS ?= 2
quick: $(VENV)/.installed-test
	PYTHONDONTWRITEBYTECODE= HYPOTHESIS_PROFILE=quick $(BIN)/python -m pytest -m "not slow" -x \
		-n $(QUICK_WORKERS) --dist worksteal

bench: $(VENV)/.installed-test system-packages
	$(BIN)/python benchmarks/scheduler.py
	$(BIN)/python benchmarks/cell.py
	$(BIN)/python benchmarks/reba.py
	$(BIN)/python benchmarks/studies.py
	$(BIN)/python benchmarks/cluster.py
	$(BIN)/python benchmarks/cli.py

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
