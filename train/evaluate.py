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
little more than one start. The ranking stays the one that matters: a genome that reaches the goal from the nominal start carries at least the goal
bonus over ``starts`` (667 of the paper's 2000 at three starts) on top of its progress,
more than the path's whole progress credit (about 370), and among those genomes the mean
over all starts ranks how robust they are.

``margin_m`` (``snake-train --margin-m``) makes the goal and clean scores count every time the
body comes within that distance of an obstacle as a collision (``SnakeEnv.near_events``),
while the episode still ends on real contacts: a genome is selected for the clearance it
keeps, not only for the contacts it happens to avoid.

``inflate_m`` (``snake-train --inflate-m``) trains among cylinders that much wider in radius
than the layouts' own, to the LiDAR and to the physics alike: the gaps are narrower in
training than where the controller is deployed, the way a genome trained at a wider gait
than it is deployed with keeps the difference as clearance.

``max_collisions`` (``snake-train --max-collisions``) ends training episodes earlier than
the task's limit, which evaluation keeps (the paper's 6): a genome is then selected for
reaching the goal with collisions to spare, as the goal radius of training can be stricter
than evaluation's.

Each worker process builds its environments once (``init_worker``) and reuses them for
every genome it is handed; ``evaluate`` is a module-level function so that
multiprocessing and Ray can ship it.
"""

from __future__ import annotations

import dataclasses

import neat
import numpy as np

from snakeneat.task import START_JITTER, TaskConfig
from snakeneat.train import seeds, segments
from snakeneat.train.neat_controller import NeatController
from snakeneat.train.sim.arena import generate_random
from snakeneat.train.sim.env import SnakeEnv, draw_start
from snakeneat.train.sim.episode import run_episode


@dataclasses.dataclass(frozen=True)
class TrainRule:
    """How a genome's episodes are run in training, beyond the task itself."""

    starts: int = 1  # episodes per layout: the first (the nominal start unless not nominal), then jittered ones
    resample: bool = False  # jittered starts drawn anew each generation
    nominal: bool = True  # the first start is the layout's own; False: jittered too (with resample)
    gate: bool = True  # the other starts only after the first reaches the goal; False: every start always
    max_collisions: int | None = None  # None: the task's own limit
    jitter: tuple[float, float] = START_JITTER  # metres, degrees of the jittered starts
    score: str = "fitness"  # "fitness": the paper's; "goal", "clean": episode_score (reaching the goal, cleanly, soon)
    layouts: int = 0  # random layouts drawn anew each generation, beside the fixed arenas (seeds.train_layouts)
    range_noise_mm: float = 0.0  # Gaussian LiDAR range noise in every training episode
    collision_penalty: float = 0.1  # --score goal: subtracted per collision
    episode_offset: int = 0  # episodes of generation g are drawn as those of g + offset (a fine-tune meets new ones)
    margin_m: float = 0.0  # --score goal/clean: the score counts the body within this of an obstacle as a collision
    inflate_m: float = 0.0  # every training layout's cylinders this much wider in radius (seen and touched)
    segment_m: float = 0.0  # episodes on course segments this long from clear points along the course (train/segments.py)


@dataclasses.dataclass(frozen=True)
class GenomeResult:
    fitness: float  # the mean over the layouts run of each layout's mean over its starts
    steps: int  # summed over episodes (layouts x starts)
    collisions: int
    reached: int  # episodes that reached the goal
    layouts: int = 1  # layouts run

    def __add__(self, other: "GenomeResult") -> "GenomeResult":
        """The result over both parts' layouts (``--race``: the first half, then the rest)."""
        n = self.layouts + other.layouts
        return GenomeResult((self.fitness * self.layouts + other.fitness * other.layouts) / n, self.steps + other.steps,
                            self.collisions + other.collisions, self.reached + other.reached, n)


STARTS_SEED = 20261214
SCORES = ("fitness", "goal", "clean")

_WORKER: dict = {}


def start_offsets(count: int, generation: int | None = None, nominal: bool = True,
                  jitter: tuple[float, float] = START_JITTER) -> list[tuple[float, float, float]]:
    """The nominal start (unless not ``nominal``) and jittered ones up to ``count``: fixed, or ``generation``'s."""
    rng = np.random.default_rng(STARTS_SEED if generation is None else [STARTS_SEED, generation])
    jittered = [draw_start(rng, jitter) for _ in range(count - int(nominal))]
    return [(0.0, 0.0, 0.0)] * int(nominal) + jittered


