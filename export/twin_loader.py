"""Load an exported float32 twin (controller_twin.py) and drive the simulator with it.

The twin takes the same quantised inputs the bus carries (the 120 used ranges in mm and the
BODY_HEADING counts) and returns the same int16 servo counts the firmware sends, so
``snake-eval --controller twin:PATH`` is the software-in-the-loop run without the bus.
"""

from __future__ import annotations

import importlib.util
import itertools
from pathlib import Path

_counter = itertools.count()


def load_twin_module(path: str | Path):
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such twin (snake-export writes controller_twin.py beside controller.c)")
    spec = importlib.util.spec_from_file_location(f"snake_twin_{next(_counter)}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if not hasattr(module, "Controller") or not hasattr(module, "net_eval"):
        raise ValueError(f"{path}: not a controller twin (no Controller class; exported with --net-only?)")
    return module


class TwinController:
    """A controller whose output is servo counts, not (omega, phi0)."""

    name = "twin"

    def __init__(self, path: str | Path):
        self.module = load_twin_module(path)
        self.path = str(path)
        self.reset()

    def reset(self) -> None:
        self.ctrl = self.module.Controller()

    def step_counts(self, scan_mm, heading_counts: int) -> list[int]:
        return self.ctrl.step([int(v) for v in scan_mm], int(heading_counts))

    @property
    def telemetry(self) -> tuple[float, float]:
        return self.ctrl.omega, self.ctrl.phi0
