# Two commands do everything on a fresh clone:
#   make run    -> set up .venv (first time) and run the main job (thesis baseline + scorecard)
#   make test   -> set up .venv (first time) and run the default test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test test-slow test-wheel lint bench curve clean clean-jit

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q -c constraints.txt torch==2.13.0
	$(BIN)/pip install -q -c constraints.txt -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/hyperloop simulate --plots out/simulate --history out/simulate/history.csv
	$(BIN)/hyperloop benchmark --out out/benchmark

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

test-wheel: $(STAMP)
	$(BIN)/python -m pytest -q -m wheel

bench: $(STAMP)
	$(BIN)/python scripts/bench_core.py

curve: $(STAMP)
	$(BIN)/hyperloop curve --out docs/figures/ppo_training_curve.png

# Numba's disk cache keys a kernel on its own source file only: after a change to a function
# it calls from another file (a pull, a branch switch), drop the cache or the old code runs
clean-jit:
	find hyperloop_env baselines agents -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-jit
	rm -rf $(VENV) build *.egg-info
