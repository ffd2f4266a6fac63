# dubins-nav: `make demo` and `make test` set everything up from a fresh clone (Python 3.11 + make).
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
CLI    := $(BIN)/dubins-nav

.PHONY: setup demo test tables bench figures clean fig-9-map fig-4.2 fig-4.3 fig-4.2-ch7noise fig-4.3-ch7noise fig-7.5 \
        fig-5.2 fig-5.3 fig-5.4 fig-8.2 fig-8.3
.DEFAULT_GOAL := help

help:
	@echo "make demo     set up .venv, solve the demo inspection table, print it, plot its expected time"
	@echo "make test     set up .venv and run the test suite (every test, the 15 slowest listed)"
	@echo "make test-fast   the suite less the tests marked slow (over ~3 s), for the edit loop"
	@echo "make check-readme   run every command the README prints, as printed (after make demo and make tables)"
	@echo "make tables   solve the paper-resolution tables (the chapter 7 tail chase and the chapter 10 4-D table are the long ones)"
	@echo "make table-ch10-paper   chapter 10 at the text's 907 M cells (prints its memory and time first)"
	@echo "make figures  every paper figure available so far"
	@echo "make bench    solver benchmark: gauss-seidel baseline vs the line default, and pymdptoolbox (bench/solver.py)"
	@echo "make bench-sweep   per-sweep cost of each kernel against the reference kernel (bench/sweep.py)"
	@echo "make bench-honesty   stored error estimates against exact policy iteration on small grids (bench/honesty.py)"
	@echo "make bench-checks   tables check on every shipped table it takes (bench/checks.py)"
	@echo "make bench-mpi   2 MPI ranks against 2 threads, and the scaling model of docs/mpi.md (bench/mpi.py, bench/mpi_model.py)"
	@echo "make bench-report   docs/results.md: one table per bench CSV under results/ (bench/report.py)"
	@echo "make bench-sim bench-obstacles   controller and Monte Carlo throughput against Python loops"
	@echo "make bench-latency   decision latency of the library controllers (docs/control.md)"
	@echo "make duel-mc duel-mc-vr075 intercept-mc fig-8.5 fig-9.9 fig-9.11   1000-run studies (results/)"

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
	$(BIN)/python -m pytest -q --durations=15

# the edit loop: the suite less the tests marked slow (pyproject.toml [tool.pytest.ini_options] markers)
.PHONY: test-fast
test-fast: setup
	$(BIN)/python -m pytest -q -m "not slow" --durations=15

# every command the README prints, run as printed after `make demo` and `make tables` (tests/readme_commands.py)
.PHONY: check-readme
check-readme: setup
	$(BIN)/python tests/readme_commands.py

tables/ch9_inspection.h5: configs/ch9_inspection.yaml | setup
	$(CLI) solve inspection $< -o $@

tables/ch7_tailchase.h5 tables/ch7_tailchase_vr075.h5 tables/ch4_tailchase.h5 tables/ch7_tailchase_2deg.h5: tables/%.h5: configs/%.yaml | setup
	$(CLI) solve tailchase $< -o $@

# chapter 7's table at 2-degree steps (100 x 180 x 180, modified policy iteration): not part of `make tables`
.PHONY: table-ch7-2deg
table-ch7-2deg: tables/ch7_tailchase_2deg.h5

# Figs. 4.2 and 4.3 show the time-optimal tables before any avoidance (groups blue_plain and red)
# of chapter 4's own noise, sigma = 10: the alpha diffusion is so stiff (dt ~ 1e-4 s) that point
# Gauss-Seidel never converges; the line method solves the whole table, both roles and the
# avoidance pass, at 100 x 72 x 72 (docs/engine.md#why-line-relaxation).
# fig-4.2-ch7noise / fig-4.3-ch7noise: the same maps with chapter 7's noise sqrt(10 pi/180).
FIG4_SETS := --set model.avoidance=none --set grid.r.points=50 --set grid.phi.step=10*deg --set grid.alpha.step=10*deg
tables/fig4_tailchase_ch7noise.h5: configs/ch7_tailchase.yaml | setup
	$(CLI) solve tailchase $< -o $@ $(FIG4_SETS)

tables: tables/ch9_inspection.h5 tables/ch7_tailchase.h5 tables/ch7_tailchase_vr075.h5 tables/ch4_tailchase.h5 $(PLANAR_TABLES)

