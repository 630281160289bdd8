# Two commands on a fresh clone: `make benchmark` (the main job) and `make test`.
# The first call creates .venv and installs the project with its dev extra.
PYTHON ?= python3
VENV ?= .venv
# These machines keep a CPU build of torch 2.13.0 on disk; elsewhere `make TORCH_SPEC=torch`.
TORCH_SPEC ?= torch==2.13.0
BIN := $(VENV)/bin
export MUJOCO_GL ?= egl

.PHONY: install benchmark variants seed-example test lint

install: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q "$(TORCH_SPEC)"
	$(BIN)/python -m pip install -q -e ".[dev]"
	touch $@

benchmark: install
	$(BIN)/python scripts/benchmark.py

# PPO on each variant task beside optimal/informed, feedback and the floor (held-out episodes).
variants: install
	$(BIN)/python scripts/variant_bars.py --markdown results/variants.md --json results/variants.json

seed-example: install
	$(BIN)/python scripts/seed_example.py

test: install
	$(BIN)/python -m pytest

lint: install
	$(BIN)/ruff check .
