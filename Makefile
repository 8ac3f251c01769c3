# hyauto — developer entry points.
#
#   make demo        set everything up, then check, render, simulate, verify and sweep the bundled models
#   make test        set everything up, then run the test suite (CI runs this)
#   make test-slow   the long-running tests (pytest -m slow)
#   make bench       the performance measurements in tests/benchmarks/
#   make clean       remove build outputs and caches (keeps .venv)
#   make distclean   clean, and remove .venv too
#
# Setup is idempotent: the venv is created once, `pip install -e '.[test]'`
# re-runs only when pyproject.toml changes (stamp: .venv/.installed), and the
# Graphviz check is a single `command -v dot` once dot is installed.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV   := .venv
VPY    := $(VENV)/bin/python
HYAUTO := $(VENV)/bin/hyauto
STAMP  := $(VENV)/.installed
EXTRAS ?= test,dask

MODELS   ?= models/*.ha
DEMO_OUT ?= build/demo

# Non-interactive everywhere: CI runs us with no stdin.
export DEBIAN_FRONTEND := noninteractive
export PIP_DISABLE_PIP_VERSION_CHECK := 1
export PIP_NO_INPUT := 1

# Evaluated when a recipe runs (after `setup` had a chance to install dot).
RENDER_EXT = $(if $(shell command -v dot 2>/dev/null),svg,dot)

.PHONY: help setup venv graphviz demo test test-slow bench clean distclean

help:
	@echo "make demo       set up .venv and run hyauto on the bundled models (outputs in $(DEMO_OUT)/)"
	@echo "make test       set up .venv and run the test suite"
	@echo "make test-slow  run the slow tests (-m slow)"
	@echo "make bench      run the benchmarks in tests/benchmarks/ (-m benchmark)"
	@echo "make clean      remove build outputs and caches; 'make distclean' also removes .venv"

## ---- setup ---------------------------------------------------------------

setup: venv graphviz

venv: $(STAMP)

# Create the virtual environment once.  Debian ships venv/ensurepip in a
# separate package (python3-venv); install it when the first attempt fails and
# try again (re-running venv on the half-made directory completes it).
$(VPY):
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null || { \
	  echo "error: hyauto needs Python >= 3.11, but '$(PYTHON)' is: $$($(PYTHON) -V 2>/dev/null || echo 'not found')." >&2; \
	  echo "       Install a newer Python and run e.g. 'make PYTHON=python3.12 $(MAKECMDGOALS)'." >&2; \
	  exit 1; }
	@echo "==> creating virtual environment $(VENV)"
	@$(PYTHON) -m venv $(VENV) || { \
	  ver=$$($(PYTHON) -c 'import sys; print("%d.%d" % sys.version_info[:2])'); \
	  echo "==> '$(PYTHON) -m venv' failed; installing the python$$ver-venv system package"; \
	  if [ "$$(id -u)" -eq 0 ]; then sudo=; elif command -v sudo >/dev/null 2>&1; then sudo="sudo -n"; else sudo=false; fi; \
	  apt="env DEBIAN_FRONTEND=noninteractive apt-get -q -o DPkg::Lock::Timeout=300"; \
	  { [ "$${HYAUTO_SKIP_APT:-0}" != 1 ] && command -v apt-get >/dev/null 2>&1 \
	    && $$sudo $$apt update \
	    && { $$sudo $$apt install -y python$$ver-venv || $$sudo $$apt install -y python3-venv; }; } || { \
	    echo "error: could not install venv support. Install it yourself and re-run:" >&2; \
	    echo "       sudo apt-get install python3-venv    (Debian/Ubuntu)" >&2; \
	    exit 1; }; \
	  $(PYTHON) -m venv $(VENV); }

# (Re)install the package and its test dependencies when pyproject.toml changes.
$(STAMP): pyproject.toml | $(VPY)
	@echo "==> installing hyauto into $(VENV) (pip install -e '.[$(EXTRAS)]')"
	$(VPY) -m pip install -q -e '.[$(EXTRAS)]'
	@touch $@

graphviz:
	@bash scripts/ensure_graphviz.sh

## ---- demo ----------------------------------------------------------------
# One step per line; add new steps (simulate, deadlock search, ...) before
# the final summary.

demo: setup
	@mkdir -p $(DEMO_OUT)
	$(HYAUTO) check $(MODELS)
	$(HYAUTO) fmt --check $(MODELS)
	$(HYAUTO) render models/cooperative_transport.ha --automaton Robot -o $(DEMO_OUT)/robot.$(RENDER_EXT)
	@# The ball's impacts accumulate: the run ends zeno (exit 1), which is the expected answer.
	$(HYAUTO) simulate models/bouncing_ball.ha --t-end 20 --out $(DEMO_OUT)/ball --plot || test $$? -eq 1
	$(HYAUTO) simulate models/cooperative_transport.ha --param tau=1 --seed 7 --t-end 20000 --out $(DEMO_OUT)/transport --plot --snapshot-at 0,500,1500 --snapshot-radius sense --snapshot-points ox,oy:k,v --snapshot-box 0,0,goal_size,goal_size
	@# A deadlock is the expected answer for the philosophers (exit 1); the ordered ones are free (exit 0).
	$(HYAUTO) deadlock models/dining_philosophers.ha --param N=3 -o $(DEMO_OUT)/philosophers_witness.$(RENDER_EXT) || test $$? -eq 1
	$(HYAUTO) deadlock models/dining_philosophers_ordered.ha --param N=3
	@# Timed automata under zones: Fischer's protocol is mutually exclusive (unreachable: exit 0), train-gate deadlock-free.
	$(HYAUTO) reach models/fischer.ha '(count i in 0..N - 1: p[i].cs) >= 2' --param N=4 --no-progress
	$(HYAUTO) deadlock models/train_gate.ha --param N=3 --no-progress
	$(HYAUTO) sweep models/cooperative_transport.ha --param tau=0,4,8 --runs 4 --t-end 20000 --jobs 2 --out $(DEMO_OUT)/sweep --resume
	$(HYAUTO) figures $(DEMO_OUT)/sweep -o $(DEMO_OUT)/figures
	@echo
	@echo "Demo finished. Outputs in $(DEMO_OUT)/:"
	@echo "  robot.$(RENDER_EXT)                  role diagram of Robot (the paper's Figure 2)"
	@echo "  ball/, transport/                simulations: summary.json, events.csv, trace.npz, plots"
	@echo "  philosophers_witness.$(RENDER_EXT)   the shortest path to the philosophers' deadlock"
	@echo "  sweep/, figures/                 a small threshold sweep and its figures (Figures 4-6)"
	@if [ "$(RENDER_EXT)" = dot ]; then \
	  echo "  (Graphviz 'dot' is missing, so diagrams are .dot text; install graphviz for SVG)"; fi

## ---- tests ---------------------------------------------------------------
# pyproject.toml's addopts deselect slow and benchmark tests; a later -m wins.
# pytest's own exit status is the result (5 = no tests collected fails too).

test: setup
	$(VPY) -m pytest -q

test-slow: setup
	$(VPY) -m pytest -q -m slow

bench: setup
	$(VPY) -m pytest -q -m benchmark tests/benchmarks

## ---- cleaning ------------------------------------------------------------

clean:
	rm -rf build .pytest_cache .hypothesis *.egg-info
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV)
