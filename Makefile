# paperfold: the two commands a user needs are `make run` and `make test` (see README.md).
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
# the main job (docs/design.md section 3): data, training, planning of the A4 half fold; `make run TARGET=all` for everything
TARGET ?= results/trajectories/A4_half.csv
JOBS ?= 2
# CONFIG=profiles/paper.yaml: a config merged over config.yaml (the paper-scale dataset);
# PROFILE=slurm: a Snakemake profile under workflow/profiles/ (default: workflow/profiles/default)
CONFIG ?=
PROFILE ?=

.PHONY: venv run check-args test test-portable test-slow bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed: environment.lock pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet --upgrade "pip>=24"
	$(BIN)/pip install --quiet --no-compile -r environment.lock
	$(BIN)/pip install --quiet --no-compile --no-deps -e .
	$(PRECOMPILE)
	touch $@

# pip's byte-compilation of every installed file (torch's thousands) is most of a venv's time, so the install
# skips it; then every paperfold module and the libraries it loads are imported once, which writes their
# bytecode, and Snakemake's and Numba's packages are compiled whole (a job loads other parts of them: Numba's
# typing and lowering modules on the first call of a cached kernel, half a CPU-second a job without bytecode)
PRECOMPILE = env -u PYTHONDONTWRITEBYTECODE $(BIN)/python -c "import importlib, pkgutil, paperfold; \
	[importlib.import_module(m.name) for m in pkgutil.walk_packages(paperfold.__path__, 'paperfold.')]; \
	import torch, numba, scipy.integrate, scipy.optimize, scipy.sparse.csgraph, pandas, pyarrow.parquet, \
	matplotlib.pyplot, shapely, cv2, pytest" && env -u PYTHONDONTWRITEBYTECODE $(BIN)/python -m compileall -q \
	$$($(BIN)/python -c "import snakemake, os; print(os.path.dirname(os.path.dirname(snakemake.__file__)))")/snakemake* \
	$$($(BIN)/python -c "import numba, os; print(os.path.dirname(numba.__file__))") >/dev/null

venv: $(VENV)/.installed

# checked before anything is installed or run, so a typo costs nothing
check-args:
	@if [ -n "$(CONFIG)" ] && [ ! -f "$(CONFIG)" ]; then \
	  echo "make run: CONFIG=$(CONFIG): no such config file; configs: $(wildcard profiles/*.yaml)" >&2; exit 2; fi
	@if [ -n "$(PROFILE)" ] && [ ! -f "workflow/profiles/$(PROFILE)/config.yaml" ]; then \
	  echo "make run: PROFILE=$(PROFILE): no workflow/profiles/$(PROFILE)/config.yaml; profiles:" \
	    "$(notdir $(patsubst %/,%,$(dir $(wildcard workflow/profiles/*/config.yaml))))" >&2; exit 2; fi

run: check-args venv
	$(BIN)/snakemake -j$(JOBS) $(if $(PROFILE),--profile workflow/profiles/$(PROFILE)) $(TARGET) \
	  $(if $(CONFIG),--configfile $(CONFIG))

# the default tests on two pytest workers; a test file stays on one worker (its module fixtures are built once);
# one OpenMP/BLAS thread per worker, so that two workers do not oversubscribe two cores (3 min 22 s against
# 3 min 54 s warm on 2 cores)
test: venv
	OMP_NUM_THREADS=1 $(BIN)/python -m pytest -n 2 --dist loadfile

# the default tests on other numeric paths than this CPU's, one run after the other: Numba's kernels compiled for a
# generic x86-64 (in a fresh cache folder, so that no kernel compiled for this CPU is reused), then NumPy with every
# optional SIMD path it dispatches to turned off (the names NumPy accepts: its __cpu_dispatch__)
test-portable: venv
	@cache=$$(mktemp -d) && echo "NUMBA_CPU_NAME=generic NUMBA_CACHE_DIR=$$cache" && \
	  NUMBA_CPU_NAME=generic NUMBA_CACHE_DIR=$$cache OMP_NUM_THREADS=1 $(BIN)/python -m pytest -n 2 --dist loadfile; \
	  rc=$$?; rm -rf $$cache; exit $$rc
	@off="$$($(BIN)/python -c "from numpy._core._multiarray_umath import __cpu_dispatch__ as d; print(' '.join(d))")" && \
	  echo "NPY_DISABLE_CPU_FEATURES=$$off" && \
	  NPY_DISABLE_CPU_FEATURES="$$off" OMP_NUM_THREADS=1 $(BIN)/python -m pytest -n 2 --dist loadfile

test-slow: venv
	$(BIN)/python -m pytest -m slow

bench: venv
	OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_rod.py
	OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_sampling.py
	OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_sota.py
	@if [ -f results/model/nfm.pt ]; then OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_plan_scenarios.py; \
	else echo "bench_plan_scenarios: no results/model/nfm.pt yet (make run first)"; fi
	OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_perception.py
	@if [ -f results/model/nfm.pt ]; then OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_replan.py; \
	else echo "bench_replan: no results/model/nfm.pt yet (make run first)"; fi

clean:
	rm -rf results .snakemake
