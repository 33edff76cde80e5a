# Set-up and entry points for a fresh checkout. The project's own virtualenv lives in .venv.
# make demo           the main job on the shipped controller: export, build, measure, SIL, PIL and
#                     the paper's table (out/results.md); MODEL=GENOME QUANTIZE=int8 BOARD=m3 runs
#                     another controller, in int8, with another board in the loop
# make test           the test suite, on every core (the optional extras installed first: Ray, PPO)
# make reproduce-nav  recipes/nav.toml from nothing, then a byte comparison with models/nav-recipe
# make clean          the virtualenv, out/ and build/ removed
# make help           this list (make -C firmware help: the firmware's targets)
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: demo test reproduce-nav clean help

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e '.[test]'
	touch $(STAMP)

# The main job on the shipped defaults: the shipped controller exported, built for the host
# (and the Cortex-M4F where its toolchain exists), run over CAN against the simulated snake,
# and the paper's table with the measured figures (out/results.md, out/sil-trajectory.png).
# MODEL=path runs another controller through the same chain (make demo
# MODEL=models/ppo-robust-contact/best.json: the PPO policy, for a target with an FPU);
# QUANTIZE=int8 exports its int8 form and BOARD=m3 (or rv32) measures and loops the Cortex-M3
# (or the RV32IMAC), a part without an FPU (make demo MODEL=models/ppo-robust-contact/best.json
# QUANTIZE=int8 BOARD=m3).
MODEL ?=
QUANTIZE ?=
BOARD ?=
demo: $(STAMP)
	$(VENV)/bin/python -m snakeneat.hil_sim.chain $(if $(MODEL),--model $(MODEL)) \
		$(if $(QUANTIZE),--quantize $(QUANTIZE)) $(if $(BOARD),--board $(BOARD))

# the tests also cover the optional Ray executor, against a local Ray instance, and the PPO
# learner (stable-baselines3 on torch==2.13.0, the CPU build)
$(VENV)/.extras-installed: $(STAMP)
	$(VENV)/bin/pip install --quiet -e '.[test,ray,rl]'
	touch $@

test: $(STAMP) $(VENV)/.extras-installed
	$(VENV)/bin/python -m pytest -q -n auto --dist loadgroup tests

# recipes/nav.toml from nothing (three stages, a selection, the store: 4.2 million control
# steps, about 30-45 minutes on 2 cores), then a byte comparison with what it gave when it
# was committed (models/nav-recipe). Run it again to resume where it stopped.
NAV_OUT ?= runs/reproduce-nav
reproduce-nav: $(STAMP)
	$(VENV)/bin/snake-train run recipes/nav.toml --out $(NAV_OUT) --workers 2 $(if $(wildcard $(NAV_OUT)/run.json),--resume)
	cmp $(NAV_OUT)/model/best.pkl models/nav-recipe/best.pkl && cmp $(NAV_OUT)/model/best.json models/nav-recipe/best.json
	@echo "reproduce-nav: $(NAV_OUT)/model is models/nav-recipe, byte for byte"

help:
	@sed -n '/^[^#]/q; s/^# \{0,1\}//p' $(firstword $(MAKEFILE_LIST))

clean:
	rm -rf $(VENV) out build
