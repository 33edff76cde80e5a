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

# The main job on the shipped defaults: an episode in the paper arena, metrics and figure.
demo: $(STAMP)
	$(VENV)/bin/snake-eval --controller reactive --arena paper --plot out/trajectory.png

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q tests

clean:
	rm -rf $(VENV) out build
