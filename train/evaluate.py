"""Fitness of one genome: its episodes on each training layout and start, averaged.

Start 0 is the layout's own start; starts 1.. are fixed offsets of up to the evaluation's
jitter (+-2 cm, +-2 degrees), drawn once from ``STARTS_SEED``, the same for every genome
and generation, so a controller is selected for not depending on one exact start.

With ``resample`` the jittered starts are drawn anew for every generation (from
``STARTS_SEED`` and the generation number, so a run stays reproducible and resumable): a
genome cannot be selected for a few lucky starts, and an elite is judged again on new ones
in each generation it survives. In this chaotic contact physics a genome that reached the
goal from 3 of 5 fixed starts reached it from 1 of 10 others.

With ``nominal=False`` (``--resample-starts all``) the first start, the gate, is drawn
anew each generation as well. The layout's own start is otherwise the one start every
generation repeats, and it carries 1/K of the fitness with its goal bonus: measured, a
champion fine-tuned that way (18 generations) reached the goal from 5% of the new starts
it was scored on and 1 of 10 held-out ones, but always from the layout's own.

The jittered starts are run only for a genome that reaches the goal from the layout's own
start (the gate; ``gate=False``, ``--every-start``: always); a genome that does not is
scored on that one episode. Most of a population never reaches the goal, so this costs
little more than one start. The ranking stays the one that matters: a genome that reaches
the goal from the nominal start carries at least the goal
bonus over ``starts`` (667 of the paper's 2000 at three starts) on top of its progress,
more than the path's whole progress credit (about 370), and among those genomes the mean
over all starts ranks how robust they are.

Each worker process builds its environments once (``init_worker``) and reuses them for
every genome it is handed; ``evaluate`` is a module-level function so that
multiprocessing and Ray can ship it.
"""

from __future__ import annotations

import dataclasses

import neat
import numpy as np

from snakeneat.task import START_JITTER, TaskConfig
from snakeneat.train import seeds
from snakeneat.train.neat_controller import NeatController
from snakeneat.train.sim.arena import generate_random
from snakeneat.train.sim.env import SnakeEnv, draw_start
from snakeneat.train.sim.episode import run_episode
from snakeneat.train.sim.perturb import NAMED


@dataclasses.dataclass(frozen=True)
class TrainRule:
    """How a genome's episodes are run in training, beyond the task itself."""

    starts: int = 1  # episodes per layout: the first (the nominal start unless not nominal), then jittered ones
    resample: bool = False  # jittered starts drawn anew each generation
    nominal: bool = True  # the first start is the layout's own; False: jittered too (with resample)
    gate: bool = True  # the other starts only after the first reaches the goal; False: every start always
    jitter: tuple[float, float] = START_JITTER  # metres, degrees of the jittered starts
    score: str = "fitness"  # "fitness": the paper's; "goal", "clean": episode_score (reaching the goal, cleanly, soon)
    layouts: int = 0  # random layouts drawn anew each generation, beside the fixed arenas (seeds.train_layouts)
    range_noise_mm: float = 0.0  # Gaussian LiDAR range noise in every training episode
    collision_penalty: float = 0.1  # --score goal: subtracted per collision
    episode_offset: int = 0  # episodes of generation g are drawn as those of g + offset (a fine-tune meets new ones)
    randomise: str = "none"  # domain randomisation: a perturbation of train/sim/perturb.py NAMED, drawn per episode


@dataclasses.dataclass(frozen=True)
class GenomeResult:
    fitness: float  # the mean over the layouts run of each layout's mean over its starts
    steps: int  # summed over episodes (layouts x starts)
    collisions: int
    reached: int  # episodes that reached the goal


STARTS_SEED = 20261214
SCORES = ("fitness", "goal", "clean")

_WORKER: dict = {}


def start_offsets(count: int, generation: int | None = None, nominal: bool = True,
                  jitter: tuple[float, float] = START_JITTER) -> list[tuple[float, float, float]]:
    """The nominal start (unless not ``nominal``) and jittered ones up to ``count``: fixed, or ``generation``'s."""
    rng = np.random.default_rng(STARTS_SEED if generation is None else [STARTS_SEED, generation])
    jittered = [draw_start(rng, jitter) for _ in range(count - int(nominal))]
    return [(0.0, 0.0, 0.0)] * int(nominal) + jittered


