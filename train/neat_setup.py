"""The NEAT side of training: the shipped configs, the crossover speed fix, seeding a
population from a trained genome. Reading and checking a config file is
``snakeneat.neat_config`` (shared with the exporter)."""

from __future__ import annotations

import contextlib
import copy
import hashlib
import json
from itertools import count
from pathlib import Path

import neat

CONFIGS_DIR = Path(__file__).parent / "configs"
PAPER_CONFIG = CONFIGS_DIR / "paper.ini"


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


@contextlib.contextmanager
def hidden_activation(config: neat.Config):
    """Give each node a mutation adds the config's ``hidden_activation`` (``[SnakeNEAT]``).

    neat-python initialises a new node's activation as it does the outputs'
    (``activation_default``); with ``identity`` there and ``relu`` here the outputs stay
    linear, as the gait mapping expects, while added nodes are nonlinear. A node splits a
    connection with weight 1 into it, so on a proximity input (never negative) a new relu
    node starts as the connection it replaced, and its bias then makes it a threshold. The
    activation is set after neat-python's own mutation, which draws the same random numbers
    as before: runs without the key are unchanged.
    """
    activation = getattr(config.genome_config, "hidden_activation", None)
    if activation is None:
        yield
        return
    original = neat.DefaultGenome.mutate_add_node

    def mutate_add_node(self, genome_config):
        before = set(self.nodes)
        original(self, genome_config)
        for key in set(self.nodes) - before:
            self.nodes[key].activation = activation

    neat.DefaultGenome.mutate_add_node = mutate_add_node
    try:
        yield
    finally:
        neat.DefaultGenome.mutate_add_node = original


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
    with hidden_activation(config):  # the copies' mutations follow the config's rule, as breeding's do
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
    from snakeneat.genome_io import load_controller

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
