# Set-up and entry points for a fresh checkout. The project's own virtualenv lives in .venv.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: demo test reproduce-nav clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e '.[test]'
	touch $(STAMP)

# The main job on the shipped defaults: the shipped controller exported, built for the host
# (and the Cortex-M4F where its toolchain exists), run over CAN against the simulated snake,
# and the paper's table with the measured figures (out/results.md, out/sil-trajectory.png).
demo: $(STAMP)
	$(VENV)/bin/python -m snakeneat.hil_sim.chain

# the tests also cover the optional Ray executor, against a local Ray instance
$(VENV)/.ray-installed: $(STAMP)
	$(VENV)/bin/pip install --quiet -e '.[test,ray]'
	touch $@

test: $(STAMP) $(VENV)/.ray-installed
	$(VENV)/bin/python -m pytest -q tests

# models/nav from nothing, by the commands of models/nav/PROVENANCE.md (45-56 minutes on
# 2 cores): three stages, the two selections, the stores at the deployment task, then a byte
# comparison with the shipped files. Each stage resumes from its checkpoint when run again.
NAV_OUT ?= runs/reproduce-nav
TRAIN := $(VENV)/bin/snake-train --every-start --resample-starts all --checkpoint-every 1 --workers 2 --accumulate --resume
TRAIN_NAV := $(TRAIN) --task nav-near --config train/configs/nav.ini
STORE := $(VENV)/bin/python -m snakeneat.genome_io
reproduce-nav: $(STAMP)
	$(TRAIN_NAV) --score goal --starts 6 --collision-penalty 0.05 --generations 14 --seed 1 --out $(NAV_OUT)/stage1
	$(TRAIN_NAV) --init-from $(NAV_OUT)/stage1/best.json --score clean --episode-offset 1000 --starts 2 \
	  --train-layouts 3 --jitter 0.1,10 --range-noise-mm 10 --generations 18 --seed 2 --out $(NAV_OUT)/stage2
	$(VENV)/bin/snake-train pick $(NAV_OUT)/stage2/generations/0012.json@nav-brisk $(NAV_OUT)/stage2/best.pkl@nav-brisk \
	  $(NAV_OUT)/stage2/generations/0017.json@nav-brisk $(NAV_OUT)/stage2/best.pkl@nav-gentle \
	  --starts 20 --layouts 10 --workers 2 --out $(NAV_OUT)/pick-stage2
	$(STORE) $(NAV_OUT)/stage2/generations/0017.json $(NAV_OUT)/stage2-model --task nav-brisk
	cmp $(NAV_OUT)/stage2-model/best.json models/nav-v7/best.json
	$(TRAIN) --task nav-brisk --config train/configs/nav-relu.ini --init-from $(NAV_OUT)/stage2-model/best.json \
	  --score clean --episode-offset 3000 --starts 2 --train-layouts 3 --jitter 0.1,10 --range-noise-mm 10 \
	  --generations 15 --seed 3 --out $(NAV_OUT)/stage3
	$(VENV)/bin/snake-train pick $(foreach g,0006 0007 0008 0010 0012 0013,$(NAV_OUT)/stage3/generations/$(g).json) \
	  --starts 20 --layouts 10 --workers 2 --out $(NAV_OUT)/pick-stage3
	$(STORE) $(NAV_OUT)/stage3/generations/0006.json $(NAV_OUT)/model
	cmp $(NAV_OUT)/model/best.pkl models/nav/best.pkl && cmp $(NAV_OUT)/model/best.json models/nav/best.json
	@echo "reproduce-nav: $(NAV_OUT)/model is models/nav, byte for byte"

clean:
	rm -rf $(VENV) out build
