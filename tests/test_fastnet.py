"""The float32 training network against neat-python's float64 activate, on random genomes.

Tolerance: |fast - activate| <= 1e-5 * (1 + sum over links |value * weight|) per output,
the float32 rounding of a sum of that magnitude (about 120 terms of 2^-24 each), so the
bound scales with the output's own size.
"""

import random

import neat
import numpy as np
import pytest

from snakeneat.neat_config import load_neat_config
from snakeneat.train.fastnet import FastNet
from snakeneat.train.neat_setup import PAPER_CONFIG


def evolved_genomes(config, seed, count):
    """Random genomes: fresh ones, then mutated a few dozen times (hidden nodes, deletions)."""
    pop = neat.Population(config, seed=seed)
    genomes = list(pop.population.values())[:count]
    random.seed(seed)
    for g in genomes[1:]:
        for _ in range(30):
            g.mutate(config.genome_config)
    return genomes


@pytest.fixture(scope="module")
def config():
    return load_neat_config(PAPER_CONFIG)


def test_affine_fold_matches_activate(config):
    rng = np.random.default_rng(0)
    for g in evolved_genomes(config, seed=3, count=6):
        net = neat.nn.FeedForwardNetwork.create(g, config)
        fast = FastNet(g, config)
        assert fast.affine
        for _ in range(20):
            x = rng.random(120).astype(np.float32)
            ref = np.array(net.activate(x.astype(np.float64).tolist()))
            scale = 1 + np.abs(fast.A.astype(np.float64)) @ np.abs(x) + np.abs(fast.c)
            assert np.all(np.abs(fast.activate(x) - ref) <= 1e-5 * scale)


def test_nonlinear_genomes_match_activate(tmp_path):
    text = PAPER_CONFIG.read_text()
    for old, new in (("activation_options      = identity", "activation_options      = identity tanh sigmoid relu gauss"),
                     ("activation_mutate_rate  = 0.01", "activation_mutate_rate  = 0.5"),
                     ("aggregation_options     = sum", "aggregation_options     = sum max mean"),
                     ("aggregation_mutate_rate = 0.01", "aggregation_mutate_rate = 0.5")):
        text = text.replace(old, new)
    f = tmp_path / "mixed.ini"
    f.write_text(text)
    config = load_neat_config(f)
    rng = np.random.default_rng(1)
    for g in evolved_genomes(config, seed=4, count=4):
        net = neat.nn.FeedForwardNetwork.create(g, config)
        fast = FastNet(g, config)
        for _ in range(5):
            x = rng.random(120).astype(np.float32)
            ref = np.array(net.activate(x.astype(np.float64).tolist()))
            assert np.allclose(fast.activate(x), ref, rtol=1e-4, atol=1e-3)
