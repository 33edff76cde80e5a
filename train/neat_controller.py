"""A NEAT genome as the controller the robot runs: LiDAR millimetres in, servo counts out.

Bit for bit what the export puts on the chip, with the export's own controller layer: an
affine genome (the paper's and the nav configs) as ``snake-export --fold-affine`` writes it
(``export.runtime.FoldedNet``), one with nonlinear nodes (``train/configs/nav-relu.ini``) as
the table-driven C evaluates it (``export.runtime.TableNet``).
"""

from __future__ import annotations

import neat
import numpy as np

from snakeneat import contract
from snakeneat.export.plan import build_plan
from snakeneat.export.runtime import FoldedNet, TableNet, layer_of
from snakeneat.task import TaskConfig


class NeatController:
    name = "neat"

    def __init__(self, genome, neat_config: neat.Config, task: TaskConfig):
        self.genome, self.neat_config = genome, neat_config
        plan = build_plan(genome, neat_config)
        self.net = FoldedNet(plan) if plan.affine else TableNet(plan)
        self.layer = layer_of(task)
        self.max_range_mm = task.lidar.max_range_mm
        self.nav = task.inputs.set == "nav"
        self.reset()

    def reset(self) -> None:
        self.ctrl = self.layer.Controller(net=self.net)

    def step_counts(self, scan_mm: np.ndarray, heading_counts: int, goal=None) -> list[int]:
        if self.nav:  # the layer computes the sector and goal inputs itself, as the C does
            return self.ctrl.step(scan_mm, int(heading_counts), goal)
        return self.ctrl.step(scan_mm, int(heading_counts), inputs=contract.scan_to_inputs(scan_mm, self.max_range_mm))

    @property
    def telemetry(self) -> tuple[float, float]:
        return self.ctrl.omega, self.ctrl.phi0
