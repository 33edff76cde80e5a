# Set-up and entry points for a fresh checkout. The project's own virtualenv lives in .venv.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: demo test clean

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

clean:
	rm -rf $(VENV) out build
