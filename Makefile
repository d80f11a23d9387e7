# The two commands a newcomer runs: `make paper` (the figures) and `make test` (the suite).
# Every target builds its own virtual environment from nothing on first use.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
# Bytecode cached under .venv/ for every process the targets start (the suite starts many: CLI runs, pool and
# Dask workers), even where the environment sets PYTHONDONTWRITEBYTECODE: each would compile ~600 modules.
export PYTHONDONTWRITEBYTECODE :=
export PYTHONPYCACHEPREFIX := $(CURDIR)/$(VENV)/pycache

.PHONY: all test test-vm test-repeat fuzz derive paper bench compile docs clean

all: test

$(STAMP): pyproject.toml Makefile  # an existing environment is brought up to the install steps below
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet uv==0.9.5  # uv installs the packages in half pip's time (17 against 37 s)
	$(BIN)/uv pip install --quiet --python $(BIN)/python pip==25.3 -e '.[dev]'  # no .pyc: each on first import
	touch $@

## test-vm: the suite once more on CasADi's virtual machine (BOUNDING_COMPILE=0: the fallback without a compiler)
test-vm: $(STAMP)
	BOUNDING_COMPILE=0 $(BIN)/python -m pytest

## test-repeat N: the suite N times in a row (default 20), every failure recorded (tests/repeat.py)
ifeq (test-repeat,$(firstword $(MAKECMDGOALS)))
REPEAT := $(wordlist 2,$(words $(MAKECMDGOALS)),$(MAKECMDGOALS))
$(eval $(REPEAT):;@:)
endif
test-repeat: $(STAMP)
	$(BIN)/python tests/repeat.py $(REPEAT)

## fuzz: the whole-domain fuzz at length (400 examples a test; BOUNDING_FUZZ_SEED repeats a run)
fuzz: $(STAMP)
	BOUNDING_FUZZ_EXAMPLES=$${BOUNDING_FUZZ_EXAMPLES:-400} $(BIN)/python -m pytest tests/test_fuzz_domain.py

## derive: re-derive every model (SymPy) and rewrite generated/
derive: $(STAMP)
	$(BIN)/python -m derive

## test: the whole pytest suite, including "generated/ is current"
test: $(STAMP)
	$(BIN)/python -m pytest

## paper: the paper's figures (PNG + CSV) into figures/
paper: $(STAMP)
	$(BIN)/bounding figures --out figures

## compile: build the compiled shooting libraries of the paper's gaits into the cache (else built on first use)
compile: $(STAMP)
	$(BIN)/python -m bounding.cli.precompile

## bench: time the toolkit against a plain SciPy baseline, in one process
bench: $(STAMP)
	$(BIN)/python -m bench

## docs: the documentation site (getting started, tutorial, CLI and API references, equations, errata) in build/site
docs: $(STAMP)
	$(BIN)/uv pip install --quiet --python $(BIN)/python -e '.[docs]'
	NO_MKDOCS_2_WARNING=1 $(BIN)/python docs/build.py

clean:
	rm -rf $(VENV) figures build .pytest_cache