def episode_score(env: SnakeEnv, m: dict, collision_penalty: float = 0.1, score: str = "goal",
                  segment: tuple[float, float] | None = None) -> float:
    """``--score goal``: 2 for reaching the goal, plus the fraction of the start's distance to
    it covered, minus ``collision_penalty`` (0.1) a collision and, for a run that reached it,
    0.1 per 1,000 steps.

    ``--score clean``: the goal is worth 1 + 1 / (1 + collisions) (2 without a collision, 1.5
    with one, 1.25 with three) instead of 2 minus a penalty, so a clean run is what pays and
    no run scores below standing still: a collision penalty large enough to matter in
    ``goal`` makes a snake that never moves the safest genome (docs/results/navigation.md).

    Bounded per episode (unlike the paper's fitness, where one goal bonus outweighs every
    other episode), so a genome's mean over many episodes ranks how often it succeeds.
    On a course ``segment`` (its start and finish y) the progress is the head's along it.
    """
    if segment is None:
        (sx, sy), (gx, gy) = env.layout.start, env.layout.goal
        d0 = max(1e-6, ((gx - sx) ** 2 + (gy - sy) ** 2) ** 0.5)
        progress = min(1.0, max(0.0, (d0 - m["final_distance_m"]) / d0))
    else:
        y0, y1 = segment
        progress = min(1.0, max(0.0, (m["final_head_pose"][1] - y0) / (y1 - y0)))
    time_cost = 0.1e-3 * m["steps"] if m["reached_goal"] else 0.0
    if score == "clean":
        return (1.0 + 1.0 / (1 + m["collisions"])) * m["reached_goal"] + progress - time_cost
    return 2.0 * m["reached_goal"] + progress - collision_penalty * m["collisions"] - time_cost


def _env(arena, task: TaskConfig, rule: TrainRule) -> SnakeEnv:
    if rule.inflate_m:
        arena = dataclasses.replace(arena, cylinder_radius_m=arena.cylinder_radius_m + rule.inflate_m)
    return SnakeEnv(arena, task, goal_radius="train", max_collisions=rule.max_collisions, range_noise_mm=rule.range_noise_mm,
                    near_margin_m=rule.margin_m)


def init_worker(arenas: list, task: TaskConfig, neat_config: neat.Config, rule: TrainRule = TrainRule()) -> None:
    _WORKER["envs"] = [_env(a, task, rule) for a in arenas]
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
        envs = [_env(generate_random(s), _WORKER["task"], rule) for s in seeds.train_layouts(generation, rule.layouts)]
        _WORKER["generation_envs"] = (generation, envs)
    return envs


def evaluate(genome, generation: int = 0, part: str | None = None) -> GenomeResult:
    """``part``: None, every layout; "first", the first half of the layouts (rounded up);
    "rest", the others (``--race``)."""
    task, cfg = _WORKER["task"], _WORKER["neat_config"]
    rule = _WORKER["rule"]
    generation += rule.episode_offset  # only ever used to draw this generation's episodes
    envs = _WORKER["envs"] + (_generation_envs(generation) if rule.layouts else [])
    half = (len(envs) + 1) // 2
    lo, hi = {None: (0, len(envs)), "first": (0, half), "rest": (half, len(envs))}[part]
    controller = NeatController(genome, cfg, task)
    total, steps, collisions, reached = 0.0, 0, 0, 0
    starts = start_offsets(rule.starts, generation if rule.resample else None, rule.nominal, rule.jitter)
    for li, env in enumerate(envs[lo:hi], start=lo):
        layout_total = 0.0
        for i, (offset, finish_y) in enumerate(_episodes(env, li, starts, generation, rule)):
            m, _ = run_episode(env, controller, seed=seeds.train_episode(generation, li, i), start_offset=offset,
                               finish_y=finish_y)
            scored = {**m, "collisions": env.near_events} if rule.margin_m else m
            segment = None if finish_y is None else (env.layout.start[1] + offset[1], finish_y)
            layout_total += (m["fitness"] if rule.score == "fitness"
                             else episode_score(env, scored, rule.collision_penalty, rule.score, segment))
            steps += m["steps"]
            collisions += m["collisions"]
            reached += int(m["reached_goal"])
            if rule.gate and i == 0 and not m["reached_goal"]:
                break
        total += layout_total / (i + 1)
    return GenomeResult(total / (hi - lo), steps, collisions, reached, hi - lo)


def _episodes(env: SnakeEnv, layout_index: int, starts: list, generation: int, rule: TrainRule) -> list:
    """(start offset, finish y or None) of each of a genome's episodes on one layout: the
    starts, or with ``segment_m`` as many course segments, drawn per layout (they depend on
    where its obstacles are) and, with ``resample``, per generation."""
    if not rule.segment_m:
        return [(offset, None) for offset in starts]
    rng = np.random.default_rng([STARTS_SEED, generation if rule.resample else 0, layout_index])
    return [segments.segment(env.layout, rng, rule.segment_m, rule.jitter[1]) for _ in starts]