fig-9-map: tables/ch9_inspection.h5
	$(CLI) figures time-map $< -o figures/fig-9-inspection-time.png

fig-4.2: tables/ch4_tailchase.h5
	$(CLI) figures time-map $< --group blue_plain -o figures/fig-4.2.png

fig-4.3: tables/ch4_tailchase.h5
	$(CLI) figures time-map $< --group red -o figures/fig-4.3.png

fig-4.2-ch7noise: tables/fig4_tailchase_ch7noise.h5
	$(CLI) figures time-map $< --group blue -o figures/fig-4.2-ch7noise.png

fig-4.3-ch7noise: tables/fig4_tailchase_ch7noise.h5
	$(CLI) figures time-map $< --group red -o figures/fig-4.3-ch7noise.png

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

figures: fig-9-map fig-4.2 fig-4.3 fig-4.2-ch7noise fig-4.3-ch7noise fig-7.5 fig-5.2 fig-5.3 fig-5.4 fig-8.2 fig-8.3

bench: setup
	$(BIN)/pip install --quiet -e '.[bench]'
	$(BIN)/python bench/solver.py

# tables check on every shipped table it takes (after make tables and make tables/ch11_navigation.h5)
.PHONY: bench-checks
bench-checks: setup
	$(BIN)/python bench/checks.py

# MPI ranks against threads on this machine (2 ranks), then the scaling model from the rank's rate
.PHONY: bench-mpi
bench-mpi: setup
	$(BIN)/python bench/mpi.py --points 61,101
	$(BIN)/python bench/mpi.py --problem tracking --points 80 --angle 4
	$(BIN)/python bench/mpi_model.py

.PHONY: bench-sweep
bench-sweep: setup
	$(BIN)/python bench/sweep.py

.PHONY: bench-honesty
bench-honesty: setup
	$(BIN)/python bench/honesty.py

# docs/results.md from every bench CSV under results/ (each row's date, commit and machine); a bench
# with no CSV yet is listed with the target that writes it
.PHONY: bench-report
bench-report: setup
	$(BIN)/python bench/report.py

# also numba's on-disk cache of compiled kernels (__pycache__/*.nbi, *.nbc): after a kernel moves to
# another module, a stale index naming the old module cannot be read back
clean:
	rm -rf tables figures results
	find dubins_nav -name '*.nbi' -delete -o -name '*.nbc' -delete

# Chapters 6 and 9: N blues inspect M stochastic reds on the min-max assignment (9.20), sequential vs
# dynamic re-assignment (9.27) on the same red trajectories. Start poses: configs/ch9_team_*.yaml (our
# choice, like Figs. 9.7A / 9.10). fig-6.5 also writes fig-6.6 (= Figs. 9.7 / 9.8): seed 29 is a run
# with two switches before the first inspection, as in the text's example. The studies run 1000 times.
.PHONY: fig-6.5 fig-9.9 fig-9.11 study-2v3
TEAM_RUNS ?= 1000
fig-6.5: tables/ch9_inspection.h5
	@mkdir -p figures
	$(CLI) simulate inspection configs/ch9_team_2v3.yaml --seed 29 -o results/fig-6.5 -q
	cp results/fig-6.5/trajectories_dynamic.png figures/fig-6.5.png
	cp results/fig-6.5/assignment_dynamic.png figures/fig-6.6.png
	cp results/fig-6.5/series.csv figures/fig-6.5.csv

fig-9.9: tables/ch9_inspection.h5
	@mkdir -p figures
	$(CLI) simulate inspection configs/ch9_team_3v3.yaml --runs $(TEAM_RUNS) --seed 0 -o results/fig-9.9
	cp results/fig-9.9/study.png figures/fig-9.9.png
	cp results/fig-9.9/study.csv figures/fig-9.9.csv

fig-9.11: tables/ch9_inspection.h5
	@mkdir -p figures
	$(CLI) simulate inspection configs/ch9_team_3v6.yaml --runs $(TEAM_RUNS) --seed 0 -o results/fig-9.11
	cp results/fig-9.11/study.png figures/fig-9.11.png
	cp results/fig-9.11/study.csv figures/fig-9.11.csv

