# Two commands for a fresh Debian machine (see README):
#   make demo   set everything up, then run the main job on the embedded default
#   make test   set everything up, then lint and run the test suite
# Both create or reuse .venv and install the project with torch pinned to the CPU wheel.

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
APT_PACKAGES := libusb-1.0-0 libgl1 libegl1 libx11-6 libudev1
STAMP := $(VENV)/.installed

export RAY_USAGE_STATS_ENABLED := 0
export MLFLOW_DISABLE_TELEMETRY := true
export PYTHONUNBUFFERED := 1

.PHONY: setup sysdeps demo test lint format bench clean

setup: sysdeps $(STAMP)

# open3d's shared libraries come from Debian: installed when run as root, else the exact command.
sysdeps:
	@if command -v dpkg >/dev/null 2>&1; then \
	  missing=$$(for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	  if [ -n "$$missing" ]; then \
	    if [ "$$(id -u)" = 0 ]; then \
	      echo "installing Debian packages for open3d: $$missing"; \
	      apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	    else \
	      echo "open3d needs Debian packages that are missing. Run:"; \
	      echo "  sudo apt-get install -y $$missing"; \
	      exit 1; \
	    fi; \
	  fi; \
	else echo "not a Debian system: make sure libusb-1.0, libGL and libEGL are installed"; fi
	@$(PYTHON) -c "import ensurepip, sys; assert sys.version_info >= (3, 11)" 2>/dev/null || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    apt-get install -y -qq python3-venv >/dev/null; \
	  else echo "need Python >= 3.11 with venv: sudo apt-get install -y python3 python3-venv"; exit 1; fi; }

$(STAMP): pyproject.toml constraints.txt
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[pipeline,dev]'
	@touch $@

demo: setup
	$(BIN)/rocnet demo

# One pytest worker per core (pytest-xdist); a test file's tests stay on one worker, so its
# module fixtures (a trained model, a built wheel, a registry) are made once. The 15 slowest
# tests are listed at the end, so a CI log shows where the time goes.
test: setup lint
	$(BIN)/python -m pytest -n auto --dist loadfile --durations=15

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: setup
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: setup
	$(BIN)/python benchmarks/attention.py
	$(BIN)/python benchmarks/inference.py
	$(BIN)/python benchmarks/ransac.py
	$(BIN)/python benchmarks/datagen_throughput.py
	$(BIN)/python benchmarks/training.py

clean:
	rm -rf $(VENV) runs .pytest_cache .ruff_cache
