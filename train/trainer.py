"""The evolution loop: generations, statistics, checkpoints, resume, and the run's outputs.

A checkpoint is the whole ``neat.Population`` (reporters detached) with the ``random``
state, taken between generations, so a resumed run is the uninterrupted run, bit for bit.
One is written every ``checkpoint_every`` generations and when the run is interrupted
(Ctrl-C or SIGTERM): the state at the start of the generation that was cut short.

With ``accumulate`` (for resampled starts) a genome that survives into the next generation
(an elite) keeps the mean of its fitness over every generation it was evaluated in, so its
score rests on more starts the longer it lives: a genome selected once for a few lucky
starts no longer displaces a robust one, and the run's champion (best.pkl) is the fittest
genome by that mean among those with at least ``PROVEN_GENERATIONS`` evaluations (or as
many as the run has had), not the luckiest single evaluation.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import functools
import gzip
import io
import json
import math
import pickle
import platform
import random
import signal
import sys
import time
from pathlib import Path
from typing import Any

import neat

from snakeneat import __version__, genome_io
from snakeneat.train.evaluate import GenomeResult
from snakeneat.train.neat_setup import (
    fast_crossover,
    hidden_activation,
    seed_population,
)
from snakeneat.train.sim import native
from snakeneat.train.sim.env import ENV_ID

CHECKPOINT = "checkpoint.pkl.gz"
GENERATIONS_DIR = "generations"  # generations/NNNN.json: the best genome of generation NNNN
PROVEN_GENERATIONS = 3
STATS_FIELDS = ["generation", "best_fitness", "mean_fitness", "stdev_fitness", "species", "best_steps",
                "best_collisions", "best_reached", "genomes_reached", "generation_steps", "generation_s"]


class Interrupted(Exception):
    pass


@dataclasses.dataclass
class RunState:
    """What a checkpoint holds besides the population."""

    population: neat.Population
    random_state: Any
    stats: list[dict]
    first_goal_generation: int | None
    wall_s: float
    best_result: dict | None
    # genome key -> (generations evaluated, mean fitness over them); with ``accumulate`` only
    history: dict = dataclasses.field(default_factory=dict)
    champion: object = None

    @property
    def best_genome(self):
        """The genome best.pkl holds: the proven champion with ``accumulate``, else neat's best."""
        return self.champion if self.champion is not None else self.population.best_genome


def _snapshot(state: RunState) -> bytes:
    reporters = state.population.reporters
    state.population.reporters = neat.reporting.ReporterSet()
    state.population.species.reporters = state.population.reporters
    try:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)
    finally:
        state.population.reporters = reporters
        state.population.species.reporters = reporters


def save_checkpoint(out_dir: Path, snapshot: bytes) -> None:
    buf = io.BytesIO()
    with gzip.GzipFile(fileobj=buf, mode="wb", compresslevel=3, mtime=0) as fh:
        fh.write(snapshot)
    genome_io.write_atomic(out_dir / CHECKPOINT, buf.getvalue())


def load_checkpoint(out_dir: Path) -> RunState:
    with gzip.open(out_dir / CHECKPOINT, "rb") as fh:
        state = pickle.load(fh)  # our own file, written by save_checkpoint
    for name, default in (("history", {}), ("champion", None)):  # checkpoints written before --accumulate
        state.__dict__.setdefault(name, default)
    return state


