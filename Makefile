# wallimpact: every target installs what it needs into .venv first (a fresh machine has
# only Python 3.11, pip and gcc).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: install run table1 table1-paper study figures docs test test-slow bench lint clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test,dask]'
	touch $(STAMP)

install: $(STAMP)

## The main job for now: the paper's scene, one case (configs/quickstart.yaml).
run: $(STAMP)
	$(BIN)/wallimpact run --config configs/quickstart.yaml --out results/runs

## The main job: the paper's 114 cases (Table 1, Figure 7) at the default resolution.
table1: $(STAMP)
	$(BIN)/wallimpact sweep configs/table1.yaml --out results

## The same at the paper's resolution (days of CPU on 2 cores).
table1-paper: $(STAMP)
	$(BIN)/wallimpact sweep configs/table1_paper.yaml --out results

## The speed-accuracy study of part 4 (about 4.5 h on 2 cores from nothing; resumable): results/tradeoff/.
study: $(STAMP)
	$(BIN)/wallimpact study configs/tradeoff.yaml --out results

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

## Regenerate configs/default.yaml and the README's config reference from the schema.
docs: $(STAMP)
	$(BIN)/python scripts/update_docs.py

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) results/runs .pytest_cache
