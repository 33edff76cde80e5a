"""Fitness of one genome: its episodes on each training layout, averaged.

Each worker process builds its environments once (``init_worker``) and reuses them for
every genome it is handed; ``evaluate`` is a module-level function so that
multiprocessing and Ray can ship it.
"""

from __future__ import annotations

import dataclasses

import neat

from snakeneat.train.config import TaskConfig
from snakeneat.train.env import SnakeEnv
from snakeneat.train.episode import run_episode
from snakeneat.train.neat_controller import NeatController


@dataclasses.dataclass(frozen=True)
class GenomeResult:
    fitness: float
    steps: int  # summed over layouts
    collisions: int
    reached: int  # layouts whose goal was reached


_WORKER: dict = {}


def init_worker(arenas: list, task: TaskConfig, neat_config: neat.Config) -> None:
    _WORKER["envs"] = [SnakeEnv(a, task, goal_radius="train") for a in arenas]
    _WORKER["task"] = task
    _WORKER["neat_config"] = neat_config


def evaluate(genome) -> GenomeResult:
    envs, task, cfg = _WORKER["envs"], _WORKER["task"], _WORKER["neat_config"]
    controller = NeatController(genome, cfg, task)
    total, steps, collisions, reached = 0.0, 0, 0, 0
    for env in envs:
        m, _ = run_episode(env, controller)
        total += m["fitness"]
        steps += m["steps"]
        collisions += m["collisions"]
        reached += int(m["reached_goal"])
    return GenomeResult(total / len(envs), steps, collisions, reached)