class SignalsAsInterrupt:
    """For the duration of a run, SIGTERM and SIGINT (Ctrl-C) raise KeyboardInterrupt, and any
    exception that follows one of them leaves the block as KeyboardInterrupt. A signal's
    handler runs wherever the interpreter is, and an extension can turn the exception it
    raises into another: matplotlib's pybind11 argument conversion reports it as a TypeError
    ("incompatible function arguments") when the signal lands while a figure is drawn. The
    run was asked to stop all the same, so the caller's checkpointing sees an interrupt."""

    SIGNALS = (signal.SIGTERM, signal.SIGINT)

    def __enter__(self):
        self.signalled = self._holding = self._held_signal = False
        self._old = {s: signal.signal(s, self._raise) for s in self.SIGNALS}
        return self

    def _raise(self, signum, frame):
        self.signalled = True
        if self._holding:
            self._held_signal = True
        else:
            raise KeyboardInterrupt

    @contextlib.contextmanager
    def held(self):
        """A signal that lands in this block is raised when the block has run: for writes
        that make one checkpoint only together (PPO's model and its state, two files)."""
        self._holding = True
        try:
            yield
        finally:
            self._holding = False
        if self._held_signal:  # only one that landed in the block: an earlier one was raised already
            self._held_signal = False
            raise KeyboardInterrupt

    def __exit__(self, exc_type, exc, tb):
        for s, old in self._old.items():
            signal.signal(s, old)
        if self.signalled and exc_type is not None and not issubclass(exc_type, KeyboardInterrupt):
            raise KeyboardInterrupt from exc
        return False


def format_duration(s: float) -> str:
    """Seconds as 1h05m or 4m09s, for progress lines."""
    if not math.isfinite(s):
        return "?"
    h, rem = divmod(int(s), 3600)
    return f"{h}h{rem // 60:02d}m" if h else f"{rem // 60}m{rem % 60:02d}s"


