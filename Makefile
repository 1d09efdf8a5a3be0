# wallimpact: every target installs what it needs into .venv first (a fresh machine has
# only Python 3.11, pip and gcc).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: install run table1 table1-air table1-with-air table1-vof-paper table1-vof-split vof-cfl-spread table1-paper study impact-study air-study air-study-replicas air-scale figures docs test test-slow bench lint clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test,dask]'
	touch $(STAMP)

install: $(STAMP)

## The main job for now: the paper's scene, one case (configs/quickstart.yaml).
run: $(STAMP)
	$(BIN)/wallimpact run --config configs/quickstart.yaml --out results/runs

## The main job: the paper's 114 cases (Table 1, Figure 7) at the default resolution (about 45 min
## on 2 cores; Figure 7's error bars: the GCI of the impact-stage study, results/impact_stage).
GCI := results/impact_stage/gci.csv
## With trapped air: the error bars of each solver's cases from its own air study (make air-study);
## at +25 deg, the nearest study scene of +5 to +30 deg, from the replicated ladder (make
## air-study-replicas: the uncertainty of one run, the GCI of the levels' means plus their spread).
AIR_GCI := --uncertainty results/air_study/gci.csv --uncertainty results/air_study_sph/gci.csv \
	--uncertainty results/air_study_sph_fine/gci.csv --uncertainty results/air_study_sph_replicas/gci.csv \
	--uncertainty results/air_study_vof_replicas/gci.csv
table1: $(STAMP)
	$(BIN)/wallimpact sweep configs/table1.yaml --out results --uncertainty $(GCI)

## The alpha > 0 half of Table 1 with trapped air, both solvers (54 cases): results/table1_air/.
table1-air: $(STAMP)
	$(BIN)/wallimpact sweep configs/table1_air.yaml --out results --uncertainty $(GCI) $(AIR_GCI)

