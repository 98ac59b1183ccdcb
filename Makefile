# Two commands set everything up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
STAMP  := $(VENV)/.installed

.PHONY: demo test test-quick test-full bench lint docs clean

$(PY):
	$(PYTHON) -m venv $(VENV)

# Reinstall when the dependency declaration or the constraints change.
$(STAMP): $(PY) pyproject.toml constraints.txt
	$(PIP) install --quiet -c constraints.txt -e ".[rl,dev]"
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/hapticgym leaderboard --quick

# Every test, in parallel over the machine's cores (pytest-xdist); the slow ones in their short
# versions.
test: $(STAMP)
	$(PY) -m pytest -q -n auto --dist worksteal

# The inner loop: everything but the checks marked slow (training, sweeps).
test-quick: $(STAMP)
	$(PY) -m pytest -q -n auto --dist worksteal -m "not slow"

# The long versions of the marked checks (training, full sweeps).
test-full: $(STAMP)
	HAPTICGYM_FULL=1 $(PY) -m pytest -q -n auto --dist worksteal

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
