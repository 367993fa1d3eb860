# Two commands on a fresh machine with Python 3.11 and pip: `make evaluate` and `make test`.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: evaluate test lint install bench clean

# Two stamps: the main job needs only the base install; the tests add the extras they exercise
# (ifc, cluster), the linter and the type checker (pyproject.toml's `test` extra). An editable
# install leaves the package's own bytecode unwritten; compileall writes it, so that a machine
# with PYTHONDONTWRITEBYTECODE set does not compile every module on every start.
$(VENV)/.base: pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e .
	$(BIN)/python -m compileall -q asi_design
	touch $@

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	$(BIN)/python -m compileall -q asi_design
	touch $@ $(VENV)/.base

install: $(STAMP)

# The main job: the reference office, 100 runs with the shipped PPO shooter; report in reports/office/.
evaluate: $(VENV)/.base
	$(BIN)/asi-design validate layouts/office.usda
	$(BIN)/asi-design evaluate layouts/office.usda --out reports/office

# Lint (ruff: rules and format) and types (mypy, the packages pyproject.toml lists) before the tests.
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# Two pytest workers (pytest-xdist): the suite is mostly single-threaded Python, so two cores
# halve its wall time (each test file stays on one worker); TEST_WORKERS=0 runs it in one process.
TEST_WORKERS ?= 2
test: lint
	$(BIN)/python -m pytest -q $(if $(filter 0,$(TEST_WORKERS)),,-n $(TEST_WORKERS) --dist loadfile)

clean:
	rm -rf $(VENV) build *.egg-info reports
