# robustdesign: every target sets up a project-local virtual environment first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

# small matrices everywhere: one BLAS thread each (the simulator runs its own threads)
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1

.PHONY: setup kernel test report bench designs clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

setup: $(STAMP) kernel

# the batch kernel compiled ahead of time, for a fast start (src/robustdesign/simulate/aot.py);
# compiles only when missing or stale; without it the JIT kernel runs, the same numbers
kernel: $(STAMP)
	$(BIN)/python -m robustdesign.simulate.aot || echo "robustdesign: no ahead-of-time kernel (the JIT one will run)"

test: $(STAMP) kernel
	$(BIN)/python -m pytest

report: $(STAMP) kernel
	$(BIN)/robustdesign report --out reports

bench: $(STAMP) kernel
	$(BIN)/python benchmarks/bench.py
	$(BIN)/python benchmarks/bench_tune.py
	$(BIN)/python benchmarks/bench_robust.py
	$(BIN)/python benchmarks/bench_cli.py

# run every design from scratch (rewrites designs/controllers/*.json; tens of minutes)
designs: $(STAMP)
	for s in hinf loopshape qft sliding lmi tuned; do $(BIN)/python designs/$$s.py || exit 1; done

clean:
	rm -rf $(VENV) build src/*.egg-info
