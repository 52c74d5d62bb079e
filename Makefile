# repik: set-up, demo, tests and benchmarks. Every target creates .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
BENCH_STAMP := $(VENV)/.installed-bench
DOCS_STAMP := $(VENV)/.installed-docs

.PHONY: demo test test-fast lint typecheck surface package-check bench docs clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip >/dev/null

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -e . 
	touch $(STAMP)

$(TEST_STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -e '.[test]'
	touch $(STAMP) $(TEST_STAMP)

# pink, daqp and example-robot-data for the serial-chains table of the benchmarks
$(BENCH_STAMP): $(TEST_STAMP)
	$(BIN)/python -m pip install -e '.[test,bench]'
	touch $(BENCH_STAMP)

$(DOCS_STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -e '.[docs]'
	touch $(STAMP) $(DOCS_STAMP)

demo: $(STAMP)
	$(BIN)/repik warm-up
	$(BIN)/repik demo --plot demo.png

lint: $(TEST_STAMP)
	$(BIN)/ruff check src tests benchmarks

# pyright over src/ (settings in pyproject.toml's [tool.pyright]); zero errors
typecheck: $(TEST_STAMP)
	$(BIN)/pyright --pythonpath $(BIN)/python

# the public-surface snapshot (tests/data/public_surface.txt) after an intended change of the public API
surface: $(STAMP)
	PYTHONPATH=src $(BIN)/python tests/public_surface.py --write

# pytest-xdist: one worker per core (2 on the CI machine); PYTEST_WORKERS=0 runs in one process
PYTEST_WORKERS ?= auto

test: $(TEST_STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/pyright --pythonpath $(BIN)/python
	$(BIN)/python -m pytest -q -n $(PYTEST_WORKERS)

# between edits: ruff and the tests not marked slow (under a minute on two cores)
test-fast: $(TEST_STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -q -n $(PYTEST_WORKERS) -m "not slow"

# the released package: the wheel built with python -m build, installed into a fresh venv (with the
# dependencies this venv already has, from pip's cache) and run; CITATION.cff validated with cffconvert
package-check: $(TEST_STAMP)
	bash .ci/package-check

# the site, strictly (a warning is an error: broken links, missing references, undocumented public names);
# the pages' code runs during the build. Output in site/.
docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

bench: $(BENCH_STAMP)
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) build dist site *.egg-info src/*.egg-info .pytest_cache .ruff_cache