## Table 1 with trapped air at alpha > 0 (after make table1 and make table1-air): the report of a folder
## that links make table1's alpha <= 0 cases and make table1-air's cases, both solvers: results/table1_with_air/.
table1-with-air: $(STAMP)
	rm -rf results/table1_with_air/cases && mkdir -p results/table1_with_air/cases
	ln -s "$(CURDIR)"/results/table1/cases/*_a-*.h5 "$(CURDIR)"/results/table1/cases/*_a+0.h5 results/table1_with_air/cases/
	ln -s "$(CURDIR)"/results/table1_air/cases/*.h5 results/table1_with_air/cases/
	$(BIN)/wallimpact report results/table1_with_air --uncertainty $(GCI) $(AIR_GCI)

## The VOF half of Table 1 at the paper's Flow3D settings, dx 0.01 m, c0 1400 m/s (about an hour on 2 cores):
## results/table1_vof_paper/.
table1-vof-paper: $(STAMP)
	$(BIN)/wallimpact sweep configs/table1_vof_paper.yaml --out results --uncertainty $(GCI)

## The same with the split-explicit VOF step (vof.pressure: split), compared case by case with the
## explicit step's results: results/table1_vof_split/.
table1-vof-split: $(STAMP)
	$(BIN)/wallimpact sweep configs/table1_vof_split.yaml --out results --uncertainty $(GCI)
	$(BIN)/wallimpact compare results/table1_vof_paper results/table1_vof_split

## How far the explicit step's own results move with its time step (cfl 0.45, 0.48, 0.52, 0.55 on the nine
## study scenes, about 50 min), and the split step against the explicit one within that spread.
vof-cfl-spread: $(STAMP)
	for c in 045 048 052 055; do $(BIN)/wallimpact sweep configs/vof_paper_cfl$$c.yaml --out results || exit 1; done
	$(BIN)/wallimpact compare results/table1_vof_paper results/table1_vof_split \
		--spread results/vof_paper_cfl045 --spread results/vof_paper_cfl048 \
		--spread results/vof_paper_cfl052 --spread results/vof_paper_cfl055

## The same at the paper's resolution (days of CPU on 2 cores).
table1-paper: $(STAMP)
	$(BIN)/wallimpact sweep configs/table1_paper.yaml --out results

## The speed-accuracy study (about 4.5 h on 2 cores from nothing; resumable): results/tradeoff/.
study: $(STAMP)
	$(BIN)/wallimpact study configs/tradeoff.yaml --out results

## The impact-stage peak's convergence and c0 study behind Table 1's error bars: results/impact_stage/.
impact-study: $(STAMP)
	$(BIN)/wallimpact study configs/impact_stage.yaml --out results

## The same with trapped air at alpha > 0: results/air_study/ (VOF, about 20 min), results/air_study_sph/
## (SPH, about 6 min) and results/air_study_sph_fine/ (SPH at 2 m/s one level finer, about 40 min).
air-study: $(STAMP)
	$(BIN)/wallimpact study configs/air_study.yaml --out results
	$(BIN)/wallimpact study configs/air_study_sph.yaml --out results
	$(BIN)/wallimpact study configs/air_study_sph_fine.yaml --out results

## Both solvers at +25 deg, where one run a resolution does not converge: each level of the ladder
## 0.02 / 0.01 / 0.005 m at 2 and 6 m/s run three times (sph.cfl 0.24, 0.25, 0.26; vof.cfl 0.48, 0.5,
## 0.52), the GCI of the means (results/air_study_sph_replicas/, about 1 h;
## results/air_study_vof_replicas/, about 10 min).
air-study-replicas: $(STAMP)
	$(BIN)/wallimpact study configs/air_study_sph_replicas.yaml --out results
	$(BIN)/wallimpact study configs/air_study_vof_replicas.yaml --out results

## The trapped air's scale and thermodynamics at +25/+35/+45 deg (after make table1-air): the scene
## 10 times larger by Froude similarity (air.p_atm / 10) and isothermal air (air.gamma = 1), both
## solvers, each compared case by case with make table1-air's (about 20 min each on 2 cores).
air-scale: $(STAMP)
	$(BIN)/wallimpact sweep configs/air_prototype10.yaml --out results
	$(BIN)/wallimpact sweep configs/air_isothermal.yaml --out results
	$(BIN)/wallimpact compare results/table1_air results/air_prototype10
	$(BIN)/wallimpact compare results/table1_air results/air_isothermal

## The paper's Figures 5 and 6: pressure fields of both solvers at v0 = 2 m/s, alpha = +-45 deg.
FRAME_TIMES ?= 0.02,0.05,0.1,0.2
figures: $(STAMP)
	$(BIN)/wallimpact sweep configs/figure5.yaml --out results --no-report
	$(BIN)/wallimpact frames results/figure5/cases/sph.h5 results/figure5/cases/vof.h5 --times $(FRAME_TIMES) --xlim -1.5,1 --out results/figure5/figure5.png
	$(BIN)/wallimpact sweep configs/figure6.yaml --out results --no-report
	$(BIN)/wallimpact frames results/figure6/cases/sph.h5 results/figure6/cases/vof.h5 --times $(FRAME_TIMES) --xlim -1.5,1 --out results/figure6/figure6.png

## The test suite (coarse verification cases; a few minutes on 2 cores).
test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

## Speed: SPH particle-steps/s (time split per step) and VOF cell-steps/s, on 1 and all threads.
bench: $(STAMP)
	$(BIN)/python bench/bench_sph.py
	$(BIN)/python bench/bench_vof.py --whole
	$(BIN)/python bench/bench_air.py
	$(BIN)/python bench/bench_air.py --v0 6 --repeats 2
	$(BIN)/python bench/bench_air.py --solver sph --repeats 2
	$(BIN)/python bench/bench_checkpoint.py
	$(BIN)/python bench/bench_checkpoint.py --solver vof

## Regenerate configs/default.yaml and the README's config reference from the schema.
docs: $(STAMP)
	$(BIN)/python scripts/update_docs.py

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) results/runs .pytest_cache
