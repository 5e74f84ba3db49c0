# poregrain — the two commands a newcomer types: `make demo` and `make test`.
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test slow long bench lint format clean clean-cache venv docs

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

$(VENV)/.installed-docs: $(STAMP)
	$(BIN)/pip install -q -e '.[test,docs]'
	touch $@

docs: $(VENV)/.installed-docs  # the docs and the API reference (from the docstrings) into site/
	$(BIN)/mkdocs build --strict

demo: $(STAMP)
	$(BIN)/poregrain run --out runs/demo --overwrite

test: $(STAMP)
	$(BIN)/python -m pytest --durations=20

slow: $(STAMP)  # the long physics tests (minutes; CI runs them), not the paper-length runs
	$(BIN)/python -m pytest --slow -m "slow and not long" --durations=20

long: $(STAMP)  # the paper-length runs (U14 for 0.5 s: about 15 min on 2 cores)
	$(BIN)/python -m pytest --slow -m long --durations=20

bench: $(STAMP)
	$(BIN)/poregrain bench

lint: $(STAMP)
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests

format: $(STAMP)
	$(BIN)/ruff format src tests
	$(BIN)/ruff check --fix src tests

clean-cache:  # compiled kernels (they are keyed by the source: poregrain/kernel_cache.py)
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
	rm -rf .cache/numba $${XDG_CACHE_HOME:-$$HOME/.cache}/poregrain/numba

clean: clean-cache
	rm -rf $(VENV) runs build *.egg-info site
