# One command each for a fresh machine: `make demo`, `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

# The ROS 2 tier: ROS 2 Jazzy's rclpy and messages are wheels for CPython 3.12, in a second environment.
ROS_VENV   := .venv-ros
ROS_PY     := $(ROS_VENV)/bin/python
ROS_STAMP  := $(ROS_VENV)/.installed
ROS_PKGS   := "ros-jazzy-rclpy[fastrtps]" ros-jazzy-sensor-msgs ros-jazzy-nav-msgs ros-jazzy-geometry-msgs \
              ros-jazzy-std-msgs ros-jazzy-rosgraph-msgs ros-jazzy-ament-package colcon-core colcon-ros
# python3.12 on PATH, else a pyenv-installed 3.12; empty when there is none
PYTHON312  ?= $(shell for p in python3.12 $$(ls -d $$(pyenv root 2>/dev/null)/versions/3.12*/bin/python3.12 2>/dev/null); do \
                $$p -c 'import sys; assert sys.version_info[:2] == (3, 12)' 2>/dev/null && { command -v $$p; break; }; done)

.PHONY: demo test test-ros lint install install-ros bench docs clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[all,test]"
	touch $(STAMP)

$(ROS_STAMP): pyproject.toml
	@test -n "$(PYTHON312)" || { echo "no Python 3.12 found: the ROS 2 tier needs it (set PYTHON312=...)"; exit 1; }
	test -x $(ROS_PY) || $(PYTHON312) -m venv $(ROS_VENV)
	$(ROS_PY) -m pip install --quiet --upgrade pip
	$(ROS_PY) -m pip install --quiet -e ".[sim,ros,test]" $(ROS_PKGS)
	touch $(ROS_STAMP)

install: $(STAMP)

install-ros: $(ROS_STAMP)

demo: $(STAMP)
	$(VENV)/bin/contourfollow demo

# The project's tests, then the live ROS 2 tests. In CI both run (a missing Python 3.12 or rclpy fails);
# elsewhere, without Python 3.12, the ROS 2 tier is skipped with one line saying why.
test: lint
	$(PY) -m pytest --ignore=tests/ros
	@if [ -n "$(PYTHON312)" ] || [ "$(CI)" = "true" ]; then $(MAKE) --no-print-directory test-ros; \
	else echo "ROS 2 tests skipped: no Python 3.12 here (ROS 2 Jazzy's rclpy wheels are for CPython 3.12)"; fi

# the linter, the formatter's check and the type checker (configured in pyproject.toml)
lint: $(STAMP)
	$(VENV)/bin/ruff check src tests
	$(VENV)/bin/ruff format --check src tests
	$(VENV)/bin/mypy

test-ros: $(ROS_STAMP)
	$(ROS_PY) -m pytest tests/ros

# the documentation site into site/, every warning an error (the docs extra is part of `all`)
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --quiet

bench: $(STAMP)
	$(VENV)/bin/contourfollow bench --json benchmarks/latest.json --report BENCHMARKS.md

clean:
	rm -rf $(VENV) $(ROS_VENV) contourfollow-out .pytest_cache site