# the same study for the illustrative example (2 blues, 3 reds; the text shows no histogram of it)
study-2v3: tables/ch9_inspection.h5
	$(CLI) simulate inspection configs/ch9_team_2v3.yaml --runs $(TEAM_RUNS) --seed 0 -o results/study-2v3

figures: fig-6.5 fig-9.9 fig-9.11

# Chapters 5 and 8: a UAV to a waypoint among Brownian obstacles on the composed look-ahead
# (5.38) / (8.38)-(8.41) (dubins_nav/control/composition.py). Single runs: Figs. 5.5, 5.6, 8.4
# (fig-8.4 also draws the variant with each obstacle's hazard V_o - T_o in place of V_o:
# figures/fig-8.4-hazard.png). fig-8.5: the section 8.7 study, STUDY_RUNS runs for each N with the
# no-control reference on the same worlds, then the table and bar chart.
.PHONY: fig-5.5 fig-5.6 fig-8.4 fig-8.5 fig-8.5-hazard bench-obstacles
PLANAR_TABLES := tables/ch5_waypoint.h5 tables/ch5_obstacle.h5 tables/ch8_waypoint_wind.h5 tables/ch8_obstacle_safe.h5
tables: $(PLANAR_TABLES)
tables/ch5_waypoint.h5 tables/ch8_waypoint_wind.h5: tables/%.h5: configs/%.yaml | setup
	$(CLI) solve waypoint $< -o $@ -q
tables/ch5_obstacle.h5 tables/ch8_obstacle_safe.h5: tables/%.h5: configs/%.yaml | setup
	$(CLI) solve obstacle $< -o $@ -q

STUDY_RUNS ?= 1000
STUDY_WORKERS ?= 2
define single_run
	@mkdir -p figures
	$(CLI) simulate obstacles $(1) -o results/$(2) -q $(3)
	cp results/$(2)/snapshots.png figures/$(2).png
	cp results/$(2)/series.csv figures/$(2).csv
endef

fig-5.5: configs/ch5_fig5.5.yaml tables/ch5_waypoint.h5 tables/ch5_obstacle.h5
	$(call single_run,$<,fig-5.5)

fig-5.6: configs/ch5_fig5.6.yaml tables/ch5_waypoint.h5 tables/ch5_obstacle.h5
	$(call single_run,$<,fig-5.6)

fig-8.4: configs/ch8_fig8.4.yaml tables/ch8_waypoint_wind.h5 tables/ch8_obstacle_safe.h5
	$(call single_run,$<,fig-8.4)
	$(call single_run,$<,fig-8.4-hazard,--set obstacle_value=hazard)

results/ch8_study_N%/summary.csv: configs/ch8_study.yaml tables/ch8_waypoint_wind.h5 tables/ch8_obstacle_safe.h5 | setup
	$(CLI) simulate obstacles $< --runs $(STUDY_RUNS) --workers $(STUDY_WORKERS) --seed 85 \
	    --set random.count=$* -o results/ch8_study_N$* -q

fig-8.5: results/ch8_study_N100/summary.csv results/ch8_study_N200/summary.csv results/ch8_study_N400/summary.csv
	$(CLI) figures collisions $(patsubst %/summary.csv,%,$^) -o figures/fig-8.5.png --csv results/ch8_collisions.csv

# The same study with each obstacle's hazard V_o - T_o in place of V_o (time counted once, as in (8.12)).
results/ch8_study_hazard_N%/summary.csv: configs/ch8_study.yaml tables/ch8_waypoint_wind.h5 tables/ch8_obstacle_safe.h5 | setup
	$(CLI) simulate obstacles $< --runs $(STUDY_RUNS) --workers $(STUDY_WORKERS) --seed 85 \
	    --set random.count=$* --set obstacle_value=hazard -o results/ch8_study_hazard_N$* -q

fig-8.5-hazard: results/ch8_study_hazard_N100/summary.csv results/ch8_study_hazard_N200/summary.csv results/ch8_study_hazard_N400/summary.csv
	$(CLI) figures collisions $(patsubst %/summary.csv,%,$^) -o figures/fig-8.5-hazard.png --csv results/ch8_collisions_hazard.csv

bench-obstacles: tables/ch8_waypoint_wind.h5 tables/ch8_obstacle_safe.h5
	$(BIN)/python bench/obstacles.py

figures: fig-5.5 fig-5.6 fig-8.4 fig-8.5

