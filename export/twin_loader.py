"""Load an exported float32 twin (controller_twin.py) and drive the simulator with it.

The twin takes the same quantised inputs the bus carries (the 120 used ranges in mm, the
BODY_HEADING counts and, for the nav input set, GOAL_VECTOR) and returns the same int16 servo counts the firmware sends, so
``snake-eval --controller twin:PATH`` is the software-in-the-loop run without the bus.
"""

from __future__ import annotations

import importlib.util
import itertools
import json
from pathlib import Path

_counter = itertools.count()


def load_twin_module(path: str | Path):
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such twin (snake-export writes controller_twin.py beside controller.c)")
    spec = importlib.util.spec_from_file_location(f"snake_twin_{next(_counter)}", path)
    if spec is None or spec.loader is None:
        raise ValueError(f"{path}: not a Python file")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if not hasattr(module, "Controller") or not hasattr(module, "net_eval"):
        raise ValueError(f"{path}: not a controller twin (no Controller class; exported with --net-only?)")
    return module


def twin_task(module) -> dict:
    """The task config (``to_dict`` form) the twin was exported for."""
    if not hasattr(module, "TASK_JSON"):
        raise ValueError(f"{module.__file__}: the twin does not record its task (exported by an older snake-export): re-export it")
    return json.loads(module.TASK_JSON)


class TwinController:
    """A controller whose output is servo counts, not (omega, phi0)."""

    name = "twin"

    def __init__(self, path: str | Path):
        self.module = load_twin_module(path)
        self.path = str(path)
        self.reset()

    def reset(self) -> None:
        self.ctrl = self.module.Controller()

    def step_counts(self, scan_mm, heading_counts: int, goal=None) -> list[int]:
        return self.ctrl.step([int(v) for v in scan_mm], int(heading_counts), goal)

    @property
    def telemetry(self) -> tuple[float, float]:
        return self.ctrl.omega, self.ctrl.phi0
