# dubins-nav: `make demo` and `make test` set everything up from a fresh clone (Python 3.11 + make).
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
CLI    := $(BIN)/dubins-nav

.PHONY: setup demo test tables bench figures clean fig-9-map fig-4.2 fig-4.3 fig-7.5 \
        fig-5.2 fig-5.3 fig-5.4 fig-8.2 fig-8.3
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

tables/ch7_tailchase.h5 tables/ch7_tailchase_vr075.h5 tables/ch4_tailchase.h5: tables/%.h5: configs/%.yaml | setup
	$(CLI) solve tailchase $< -o $@

# Figs. 4.2 and 4.3 show the time-optimal tables before any avoidance. Chapter 4's sigma = 10
# makes the alpha diffusion so stiff (dt ~ 1e-4 s) that Gauss-Seidel is hopeless (measured: 95,000
# sweeps on 50 x 36 x 36 still at max|dV| 1.4e-2), so these two maps use chapter 7's noise,
# sigma = sqrt(10 pi/180), the same speeds and sets, on a 50 x 36 x 36 grid (about a minute).
FIG4_SETS := --set model.avoidance=none --set grid.r.points=50 --set grid.phi.step=10*deg --set grid.alpha.step=10*deg
tables/fig4_tailchase.h5: configs/ch7_tailchase.yaml | setup
	$(CLI) solve tailchase $< -o $@ $(FIG4_SETS)

# tables/ch4_tailchase.h5 (sigma = 10) is left out of `make tables`: it takes hours (see above)
tables: tables/ch9_inspection.h5 tables/ch7_tailchase.h5 tables/ch7_tailchase_vr075.h5 $(PLANAR_TABLES)

fig-9-map: tables/ch9_inspection.h5
	$(CLI) figures time-map $< -o figures/fig-9-inspection-time.png

fig-4.2: tables/fig4_tailchase.h5
	$(CLI) figures time-map $< --group blue -o figures/fig-4.2.png

fig-4.3: tables/fig4_tailchase.h5
	$(CLI) figures time-map $< --group red -o figures/fig-4.3.png

fig-7.5: tables/ch7_tailchase.h5
	$(CLI) figures avoid-map $< -o figures/fig-7.5.png

# Chapters 5 and 8: (r, phi) tables projected onto the plane, the object at the origin and the
# vehicle heading right at each point (the captions of Figs. 8.2 and 8.3).
fig-5.2: tables/ch5_waypoint.h5
	$(CLI) figures control-regions $< -o figures/fig-5.2.png

fig-5.3: tables/ch5_waypoint.h5
	$(CLI) figures planar-map $< --dataset time -o figures/fig-5.3.png --title "Fig. 5.3: time to the waypoint under (5.15) (s)"

fig-5.4: tables/ch5_obstacle.h5
	$(CLI) figures planar-map $< --dataset hazard --log -o figures/fig-5.4.png --title "Fig. 5.4: expected hazard H (5.24)"

fig-8.2: tables/ch8_waypoint_wind.h5
	$(CLI) figures planar-map $< --dataset value -o figures/fig-8.2.png --title "Fig. 8.2: expected time to the waypoint with wind (s)"

fig-8.3: tables/ch8_obstacle_safe.h5
	$(CLI) figures planar-map $< --dataset value --log -o figures/fig-8.3.png --title "Fig. 8.3: value to the safe configuration (8.31)"

figures: fig-9-map fig-4.2 fig-4.3 fig-7.5 fig-5.2 fig-5.3 fig-5.4 fig-8.2 fig-8.3

bench: setup
	$(BIN)/python bench/solver.py

clean:
	rm -rf tables figures results
