# Build and test the book. Needs only Python 3.11 on the machine; everything else is
# installed into .venv from requirements.txt (pinned) and pyproject.toml (the agv package).
#
#   make test                 unit tests and every notebook under nbval, one session on
#                             every core (test-unit, test-notebooks: either part alone)
#   make book                 execute every notebook, build the HTML into _build/html
#   make chapter NB=notebooks/02-validation.ipynb
#                             execute one chapter; full outputs land in _build/executed/
#   make outputs [NB=...]     re-execute notebooks and store them stripped (what git keeps)
#   make lint                 ruff, and stored notebooks are stripped and PNG-only
#   make readme-figure        redraw docs/figures/trajectory.png, the README's figure
#   make lab [LAB_FLAGS=...]  open the chapters in JupyterLab, from the same environment
#                             (installs requirements-lab.txt on first use)
#   make studies              compute every precomputed study (studies/*.py) into studies/data
#   make study NAME=...       compute one; WORKERS=2 splits its runs over two processes
#   make clean                remove _build and caches (keeps .venv); distclean also .venv

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
LAB_STAMP := $(VENV)/.installed-lab
BUILD := _build
NOTEBOOKS := $(sort $(wildcard notebooks/*.ipynb))
NB ?=
PY_DIRS := $(wildcard agv tests benchmarks tools notebooks studies conftest.py)

# The venv's tools first (jupyter, the kernel's python); quiet, deterministic kernels.
export PATH := $(abspath $(BIN)):$(PATH)
export PYDEVD_DISABLE_FILE_VALIDATION := 1
# Progress bars belong to interactive sessions, not to the built pages or the test logs.
export TQDM_DISABLE := 1
# One BLAS thread per process: the builds use the cores with processes (pytest-xdist
# workers, the pages' pool, the Monte Carlo workers), and on a busy machine OpenBLAS's
# threads make the small factorisations the filters call in loops many times slower.
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1

NBVAL_FLAGS := --nbval-lax --nbval-current-env --nbval-cell-timeout=600 \
	--nbval-sanitize-with tools/nbval_sanitize.cfg -p no:cacheprovider
# pytest-xdist on every core, a file (a notebook, a test module) at a time, the longest
# first (conftest.py).
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
XDIST_FLAGS := -n $(JOBS) --dist loadfile --no-loadscope-reorder
WORKERS ?= 1
NAME ?=

.PHONY: help venv test test-unit test-notebooks book check-offline chapter outputs \
	lint format readme-figure lab studies study clean distclean

help:
	@sed -n '1,/^$$/p' Makefile | sed -n 's/^# \{0,1\}//p'

venv: $(STAMP)

# Re-installed whenever the pins or the package metadata change. pip byte-compiles what it
# installs one file after another; --no-compile and compileall on every core instead give
# the same .pyc files (imports would compile the modules in every new process if
# PYTHONDONTWRITEBYTECODE is set and they were missing).
$(STAMP): requirements.txt pyproject.toml
	@test -x $(BIN)/python || { echo "creating $(VENV) with $(PYTHON)"; $(PYTHON) -m venv $(VENV); }
	$(BIN)/python -m pip install --quiet --no-compile -r requirements.txt
	$(BIN)/python -m pip install --quiet --no-compile --no-deps -e .
	$(BIN)/python -m compileall -q -j 0 $$($(BIN)/python -c 'import sysconfig; print(sysconfig.get_path("purelib"))')
	@touch $@

# The unit tests and the notebooks in one session, so that neither core waits for the
# other part. nbval runs each notebook in a fresh kernel and compares the outputs of the
# cells marked "# NBVAL_CHECK_OUTPUT". AGV_QUICK=1 lets a notebook shorten long loops.
test: $(STAMP)
	AGV_QUICK=1 $(BIN)/python -m pytest $(XDIST_FLAGS) $(NBVAL_FLAGS) tests notebooks/

test-unit: $(STAMP)
	$(BIN)/python -m pytest $(XDIST_FLAGS) tests

test-notebooks: $(STAMP)
	AGV_QUICK=1 $(BIN)/python -m pytest $(XDIST_FLAGS) $(NBVAL_FLAGS) notebooks/

book: $(STAMP)
	$(BIN)/python tools/build_book.py
	$(BIN)/python tools/check_offline.py $(BUILD)/html
	@echo "open $(BUILD)/html/index.html"

check-offline: $(STAMP)
	$(BIN)/python tools/check_offline.py $(BUILD)/html

chapter: $(STAMP)
	@test -n "$(NB)" || { echo "usage: make chapter NB=notebooks/02-validation.ipynb"; exit 2; }
	$(BIN)/python tools/refresh_outputs.py --full-to $(BUILD)/executed $(NB)

outputs: $(STAMP)
	$(BIN)/python tools/refresh_outputs.py $(or $(NB),$(NOTEBOOKS))

lint: $(STAMP)
	$(BIN)/ruff check $(PY_DIRS)
	$(BIN)/ruff format --check $(PY_DIRS)
	$(if $(NOTEBOOKS),$(BIN)/python tools/refresh_outputs.py --check $(NOTEBOOKS))

format: $(STAMP)
	$(BIN)/ruff format $(PY_DIRS)
	$(BIN)/ruff check --fix $(PY_DIRS)

readme-figure: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python tools/readme_figure.py

# Interactive: the chapters in JupyterLab on the pinned environment, with progress bars
# (the builds turn them off). LAB_FLAGS go to jupyter-lab, e.g. LAB_FLAGS=--no-browser.
LAB_FLAGS ?=
$(LAB_STAMP): requirements-lab.txt $(STAMP)
	$(BIN)/python -m pip install --quiet -r requirements-lab.txt -c requirements.txt
	@touch $@

lab: $(LAB_STAMP)
	unset TQDM_DISABLE; $(BIN)/jupyter-lab --ServerApp.root_dir=. \
		--LabApp.default_url=/lab/tree/notebooks $(LAB_FLAGS)

# Precomputed studies (see agv/studies.py): each studies/NAME.py writes studies/data/NAME.npz
# and NAME.json, which git keeps; tests/test_studies.py recomputes a few runs of each.
studies: $(STAMP)
	$(BIN)/python -m agv.studies --workers $(WORKERS)

study: $(STAMP)
	@test -n "$(NAME)" || { echo "usage: make study NAME=studyname [WORKERS=2]"; exit 2; }
	$(BIN)/python -m agv.studies --workers $(WORKERS) $(NAME)

clean:
	rm -rf $(BUILD) .pytest_cache .ruff_cache .jupyter_cache
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV) *.egg-info
