"""A NEAT genome as a controller: LiDAR millimetres in, (omega, phi0) out."""

from __future__ import annotations

import numpy as np
import neat

from snakeneat import contract
from snakeneat.train.config import TaskConfig
from snakeneat.train.fastnet import FastNet
from snakeneat.train.gait import map_outputs


class NeatController:
    name = "neat"

    def __init__(self, genome, neat_config: neat.Config, task: TaskConfig):
        self.net = FastNet(genome, neat_config)
        self.mapping = task.mapping
        self.max_range_mm = task.lidar.max_range_mm
        self.last_outputs = (0.0, 0.0)

    def reset(self) -> None:
        self.last_outputs = (0.0, 0.0)

    def act(self, scan_mm: np.ndarray, heading_counts: int) -> tuple[float, float]:
        o1, o2 = self.net.activate(contract.scan_to_inputs(scan_mm, self.max_range_mm))
        self.last_outputs = (float(o1), float(o2))
        return map_outputs(float(o1), float(o2), self.mapping)