# Chapters 4 and 7: duels (section 4.6) and intercepts among 4 reds (section 7.5); the single-run
# figures on the chapter 7 tables (tables/ch7_tailchase.h5: groups blue = u_B^S, blue_plain = u_B^*,
# red = u_R^*), whose runs were chosen there (with sigma = 10 every heading is a random walk).
# fig-4.6: run DUEL_RUN of the duel Monte Carlo with seed DUEL_SEED, where R takes B's tail when B
# flies u_B^* (a) and not when B flies u_B^S (b), the same start and noise; fig-4.7: a run in which
# B on u_B^S takes R's tail after several turns. fig-7.6/7.7/7.8 come from one run.
.PHONY: fig-4.6 fig-4.7 fig-7.5-vr075 fig-7.6 fig-7.7 fig-7.8 duel-mc duel-mc-ch7noise duel-mc-vr075 intercept-mc bench-sim
DUEL_SEED ?= 0
DUEL_RUN ?= 48
DUEL47_RUN ?= 81
MC_RUNS ?= 1000
MC_WORKERS ?= 2
fig-4.6: configs/ch4_duel_mc_ch7noise.yaml tables/ch7_tailchase.h5
	@mkdir -p figures
	$(CLI) simulate duel $< --seed $(DUEL_SEED) --replay $(DUEL_RUN) --set blue_avoids=false -o results/fig-4.6a -q
	$(CLI) simulate duel $< --seed $(DUEL_SEED) --replay $(DUEL_RUN) --set blue_avoids=true -o results/fig-4.6b -q
	cp results/fig-4.6a/snapshots.png figures/fig-4.6a.png
	cp results/fig-4.6a/series.csv figures/fig-4.6a.csv
	cp results/fig-4.6b/snapshots.png figures/fig-4.6b.png
	cp results/fig-4.6b/series.csv figures/fig-4.6b.csv

fig-4.7: configs/ch4_duel_mc_ch7noise.yaml tables/ch7_tailchase.h5
	@mkdir -p figures
	$(CLI) simulate duel $< --seed $(DUEL_SEED) --replay $(DUEL47_RUN) --set blue_avoids=true -o results/fig-4.7 -q
	cp results/fig-4.7/snapshots.png figures/fig-4.7.png
	cp results/fig-4.7/series.csv figures/fig-4.7.csv

fig-7.5-vr075: tables/ch7_tailchase_vr075.h5
	$(CLI) figures avoid-map $< -o figures/fig-7.5-vr075.png

results/fig-7.6/series.csv: configs/ch7_fig7.6.yaml tables/ch7_tailchase.h5 | setup
	$(CLI) simulate intercept $< --seed 5 -o results/fig-7.6 -q

fig-7.6 fig-7.7 fig-7.8: results/fig-7.6/series.csv
	@mkdir -p figures
	cp results/fig-7.6/snapshots.png figures/fig-7.6.png
	cp results/fig-7.6/times.png figures/fig-7.7.png
	cp results/fig-7.6/controls.png figures/fig-7.8.png
	for f in 7.6 7.7 7.8; do cp results/fig-7.6/series.csv figures/fig-$$f.csv; done

# the chapters' claims as Monte Carlo studies (summary.csv per run, aggregate.csv, outcomes.png);
# duel-mc: section 4.6 on chapter 4's own table (sigma = 10); duel-mc-ch7noise on chapter 7's
duel-mc: configs/ch4_duel_mc.yaml tables/ch4_tailchase.h5
	$(CLI) simulate duel $< --runs $(MC_RUNS) --workers $(MC_WORKERS) --seed $(DUEL_SEED) --set blue_avoids=true -o results/ch4_duel_avoid
	$(CLI) simulate duel $< --runs $(MC_RUNS) --workers $(MC_WORKERS) --seed $(DUEL_SEED) --set blue_avoids=false -o results/ch4_duel_plain

duel-mc-ch7noise: configs/ch4_duel_mc_ch7noise.yaml tables/ch7_tailchase.h5
	$(CLI) simulate duel $< --runs $(MC_RUNS) --workers $(MC_WORKERS) --seed $(DUEL_SEED) --set blue_avoids=true -o results/ch4_duel_ch7noise_avoid
	$(CLI) simulate duel $< --runs $(MC_RUNS) --workers $(MC_WORKERS) --seed $(DUEL_SEED) --set blue_avoids=false -o results/ch4_duel_ch7noise_plain