def episode_score(env: SnakeEnv, m: dict, collision_penalty: float = 0.1, score: str = "goal") -> float:
    """``--score goal``: 2 for reaching the goal, plus the fraction of the start's distance to
    it covered, minus ``collision_penalty`` (0.1) a collision and, for a run that reached it,
    0.1 per 1,000 steps.

    ``--score clean``: the goal is worth 1 + 1 / (1 + collisions) (2 without a collision, 1.5
    with one, 1.25 with three) instead of 2 minus a penalty, so a clean run is what pays and
    no run scores below standing still: a collision penalty large enough to matter in
    ``goal`` makes a snake that never moves the safest genome (docs/experiments.md).

    Bounded per episode (unlike the paper's fitness, where one goal bonus outweighs every
    other episode), so a genome's mean over many episodes ranks how often it succeeds.
    """
    (sx, sy), (gx, gy) = env.layout.start, env.layout.goal
    d0 = max(1e-6, ((gx - sx) ** 2 + (gy - sy) ** 2) ** 0.5)
    progress = min(1.0, max(0.0, (d0 - m["final_distance_m"]) / d0))
    time_cost = 0.1e-3 * m["steps"] if m["reached_goal"] else 0.0
    if score == "clean":
        return (1.0 + 1.0 / (1 + m["collisions"])) * m["reached_goal"] + progress - time_cost
    return 2.0 * m["reached_goal"] + progress - collision_penalty * m["collisions"] - time_cost


def training_env(arena, task: TaskConfig, rule: TrainRule) -> SnakeEnv:
    """A training episode's environment: the rule's range noise and domain randomisation."""
    return SnakeEnv(arena, task, goal_radius="train", range_noise_mm=rule.range_noise_mm,
                    perturbations=NAMED[rule.randomise][1] if rule.randomise != "none" else None)


def init_worker(arenas: list, task: TaskConfig, neat_config: neat.Config, rule: TrainRule = TrainRule()) -> None:
    _WORKER["envs"] = [training_env(a, task, rule) for a in arenas]
    _WORKER["rule"] = rule
    _WORKER["task"] = task
    _WORKER["neat_config"] = neat_config
    _WORKER["generation_envs"] = (None, [])


def _generation_envs(generation: int) -> list[SnakeEnv]:
    """This generation's random training layouts, built once per worker and generation."""
    rule = _WORKER["rule"]
    gen, envs = _WORKER["generation_envs"]
    if gen != generation:
        for env in envs:
            env.close()
        envs = [training_env(generate_random(s), _WORKER["task"], rule) for s in seeds.train_layouts(generation, rule.layouts)]
        _WORKER["generation_envs"] = (generation, envs)
    return envs


def evaluate(genome, generation: int = 0) -> GenomeResult:
    task, cfg = _WORKER["task"], _WORKER["neat_config"]
    rule = _WORKER["rule"]
    generation += rule.episode_offset  # only ever used to draw this generation's episodes
    envs = _WORKER["envs"] + (_generation_envs(generation) if rule.layouts else [])
    controller = NeatController(genome, cfg, task)
    total, steps, collisions, reached = 0.0, 0, 0, 0
    starts = start_offsets(rule.starts, generation if rule.resample else None, rule.nominal, rule.jitter)
    for li, env in enumerate(envs):
        layout_total = 0.0
        for i, offset in enumerate(starts):
            m, _ = run_episode(env, controller, seed=seeds.train_episode(generation, li, i), start_offset=offset)
            layout_total += m["fitness"] if rule.score == "fitness" else episode_score(env, m, rule.collision_penalty, rule.score)
            steps += m["steps"]
            collisions += m["collisions"]
            reached += int(m["reached_goal"])
            if rule.gate and i == 0 and not m["reached_goal"]:
                break
        total += layout_total / (i + 1)
    return GenomeResult(total / len(envs), steps, collisions, reached)
