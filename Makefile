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

# the serial kernels compile first (tests/warm_kernels.py); the tests then run on every core
# (pytest-xdist). `make slow` adds the multi-threaded drivers' tests, their kernels compiled
# beside the serial ones on a second core, and run them last and alone.
PYTEST := POREGRAIN_TEST_WARMUP=0 $(BIN)/python -m pytest

test: $(STAMP)
	POREGRAIN_TEST_WARMUP=0 $(BIN)/python tests/warm_kernels.py serial
	$(PYTEST) -n auto --dist loadfile --durations=20

slow: $(STAMP)  # the long physics tests and the multi-threaded drivers (minutes; CI runs them)
	POREGRAIN_TEST_WARMUP=0 $(BIN)/python tests/warm_kernels.py all
	$(PYTEST) --slow -n auto --dist loadfile -m "slow and not long and not threads" --durations=20
	$(PYTEST) --slow -m "threads and not long" --durations=10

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
