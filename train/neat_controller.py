"""A NEAT genome as the controller the robot runs: LiDAR millimetres in, servo counts out.

For an affine genome (the paper's config) this is, bit for bit, what ``snake-export
--fold-affine`` puts on the chip: the folded network in float32 (``export.runtime.FoldedNet``)
and the export's own controller layer. Other genomes use the float32 ``FastNet`` (close to,
not bit-identical with, the exported table-driven C).
"""

from __future__ import annotations

import neat
import numpy as np

from snakeneat import contract
from snakeneat.export.plan import build_plan
from snakeneat.export.runtime import FoldedNet, layer_of
from snakeneat.task import TaskConfig
from snakeneat.train.fastnet import FastNet


class NeatController:
    name = "neat"

    def __init__(self, genome, neat_config: neat.Config, task: TaskConfig):
        self.genome, self.neat_config = genome, neat_config
        plan = build_plan(genome, neat_config)
        self.bit_exact = plan.affine
        if plan.affine:
            self.net = FoldedNet(plan)
        else:
            fast = FastNet(genome, neat_config)
            self.net = lambda x: [float(v) for v in fast.activate(x)]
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
