# Column inspection toolkit. `make help` lists the targets.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
export MUJOCO_GL ?= egl
# one BLAS thread: IPOPT's MUMPS factorises small fronts, and a second OpenBLAS thread
# only spun (the library build used 1 min 50 s of system time for no gain in wall time)
export OPENBLAS_NUM_THREADS ?= 1

.PHONY: help setup mission test test-fast library view bench lint format

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-10s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)  ## create .venv and install the project into it

MISSION_ARGS ?=

mission: $(STAMP)  ## play the default simulated mission: make mission [MISSION_ARGS="--seed 3"]
	$(PY) -m player mission $(MISSION_ARGS)

test: $(STAMP)  ## run the whole test suite, slow physics cases included
	$(PY) -m pytest --durations=30  # the 30 slowest, so a CI log shows where its time goes

test-fast: $(STAMP)  ## run the tests without the slow end-to-end cases
	$(PY) -m pytest -m 'not slow'

COLUMN ?= models/columns/default.toml

library: $(STAMP)  ## regenerate the library and verify it in MuJoCo: make library [COLUMN=FILE]
	$(PY) -m trajopt build --column $(COLUMN)
	$(PY) -m player verify --column $(COLUMN)

view: $(STAMP)  ## animate a library entry in Meshcat: make view NAME=pre_down [CHAIN=1]
	$(PY) -m trajopt view $(NAME) $(if $(CHAIN),--chain)

bench: $(STAMP)  ## run the benchmarks: prints a table, writes bench/results.json
	$(PY) -m bench

lint: $(STAMP)  ## ruff check, ruff format check, mypy on the runtime packages
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy models library player

format: $(STAMP)  ## apply ruff's formatting and safe fixes
	$(PY) -m ruff format .
	$(PY) -m ruff check --fix .
