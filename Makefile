# The two quick-start commands are `make demo` and `make test`; both build .venv first.
VENV   ?= .venv
PYTHON ?= python3
STAMP  := $(VENV)/.colorshift-installed
PYTEST := $(VENV)/bin/python -m pytest

.PHONY: setup demo test test-slow test-all bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/bootstrap.sh
	./scripts/bootstrap.sh $(VENV) $(PYTHON)
	touch $@

## make demo: render the thesis case 8.3 m / 2.0 m, run every estimator, write out/demo/report.html
demo: $(STAMP)
	$(VENV)/bin/colorshift demo --out out/demo

## make test: the fast suite (everything not marked slow)
test: $(STAMP)
	$(PYTEST) -m "not slow"

## make test-slow: the slow tests only (CI runs both)
test-slow: $(STAMP)
	$(PYTEST) -m slow

## make test-all: the whole suite in one run
test-all: $(STAMP)
	$(PYTEST)

## make bench: the speed and accuracy benchmarks (minutes)
bench: $(STAMP)
	$(VENV)/bin/colorshift bench --out out/bench

clean:
	rm -rf out .pytest_cache
