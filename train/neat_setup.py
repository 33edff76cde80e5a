"""Loading and checking a neat-python config, and the crossover speed fix.

neat-python 2.0 silently ignores misspelled keys in [DefaultGenome]; a run with a typo
would train something other than what the file says. ``load_neat_config`` refuses any key
neat-python does not read, and a shape that does not match the sensor contract.
"""

from __future__ import annotations

import configparser
import contextlib
import copy
import functools
import hashlib
import json
from itertools import count
from pathlib import Path

import neat

from snakeneat import contract

CONFIGS_DIR = Path(__file__).parent / "configs"
PAPER_CONFIG = CONFIGS_DIR / "paper.ini"


class NeatConfigError(ValueError):
    """A NEAT config file is wrong; the message names the file and the problem."""


def load_neat_config(path: str | Path, controller_shape: bool = True, num_inputs: int = contract.LIDAR_USED_RAYS) -> neat.Config:
    """Read and validate ``path``. ``controller_shape``: insist on ``num_inputs`` inputs (the
    task's input set: 120 rays for ``paper``) and 2 outputs."""
    path = Path(path)
    if not path.is_file():
        raise NeatConfigError(f"{path}: no such NEAT config file")
    parser = configparser.ConfigParser()
    try:
        parser.read(path)
    except configparser.Error as e:
        raise NeatConfigError(f"{path}: not a valid ini file: {e.message.splitlines()[0]}") from None
    if parser.has_section("DefaultGenome"):
        known = _genome_keys()
        for key in parser["DefaultGenome"]:
            if key not in known:
                raise NeatConfigError(f"{path}: unknown key '{key}' in [DefaultGenome]")
    config = _neat_config(path)
    g = config.genome_config
    if not g.feed_forward:
        raise NeatConfigError(f"{path}: feed_forward must be True (the exported controller is feed-forward)")
    if controller_shape and (g.num_inputs != num_inputs or g.num_outputs != 2):
        raise NeatConfigError(
            f"{path}: num_inputs = {g.num_inputs}, num_outputs = {g.num_outputs}; the task's input set needs "
            f"{num_inputs} inputs and 2 outputs (omega, phi0)")
    return config


def _neat_config(path: Path) -> neat.Config:
    try:
        return neat.Config(neat.DefaultGenome, neat.DefaultReproduction, neat.DefaultSpeciesSet,
                           neat.DefaultStagnation, str(path))
    except Exception as e:  # neat raises RuntimeError, ValueError, KeyError ... with multi-line text
        raise NeatConfigError(f"{path}: {str(e).splitlines()[0] if str(e) else type(e).__name__}") from None


@functools.cache
def _genome_keys() -> frozenset[str]:
    """Every key neat-python reads in [DefaultGenome] (taken from the shipped config)."""
    return frozenset(p.name for p in _neat_config(PAPER_CONFIG).genome_config._params)


@contextlib.contextmanager
def fast_crossover(config: neat.Config):
    """Skip the cycle check inside crossover while breeding; results are unchanged.

    neat-python 2.0.0's ``configure_crossover`` calls ``creates_cycle`` for every inherited
    connection, O(C^2) per child. A child's connections are a subset of the fitter parent's
    acyclic graph (matching genes share their key), so the check never fires there; mutation
    keeps its own check because ``feed_forward`` is restored before mutation runs.
    """
    original = neat.DefaultGenome.configure_crossover

    def configure_crossover(self, genome1, genome2, genome_config):
        genome_config.feed_forward = False
        try:
            original(self, genome1, genome2, genome_config)
        finally:
            genome_config.feed_forward = True

    neat.DefaultGenome.configure_crossover = configure_crossover
    try:
        yield
    finally:
        neat.DefaultGenome.configure_crossover = original


def seed_population(pop: neat.Population, genome, config: neat.Config) -> None:
    """Generation 0 from one genome: the genome itself and ``pop_size - 1`` mutated copies.

    Fine-tuning a trained controller under a changed task (for example a new gait or goal
    rule) starts from what it already does instead of from random weights. The innovation
    counter and the node indexer move past the genome's own numbers, so the genes that
    evolution adds next never collide with the ones it brought.
    """
    gc = config.genome_config
    tracker = pop.reproduction.innovation_tracker
    tracker.global_counter = max(tracker.global_counter, max((c.innovation for c in genome.connections.values()), default=0))
    gc.node_indexer = count(max(max(genome.nodes, default=0), *(max(g.nodes) for g in pop.population.values())) + 1)
    seeded = {}
    for k, gid in enumerate(sorted(pop.population)):
        child = copy.deepcopy(genome)
        child.key, child.fitness = gid, None
        if k:
            child.mutate(gc)
        seeded[gid] = child
    pop.population = seeded
    pop.species = config.species_set_type(config.species_set_config, pop.reporters)
    pop.species.speciate(config, pop.population, pop.generation)


def load_seed_genome(path: Path, neat_config: neat.Config):
    """The seed genome and what run.json records of it (file hash, the run that trained it)."""
    from snakeneat.train.genome_io import load_controller

    genome, _cfg, _seed_text, _task, _arena = load_controller(path)
    options = neat_config.genome_config
    odd = next((n for n in genome.nodes.values() if n.activation not in options.activation_options
                or n.aggregation not in options.aggregation_options), None)
    if odd is not None:
        raise ValueError(f"--init-from {path}: node {odd.key} is {odd.activation}/{odd.aggregation}, "
                         f"which --config does not allow")
    info = {"path": str(path), "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}
    run_json = path.parent / "run.json"
    if run_json.is_file():
        info["trained_by"] = json.loads(run_json.read_text()).get("command")
    return genome, {"init_from": info}