def train(*, neat_config: neat.Config, neat_config_text: str, task, arena_spec: str, executor, generations: int,
          seed: int, out_dir: Path, resume: bool, checkpoint_every: int, command: list[str],
          init_from=None, run_info: dict | None = None, accumulate: bool = False,
          log=lambda s: print(s, file=sys.stderr, flush=True)) -> RunState:
    """Evolve; ``init_from`` (a genome) seeds generation 0 of a new run, ``run_info`` goes into run.json."""
    provenance()  # the commit and packages as this process starts: the code it runs, not what the tree holds later
    out_dir.mkdir(parents=True, exist_ok=True)
    if resume and (out_dir / CHECKPOINT).is_file():
        state = load_checkpoint(out_dir)
        random.setstate(state.random_state)
        # the resumed run must use the same config object as the population holds
        neat_config = state.population.config
        log(f"resumed from {out_dir / CHECKPOINT} at generation {state.population.generation}")
    else:
        if resume:
            log(f"no checkpoint in {out_dir}: starting a new run")
        state = RunState(neat.Population(neat_config, seed=seed), None, [], None, 0.0, None)
        if init_from is not None:
            seed_population(state.population, init_from, neat_config)
    pop = state.population
    results: dict[int, GenomeResult] = {}
    evaluated: dict = {}  # this generation's genomes: after pop.run the population is the next one

    def fitness_fn(genomes, _config):
        results.clear()
        evaluated.clear()
        evaluated.update(genomes)
        t0 = time.perf_counter()
        population = [g for _, g in genomes]
        scored = executor.map(population, pop.generation)
        for k, ((gid, g), r) in enumerate(zip(genomes, scored)):
            if accumulate:
                n, mean = state.history.get(gid, (0, 0.0))
                r = dataclasses.replace(r, fitness=mean + (r.fitness - mean) / (n + 1))
                state.history[gid] = (n + 1, r.fitness)
            g.fitness = r.fitness
            results[gid] = r
            if sys.stderr.isatty():
                print(f"\r  gen {pop.generation}: {k + 1}/{len(genomes)} genomes, {time.perf_counter() - t0:.0f} s",
                      end="", file=sys.stderr, flush=True)
        if sys.stderr.isatty():
            print("\r", end="", file=sys.stderr)

    snapshot = None
    try:
        with SignalsAsInterrupt(), fast_crossover(neat_config), hidden_activation(neat_config):
            while pop.generation < generations:
                state.random_state = random.getstate()
                snapshot = _snapshot(state)
                if pop.generation % checkpoint_every == 0:
                    save_checkpoint(out_dir, snapshot)
                gen = pop.generation
                t0 = time.perf_counter()
                pop.run(fitness_fn, 1)
                dt = time.perf_counter() - t0
                state.wall_s += dt
                fits = [results[gid].fitness for gid in results]
                best_id = max(results, key=lambda gid: results[gid].fitness)
                best = results[best_id]
                reached = sum(1 for r in results.values() if r.reached)
                if reached and state.first_goal_generation is None:
                    state.first_goal_generation = gen
                mean = sum(fits) / len(fits)
                row = {"generation": gen, "best_fitness": best.fitness, "mean_fitness": mean,
                       "stdev_fitness": math.sqrt(sum((f - mean) ** 2 for f in fits) / len(fits)),
                       "species": len(pop.species.species), "best_steps": best.steps,
                       "best_collisions": best.collisions, "best_reached": best.reached,
                       "genomes_reached": reached, "generation_steps": sum(r.steps for r in results.values()),
                       "generation_s": dt}
                state.stats.append(row)
                # each generation's best, for a selection on held-out seeds (snake-train pick)
                (out_dir / GENERATIONS_DIR).mkdir(exist_ok=True)
                genome_io.save_controller_json(out_dir / GENERATIONS_DIR / f"{gen:04d}.json", evaluated[best_id],
                                               neat_config_text, task.to_dict(), arena_spec)
                if accumulate:
                    state.history = {gid: state.history[gid] for gid in results}
                    proven = min(PROVEN_GENERATIONS, max(n for n, _ in state.history.values()))
                    champ_id = max((gid for gid in results if state.history[gid][0] >= proven),
                                   key=lambda gid: results[gid].fitness)
                    state.champion = evaluated[champ_id]
                    state.best_result = {**dataclasses.asdict(results[champ_id]),
                                         "generations_evaluated": state.history[champ_id][0]}
                elif state.best_result is None or best.fitness > state.best_result["fitness"]:
                    state.best_result = dataclasses.asdict(best)
                eta = (generations - gen - 1) * state.wall_s / len(state.stats)
                log(f"gen {gen:4d}  best {best.fitness:9.3f}  mean {mean:8.3f}  species {row['species']:2d}  "
                    f"best: {best.steps} steps {best.collisions} coll {'GOAL' if best.reached else ''}  "
                    f"{dt:5.1f} s/gen ({row['generation_steps'] / 1e3:.0f}k steps)  ETA {format_duration(eta)}"
                    + (f"  champion {state.best_result['fitness']:.1f} over {state.best_result['generations_evaluated']} "
                       f"generations" if accumulate else ""))
                _write_outputs(state, neat_config_text, task, arena_spec, seed, command, out_dir, generations, run_info)
                if gen == pop.generation:  # neat stopped: fitness_threshold reached
                    log(f"fitness threshold {neat_config.fitness_threshold} reached at generation {gen}")
                    break
            state.random_state = random.getstate()
            save_checkpoint(out_dir, _snapshot(state))
    except KeyboardInterrupt:
        if snapshot is not None:
            save_checkpoint(out_dir, snapshot)
        log(f"interrupted: checkpoint of generation {pop.generation} saved; continue with --resume")
        raise Interrupted from None
    return state


