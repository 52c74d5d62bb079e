# repik: set-up, demo, tests and benchmarks. Every target creates .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
BENCH_STAMP := $(VENV)/.installed-bench
DOCS_STAMP := $(VENV)/.installed-docs

.PHONY: demo test test-fast lint bench docs clean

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
	$(BIN)/repik demo --plot demo.png

lint: $(TEST_STAMP)
	$(BIN)/ruff check src tests benchmarks

test: $(TEST_STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -q

# between edits: ruff and the tests not marked slow (under a minute on two cores)
test-fast: $(TEST_STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -q -m "not slow"

# the site, strictly (a warning is an error: broken links, missing references, undocumented public names);
# the pages' code runs during the build. Output in site/.
docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

bench: $(BENCH_STAMP)
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) build site *.egg-info src/*.egg-info .pytest_cache .ruff_cache
