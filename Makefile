# Two commands do all the set-up on a fresh machine: `make demo` and `make test`.
# Each creates .venv at the repository root on first use (`make install` does only that).

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install test crosscheck demo bench bench-lammps lint clean

install: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not crosscheck" tests

# The simulator against LAMMPS; installs LAMMPS into .lammps-venv on first use
# (the tier skips, saying why, where it cannot).
crosscheck: $(STAMP)
	$(BIN)/python -m pytest -q -m crosscheck tests/crosscheck

demo: $(STAMP)
	$(BIN)/python -m granimpact demo --out demo-out

bench: $(STAMP)
	$(BIN)/granimpact bench --threads 1
	$(BIN)/granimpact bench

bench-lammps: $(STAMP)
	test -x .lammps-venv/bin/lmp || (python3 -m venv .lammps-venv && .lammps-venv/bin/pip install --quiet "lammps[mpi]" numpy)
	$(BIN)/python benchmarks/lammps/bench_lammps.py --steps 2000

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) .lammps-venv demo-out .pytest_cache