# the more competitive pair of section 7.5 (v_R = 0.075), where the avoidance matters most
duel-mc-vr075: configs/ch4_duel_mc_ch7noise.yaml tables/ch7_tailchase_vr075.h5
	$(CLI) simulate duel $< --runs $(MC_RUNS) --workers $(MC_WORKERS) --seed $(DUEL_SEED) --set table=tables/ch7_tailchase_vr075.h5 --set blue_avoids=true -o results/ch4_duel_vr075_avoid
	$(CLI) simulate duel $< --runs $(MC_RUNS) --workers $(MC_WORKERS) --seed $(DUEL_SEED) --set table=tables/ch7_tailchase_vr075.h5 --set blue_avoids=false -o results/ch4_duel_vr075_plain

intercept-mc: configs/ch7_intercept_mc.yaml tables/ch7_tailchase.h5
	$(CLI) simulate intercept $< --runs $(MC_RUNS) --workers $(MC_WORKERS) --seed 0 -o results/ch7_intercept_lookahead
	$(CLI) simulate intercept $< --runs $(MC_RUNS) --workers $(MC_WORKERS) --seed 0 --set controller=nearest -o results/ch7_intercept_nearest

# bench-sim: also runs/s of every scenario's study (BENCH_SIM_RUNS each; a missing table is reported as skipped)
BENCH_SIM_RUNS ?= 200
bench-sim: tables/ch7_tailchase.h5
	$(BIN)/python bench/simulation.py --study-runs $(BENCH_SIM_RUNS) --workers $(MC_WORKERS)

figures: fig-4.6 fig-4.7 fig-7.5-vr075 fig-7.6 fig-7.7 fig-7.8

# Chapter 11: the 4-D waypoint-and-obstacle table (101 x 72 x 101 x 72 = 52.9 M cells, solved on its
# mirror half; its memory and time in docs/navigation.md) and its scenarios. NAV_TABLE picks the table the figures use:
# `make tables/ch11_navigation_small.h5` solves a smaller 41 x 36 x 41 x 36 one for
# trying them (make fig-11.6 NAV_TABLE=tables/ch11_navigation_small.h5 NAV_RUNS=50).
# Figs. 11.6-11.8: NAV_RUNS runs per noise level, run k with N = 2, 4, ..., 50 as k mod 25 (5000 =
# 200 per N), each flying BFS, DFS and BFSC on the same world and obstacle motion; study-11-full
# repeats it with the text's full search (n_max = 5, 5 actions).
.PHONY: fig-11.3 fig-11.4 fig-11.5 fig-11.6 fig-11.7 fig-11.8 study-11-full bench-navigation
NAV_TABLE ?= tables/ch11_navigation.h5
NAV_RUNS ?= 5000
NAV_WORKERS ?= 2
tables/ch11_navigation.h5: configs/ch11_navigation.yaml | setup
	$(CLI) solve navigation $< -o $@
tables/ch11_navigation_small.h5: configs/ch11_navigation.yaml | setup
	$(CLI) solve navigation $< -o $@ -q --set grid.r_w.points=41 --set grid.r_o.points=41 \
	    --set grid.phi_w.step=10*deg --set grid.phi_o.step=10*deg --set solver.tol=1e-4

# the random scene of Fig. 11.5 is one draw of 24 moving obstacles: seed 1 is the first that the
# UAV flies through, as in the text's figure; over seeds 0-29 it reached in 21 and collided in 9
# (seed 0 at 36.5 s; docs/navigation.md). The stationary scenes do not depend on the seed.
FIG_SEED_11.3 := 0
FIG_SEED_11.4 := 0
FIG_SEED_11.5 := 1
fig-11.3 fig-11.4 fig-11.5: fig-%: configs/ch11_fig%.yaml $(NAV_TABLE)
	@mkdir -p figures
	$(CLI) simulate navigation $< --seed $(FIG_SEED_$*) --set table=$(NAV_TABLE) -o results/$@ -q
	cp results/$@/snapshots.png figures/$@.png
	cp results/$@/search.png figures/$@-search.png
	cp results/$@/series.csv figures/$@.csv

results/ch11_study_s%/summary.csv: configs/ch11_study.yaml $(NAV_TABLE) | setup
	$(CLI) simulate navigation $< --runs $(NAV_RUNS) --workers $(NAV_WORKERS) --seed 116 \
	    --set obstacle_sigma=$* --set table=$(NAV_TABLE) -o results/ch11_study_s$*

