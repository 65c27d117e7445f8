# fold_planner: ROS 2 Jazzy (ros-jazzy-* PyPI wheels) in a repo-local venv.
#   make setup  - create/refresh .venv (fast no-op when nothing changed)
#   make test   - pytest + flake8 (with test/test_fuzz.py at its default size: ~2,500 requests)
#   make fuzz   - the seeded property-based fuzz of the node and the CLI at ~10^4 requests
#   make run    - sample deformations of the built-in default fold
#   make bench  - benchmarks
#   make clean  - remove .venv and build output
SHELL := /bin/bash
.DEFAULT_GOAL := setup

PYTHON ?= python3
VENV   := $(CURDIR)/.venv
PY     := $(VENV)/bin/python
PKG    := fold_planner
IFACE  := fold_planner_interfaces

# --- ROS environment for every recipe -----------------------------------------
# Keep DDS traffic on this host, and use a domain id unique per make run so
# concurrent runs (CI, other checkouts) do not see each other's nodes.
# 1..100 lies in the range that is safe on Linux (0..101, 215..232).
# An ROS_DOMAIN_ID from the environment or command line wins.
ifeq ($(origin ROS_DOMAIN_ID),undefined)
ROS_DOMAIN_ID := $(shell echo $$(( $$$$ % 100 + 1 )))
endif
export ROS_DOMAIN_ID
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_PYTHON_CHECK_FIELDS ?= 1
# One BLAS thread per process: the matrices are small, and the busy-waiting threads of
# several processes on 2 cores made a waterbomb path 6x slower (measured, 44 s vs 8 s).
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1
# Always the venv (ignore a sourced /opt/ros setup).
export AMENT_PREFIX_PATH := $(VENV)

# --- stamps ------------------------------------------------------------------
REQ_STAMP := $(VENV)/.requirements.stamp
PKG_STAMP := $(VENV)/.package.stamp
PKG_LIST  := $(VENV)/.package.files
PKG_SRCS  := $(shell find $(PKG) -name '*.py' -not -path '*/__pycache__/*' 2>/dev/null | LC_ALL=C sort)

# The interface package is built only once it exists in the repo.
ifneq ($(wildcard $(IFACE)/package.xml),)
IFACE_STAMP := $(VENV)/.interfaces.stamp
IFACE_SRCS  := $(shell find $(IFACE) -type f 2>/dev/null)
endif

.PHONY: setup test fuzz run bench clean FORCE

setup: $(PKG_STAMP)

$(PY):
	$(PYTHON) -m venv $(VENV)

# Byte-compiled at install (not --no-compile): PYTHONDONTWRITEBYTECODE=1 here would make
# every process compile its imports again (pip 55 -> 36 s, but the tests 434 -> 624 s).
$(REQ_STAMP): requirements.txt | $(PY)
	$(PY) -m pip install -r requirements.txt
	touch $@

ifdef IFACE_STAMP
$(IFACE_STAMP): $(IFACE_SRCS) tools/build_interfaces.sh $(REQ_STAMP)
	tools/build_interfaces.sh $(VENV) $(IFACE)
	touch $@
endif

# Holds the list of package sources; rewritten only when the list changes, so
# adding, deleting or renaming a module also triggers a reinstall.
$(PKG_LIST): FORCE | $(PY)
	@echo '$(PKG_SRCS)' | cmp -s - $@ || echo '$(PKG_SRCS)' > $@

$(PKG_STAMP): $(PKG_SRCS) $(PKG_LIST) setup.py setup.cfg package.xml resource/$(PKG) \
              tools/install_ament_python.sh $(REQ_STAMP) $(IFACE_STAMP)
	tools/install_ament_python.sh $(VENV) .
	@echo "compiling the numba kernels into the installed package's cache (once, ~10 s)"
	cd $(VENV) && $(PY) -c 'from fold_planner.simplex.kernels import warm; warm()'
	touch $@

# --- targets -----------------------------------------------------------------
test: setup
	@echo "ROS_DOMAIN_ID=$(ROS_DOMAIN_ID) ROS_AUTOMATIC_DISCOVERY_RANGE=$(ROS_AUTOMATIC_DISCOVERY_RANGE)"
	$(PY) -c 'from fold_planner.simplex.kernels import warm; warm()'   # the checkout's cache
	@# The checkout's byte code, which PYTHONDONTWRITEBYTECODE=1 would leave unwritten: each
	@# `python -m fold_planner` of the tests would compile it again (1.0 -> 0.7 s a run).
	$(PY) -m compileall -q $(PKG) > /dev/null
	$(PY) -m pytest test/ -q
	$(PY) -m flake8 --max-line-length=99 $(PKG) test bench

# FUZZ_EXAMPLES scales every fuzz test; 250 (the default) sends about 2,500 requests.
FUZZ_EXAMPLES ?= 1000
fuzz: setup
	FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(PY) -m pytest test/test_fuzz.py -q -s

run: setup
	$(VENV)/lib/$(PKG)/fold_planner_node

bench: setup
	$(PY) bench/run_all.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache $(IFACE)/build
