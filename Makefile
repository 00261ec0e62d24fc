# The two commands of the README: `make demo` and `make test`. Both set up .venv first.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint test-slow bench validate validate-quick docs clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	# torch first, pinned: 2.13.0 is the CPU wheel on this machine's disk; an unpinned torch
	# would resolve to a newer CUDA build (GBs)
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[test,docs]' --config-settings editable_mode=compat
	touch $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/beamtracer render cornell_box -o out/cornell_box.exr
	@echo "open out/cornell_box.exr (linear) or out/cornell_box.png (preview)"

# two test processes (pytest-xdist), each test file whole in one of them (its tests share their
# compiled programs, as in one process): most of the suite is XLA compiling, one core per compile;
# they share the run's on-disk program cache (tests/conftest.py). TEST_PROCESSES=0: one process
TEST_PROCESSES ?= 2

test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(TEST_PROCESSES) --dist loadfile

# ruff (lint and format) over the tree, mypy over the public API's modules (pyproject.toml)
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_flat.py
	$(BIN)/python benchmarks/bench_kerr.py --size 128
	$(BIN)/python benchmarks/bench_gargantua.py
	$(BIN)/python benchmarks/bench_wormhole.py
	$(BIN)/python benchmarks/bench_backends.py
	$(BIN)/python benchmarks/bench_startup.py

validate: $(STAMP)
	$(BIN)/beamtracer validate --out out/validation

validate-quick: $(STAMP)
	$(BIN)/beamtracer validate --quick --out out/validation

docs: $(STAMP)
	$(BIN)/mkdocs build --strict

clean:
	rm -rf out .pytest_cache