define nav_study_figure
	@mkdir -p figures
	cp $(dir $<)study.png figures/$@.png
	cp $(dir $<)study.csv figures/$@.csv
endef
fig-11.6: results/ch11_study_s0.039/summary.csv
	$(nav_study_figure)
fig-11.7: results/ch11_study_s0.0273/summary.csv
	$(nav_study_figure)
fig-11.8: results/ch11_study_s0.0039/summary.csv
	$(nav_study_figure)

study-11-full: configs/ch11_study.yaml $(NAV_TABLE)
	$(CLI) simulate navigation $< --runs $(NAV_RUNS) --workers $(NAV_WORKERS) --seed 116 \
	    --set table=$(NAV_TABLE) --set search.n_max=5 --set "search.actions=[-1, -0.5, 0, 0.5, 1]" \
	    -o results/ch11_study_full_s0.039

bench-navigation: $(NAV_TABLE)
	$(BIN)/python bench/navigation.py --table $(NAV_TABLE)

figures: fig-11.3 fig-11.4 fig-11.5 fig-11.6 fig-11.7 fig-11.8
# Chapter 10: a UAV orbits a ground target among buildings and avoids their shadows (10.27) on the
# 4-D tracking table, against the orbit table that ignores them (configs/ch10_*.yaml, docs/tracking.md).
# The 4-D table (configs/ch10_tracking.yaml) prints its memory and time estimate first; the orbit
# table is the (r_T, phi_T) problem of the same model on a finer grid (0.5 m, 1 degree; seconds).
# fig-10.7: URBAN_RUNS runs, N_B = 1..8 cycled (400 = the text's 50 per N_B), both controllers.
.PHONY: fig-10.4 fig-10.5 fig-10.6 fig-10.7 bench-shadows
CH10_TABLES := tables/ch10_tracking.h5 tables/ch10_orbit.h5
URBAN_RUNS ?= 400
tables: $(CH10_TABLES)
tables/ch10_tracking.h5: configs/ch10_tracking.yaml | setup
	$(CLI) solve tracking $< -o $@
# the text's 907 M cells (not part of `make tables`): `--dry-run` first prints its memory and time
.PHONY: table-ch10-paper
table-ch10-paper: tables/ch10_tracking_paper.h5
tables/ch10_tracking_paper.h5: configs/ch10_tracking_paper.yaml | setup
	$(CLI) solve tracking $< --dry-run
	$(CLI) solve tracking $< -o $@
tables/ch10_orbit.h5: configs/ch10_tracking.yaml | setup
	$(CLI) solve tracking $< -o $@ -q --set table=orbit --set solver.coarse_levels=2 \
	    --set grid.r_T.points=321 --set grid.phi_T.step=1*deg

define urban_run
	@mkdir -p figures
	$(CLI) simulate urban $(1) -o results/$(2) -q
	cp results/$(2)/$(3) figures/$(2).png
	cp results/$(2)/series.csv figures/$(2).csv
endef

fig-10.4: configs/ch10_urban.yaml $(CH10_TABLES)
	$(call urban_run,$<,fig-10.4,shadows.png)

fig-10.5: configs/ch10_fig10.5.yaml $(CH10_TABLES)
	$(call urban_run,$<,fig-10.5,snapshots.png)

fig-10.6: configs/ch10_fig10.6.yaml $(CH10_TABLES)
	$(call urban_run,$<,fig-10.6,snapshots.png)

fig-10.7: configs/ch10_fig10.7.yaml $(CH10_TABLES)
	@mkdir -p figures
	$(CLI) simulate urban $< --runs $(URBAN_RUNS) --workers $(STUDY_WORKERS) --seed 107 -o results/fig-10.7
	cp results/fig-10.7/study.png figures/fig-10.7.png
	cp results/fig-10.7/study.csv figures/fig-10.7.csv

bench-shadows: setup
	$(BIN)/python bench/shadows.py

figures: fig-10.4 fig-10.5 fig-10.6 fig-10.7

# controllers as a library (docs/control.md): decision latency; paper tables where present, else tiny stand-ins
.PHONY: bench-latency
bench-latency: setup
	$(BIN)/python bench/latency.py
