"""A NEAT genome as the controller the robot runs: LiDAR millimetres in, servo counts out.

Bit for bit what the export puts on the chip, with the export's own controller layer: an
affine genome (the paper's and the nav configs) as ``snake-export --fold-affine`` writes it
(``export.runtime.FoldedNet``), one with nonlinear nodes (``train/configs/nav-relu.ini``) as
the table-driven C evaluates it (``export.runtime.TableNet``).

Once a genome has run ``COMPILE_AFTER_STEPS`` steps, its next episode runs the exported C
itself, compiled for the host (``CompiledController``), where gcc exists: the same bits,
several times faster than the float32 twin. A build costs about as much as that many twin
steps, so genomes that run a few short episodes (the tests, most of stage 1) never pay it.
"""

from __future__ import annotations

import neat
import numpy as np

from snakeneat import contract
from snakeneat.export.plan import build_plan
from snakeneat.export.runtime import FoldedNet, TableNet, layer_of
from snakeneat.task import TaskConfig
from snakeneat.train.compiled_controller import CompiledController

COMPILE_AFTER_STEPS = 600


class NeatController:
    name = "neat"

    def __init__(self, genome, neat_config: neat.Config, task: TaskConfig, compile_after: int | None = COMPILE_AFTER_STEPS):
        """``compile_after``: steps after which the exported C takes over (None: never)."""
        self.genome, self.neat_config, self.task = genome, neat_config, task
        self.plan = build_plan(genome, neat_config)
        self.net = FoldedNet(self.plan) if self.plan.affine else TableNet(self.plan)
        self.layer = layer_of(task)
        self.max_range_mm = task.lidar.max_range_mm
        self.nav = task.inputs.set == "nav"
        self.compile_after = compile_after
        self.compiled: CompiledController | None = None
        self.steps = 0
        self.reset()

    def reset(self) -> None:
        if self.compiled is None and self.compile_after is not None and self.steps >= self.compile_after:
            self.compiled = CompiledController.build(self.plan, self.task)
            self.compile_after = None  # built, or no compiler: asked once
        if self.compiled is not None:
            self.compiled.reset()
        else:
            self.ctrl = self.layer.Controller(net=self.net)

    def step_counts(self, scan_mm: np.ndarray, heading_counts: int, goal=None) -> list[int]:
        self.steps += 1
        if self.compiled is not None:
            return self.compiled.step(scan_mm, int(heading_counts), goal)
        if self.nav:  # the layer computes the sector and goal inputs itself, as the C does
            return self.ctrl.step(scan_mm, int(heading_counts), goal)
        return self.ctrl.step(scan_mm, int(heading_counts), inputs=contract.scan_to_inputs(scan_mm, self.max_range_mm))

    @property
    def telemetry(self) -> tuple[float, float]:
        return self.compiled.telemetry if self.compiled is not None else (self.ctrl.omega, self.ctrl.phi0)