def train_neat(opts: dict, *, out: Path, workers: int, resume: bool, command: list[str], executor_kind: str = "local",
               address: str | None = None, run_info: dict | None = None) -> RunState:
    """One NEAT run of resolved options (train/options.py; ``init_from`` a genome file or
    None). ValueError or OSError on bad input, before anything runs; RuntimeError if Ray is
    missing; Interrupted (with the checkpoint saved) on Ctrl-C or SIGTERM."""
    from snakeneat import task as task_mod
    from snakeneat.neat_config import load_neat_config
    from snakeneat.train import neat_setup, options
    from snakeneat.train.executors import RayExecutor, local_executor
    from snakeneat.train.sim import arena as arena_mod
    task = task_mod.load_task(opts["task"])
    neat_config = load_neat_config(opts["config"], num_inputs=task.num_inputs)
    neat_text = Path(opts["config"]).read_text()
    if opts["pop_size"] is not None:
        neat_config.pop_size = opts["pop_size"]
    if opts["keep_going"]:
        neat_config.no_fitness_termination = True
    arenas = arena_mod.parse_arena_list(opts["arena"])
    init_from = Path(opts["init_from"]) if opts["init_from"] else None
    init_genome, seed_info = neat_setup.load_seed_genome(init_from, neat_config) if init_from else (None, {})
    rule = options.rule(opts)
    if executor_kind == "ray":
        executor = RayExecutor(arenas, task, neat_config, workers, address, rule)
    else:
        executor = local_executor(arenas, task, neat_config, workers, rule)
    try:
        return train(neat_config=neat_config, neat_config_text=neat_text, task=task, arena_spec=opts["arena"],
                     executor=executor, generations=opts["generations"], seed=opts["seed"], out_dir=out, resume=resume,
                     checkpoint_every=opts["checkpoint_every"], command=command, init_from=init_genome,
                     run_info={**seed_info, "options": options.to_json(opts), **(run_info or {})},
                     accumulate=opts["accumulate"])
    finally:
        executor.close()


def _write_outputs(state: RunState, neat_config_text, task, arena_spec, seed, command, out_dir: Path, generations,
                   run_info: dict | None):
    best = state.best_genome
    if best is not None:
        genome_io.save_controller(out_dir, best, neat_config_text, task.to_dict(), arena_spec)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=STATS_FIELDS, lineterminator="\n", restval="")  # rows of older checkpoints lack steps
    w.writeheader()
    for row in state.stats:
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    genome_io.write_atomic(out_dir / "statistics.csv", buf.getvalue())
    import numpy  # noqa: F401  (versions for run.json)
    run = {
        "command": command,
        "seed": seed,
        "arena": arena_spec,
        "generations_requested": generations,
        "generations_run": len(state.stats),
        "first_goal_generation": state.first_goal_generation,
        "wall_s": round(state.wall_s, 1),
        # every control step simulated: the run's cost on any machine (wall_s is this one's)
        "control_steps": sum(r["generation_steps"] for r in state.stats) if all("generation_steps" in r for r in state.stats) else None,
        "wall_s_to_first_goal": round(sum(r["generation_s"] for r in state.stats[: state.first_goal_generation + 1]), 1)
        if state.first_goal_generation is not None else None,
        "best": state.best_result,
        "versions": {"snake-neat": __version__, "python": platform.python_version(), "neat-python": _version("neat-python"),
                     "pybullet": _version("pybullet"), "numpy": numpy.__version__},
        "machine": {"cpus": __import__("os").cpu_count(), "platform": platform.platform()},
        "env": ENV_ID,
        "native": native.describe(),  # the C forms of LiDAR and controller, or None: the Python forms (the same bits)
        **provenance(),
        **(run_info or {}),
    }
    genome_io.write_atomic(out_dir / "run.json", json.dumps(run, indent=1) + "\n")
    from snakeneat.train.sim.plots import fitness_curve
    fitness_curve(state.stats, out_dir / "fitness.png")


@functools.cache
def provenance() -> dict:
    """What run.json records of where a run came from: the git commit of the code (and whether
    the tree had uncommitted changes) and a lock of every installed package, as they were
    the first time a process asked: train() and snake-train cma ask before their first
    generation, so a commit made while a run trains is not recorded as the run's code."""
    import subprocess
    from importlib.metadata import distributions

    root = Path(__file__).resolve().parents[1]
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                                timeout=10).stdout.strip() or None
        dirty = bool(subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                    capture_output=True, text=True, timeout=10).stdout.strip())
    except OSError:
        commit, dirty = None, None
    lock = sorted({f"{d.metadata['Name']}=={d.version}" for d in distributions() if d.metadata["Name"]}, key=str.lower)
    return {"git": {"commit": commit, "uncommitted_changes": dirty}, "packages": lock}


def _version(dist: str) -> str:
    from importlib.metadata import version
    return version(dist)
