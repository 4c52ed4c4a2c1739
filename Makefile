# robustdesign: every target sets up a project-local virtual environment first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# the tested versions (constraints.txt, refreshed by `make lock`); CONSTRAINTS= for the open
# ranges of pyproject.toml alone
CONSTRAINTS ?= constraints.txt
PIP_C  := $(if $(CONSTRAINTS),-c $(CONSTRAINTS),)
# test workers (pytest-xdist): one per core
TEST_WORKERS ?= auto

# bytecode caches (gitignored __pycache__ folders) are written even where the environment
# says not to: without them every command, test worker and subprocess compiles the sources again
unexport PYTHONDONTWRITEBYTECODE

# small matrices everywhere: one BLAS thread each (the simulator runs its own threads)
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1

.PHONY: setup kernel test report bench designs reproduce lock clean

$(STAMP): pyproject.toml $(CONSTRAINTS)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet $(PIP_C) -e ".[test]"
	touch $(STAMP)

setup: $(STAMP) kernel

# the batch kernel compiled ahead of time, for a fast start (src/robustdesign/simulate/aot.py);
# compiles only when missing or stale; without it the JIT kernel runs, the same numbers
# and the JIT kernels into numba's cache beside it, on the other core (worker processes then
# load them instead of compiling)
kernel: $(STAMP)
	@$(BIN)/python -c "from robustdesign.simulate.simulator import warm_up; warm_up(); \
		from robustdesign.analysis import _margins_kernel, _response_kernel, zero_exclusion; \
		[m.warm_up() for m in (_response_kernel, _margins_kernel, zero_exclusion)]" & jit=$$!; \
	$(BIN)/python -m robustdesign.simulate.aot || \
		echo "robustdesign: no ahead-of-time kernel (the JIT one will run)"; \
	wait $$jit
	@# the package's bytecode, before parallel test workers would each compile it
	$(BIN)/python -m compileall -q src

test: $(STAMP) kernel
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadgroup --durations=10

report: $(STAMP) kernel
	$(BIN)/robustdesign report --out reports

bench: $(STAMP) kernel
	$(BIN)/python -m robustdesign.environment
	$(BIN)/python benchmarks/bench.py
	$(BIN)/python benchmarks/bench_tune.py
	$(BIN)/python benchmarks/bench_robust.py --every-c2
	$(BIN)/python benchmarks/bench_certificate.py
	$(BIN)/python benchmarks/bench_certificate.py --shipped
	$(BIN)/python benchmarks/bench_cli.py
	$(BIN)/python benchmarks/bench_report.py

# run every registered design from scratch (rewrites designs/controllers/*.json; an hour or more)
designs: $(STAMP) kernel
	for s in $$($(BIN)/python -c "from robustdesign.design import registry; print(*registry.names())"); do \
		$(BIN)/python designs/$$s.py || exit 1; done

# redesign every registered method and compare with the shipped pairs, by each method's tolerance
reproduce: $(STAMP) kernel
	$(BIN)/python designs/reproduce.py

# refresh constraints.txt from a fresh environment with the newest versions the ranges allow
lock:
	rm -rf .venv-lock
	$(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet --upgrade pip
	.venv-lock/bin/python -m pip install --quiet -e ".[test]"
	{ sed -n '1,3p' constraints.txt; .venv-lock/bin/python -m pip freeze --exclude-editable \
		| grep -v -e '^robustdesign' -e '^setuptools==' -e '^-e'; } > constraints.new
	mv constraints.new constraints.txt
	rm -rf .venv-lock

clean:
	rm -rf $(VENV) build src/*.egg-info
