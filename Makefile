# Two commands set everything up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
STAMP  := $(VENV)/.installed

.PHONY: demo test test-quick test-full bench lint docs clean

$(PY):
	$(PYTHON) -m venv $(VENV)

# Wheel folders pip is told to search (PIP_FIND_LINKS, pip's config): on this project's machines
# the CPU build of torch lies there. uv does not read pip's configuration, so they are passed on.
FIND_LINKS := $(sort $(PIP_FIND_LINKS) $(shell $(PYTHON) -m pip config get global.find-links 2>/dev/null))

# Reinstall when the dependency declaration or the constraints change. uv (from PyPI, into the
# venv) resolves the same versions as pip and installs them in parallel: ~30 s instead of ~2
# min on a fresh machine. constraints.txt keeps torch on its CPU build either way.
# --compile-bytecode: the site-packages' .pyc written once here (a Python run with
# PYTHONDONTWRITEBYTECODE never writes them), so every hapticgym process starts ~1.6 s sooner.
$(STAMP): $(PY) pyproject.toml constraints.txt
	$(PIP) install --quiet "uv>=0.5,<1"
	$(VENV)/bin/uv pip install --quiet --compile-bytecode --python $(PY) \
		$(addprefix --find-links ,$(FIND_LINKS)) -c constraints.txt -e ".[rl,dev]"
	@$(VENV)/bin/uv pip show --python $(PY) torch | grep -q '+cpu' \
		|| echo "warning: torch is not its CPU build (no CPU wheel in: $(FIND_LINKS))" >&2
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/hapticgym leaderboard --quick

# Every test, in parallel over the machine's cores (pytest-xdist); the slow ones in their short
# versions. loadgroup: a module marked xdist_group runs on one worker (its module fixture, e.g.
# a training run, is built once); the others are handed out one by one, the slow ones first.
test: $(STAMP)
	$(PY) -m pytest -q -n auto --dist loadgroup

# The inner loop: everything but the checks marked slow (training, sweeps).
test-quick: $(STAMP)
	$(PY) -m pytest -q -n auto --dist loadgroup -m "not slow"

# The long versions (HAPTICGYM_FULL=1; tests/fullrun.py): the calibration proof on every effect
# of both rigs over 10 seeds of 20 s, three pairs and the four device-rig hard cases; every
# calibration case of the independent generator; the batched-engine equivalence on every preset
# x env id (4 envs, 2 episodes); longer SB3, rl_zoo3, resume and Ray sweep runs; finer Z-width
# grids and more users in the paper claims; 200 hypothesis examples. Far longer than make test.
test-full: $(STAMP)
	HAPTICGYM_FULL=1 $(PY) -m pytest -q -n auto --dist loadgroup

bench: $(STAMP)
	$(PY) benchmarks/bench_envs.py
	$(PY) benchmarks/bench_batched.py

lint: $(STAMP)
	$(VENV)/bin/ruff check .

# Serve the documentation site at http://127.0.0.1:8000 (make test builds it with --strict).
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs serve

clean:
	rm -rf $(VENV) build *.egg-info results runs site
