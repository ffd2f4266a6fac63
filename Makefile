# dubins-nav: `make demo` and `make test` set everything up from a fresh clone (Python 3.11 + make).
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
CLI    := $(BIN)/dubins-nav

.PHONY: setup demo test tables bench figures clean fig-9-map
.DEFAULT_GOAL := help

help:
	@echo "make demo     set up .venv, solve the demo inspection table, print it, plot its expected time"
	@echo "make test     set up .venv and run the test suite"
	@echo "make tables   solve the paper-resolution tables (minutes)"
	@echo "make figures  every paper figure available so far"
	@echo "make bench    solver benchmark against a plain numpy value iteration (bench/solver.py)"

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $@

setup: $(BIN)/.installed

demo: setup
	$(CLI) solve inspection configs/demo/inspection.yaml -o tables/demo_inspection.h5
	$(CLI) figures time-map tables/demo_inspection.h5 -o figures/demo_inspection_time.png

test: setup
	$(BIN)/python -m pytest -q

tables/ch9_inspection.h5: configs/ch9_inspection.yaml | setup
	$(CLI) solve inspection $< -o $@

tables: tables/ch9_inspection.h5

fig-9-map: tables/ch9_inspection.h5
	$(CLI) figures time-map $< -o figures/fig-9-inspection-time.png

figures: fig-9-map

bench: setup
	$(BIN)/python bench/solver.py

clean:
	rm -rf tables figures results
