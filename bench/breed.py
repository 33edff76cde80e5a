"""``snake-bench breed``: breeding with and without the crossover fix, side by side.

Two populations of the paper's config (paper-size genomes from generation 0: 120 inputs,
40 hidden nodes, full direct connections, about 5,100 connections each) evolve from the
same seed under a cheap synthetic fitness, one with neat-python 2.0.0's crossover (a cycle
check per inherited connection) and one inside ``fast_crossover``. Only the time spent in
``reproduce`` is counted; the two runs must end with the same genomes.
"""

from __future__ import annotations

import time

import neat

from snakeneat.neat_config import load_neat_config
from snakeneat.train.neat_setup import PAPER_CONFIG, fast_crossover


def _fitness(genomes, _config):
    for gid, g in genomes:
        g.fitness = sum(c.weight for c in g.connections.values() if c.enabled) + gid % 7


def _evolve(generations: int, seed: int, fixed: bool) -> tuple[float, dict]:
    config = load_neat_config(PAPER_CONFIG)
    config.no_fitness_termination = True
    pop = neat.Population(config, seed=seed)
    spent = [0.0]
    reproduce = pop.reproduction.reproduce

    def timed(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return reproduce(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - t0

    pop.reproduction.reproduce = timed
    if fixed:
        with fast_crossover(config):
            pop.run(_fitness, generations)
    else:
        pop.run(_fitness, generations)
    genomes = {gid: sorted((k, c.weight, c.enabled) for k, c in g.connections.items())
               for gid, g in pop.population.items()}
    return spent[0], genomes


def run(generations: int, seed: int, log) -> dict:
    log(f"breeding {generations} generations of the paper's population, neat-python's crossover ...")
    t_stock, g_stock = _evolve(generations, seed, fixed=False)
    log(f"  {t_stock:.2f} s; with the fix ...")
    t_fixed, g_fixed = _evolve(generations, seed, fixed=True)
    log(f"  {t_fixed:.2f} s")
    return {
        "benchmark": "breed",
        "generations": generations,
        "pop_size": len(g_fixed),
        "stock_s_per_generation": round(t_stock / generations, 3),
        "fixed_s_per_generation": round(t_fixed / generations, 3),
        "speedup": round(t_stock / t_fixed, 2),
        "same_genomes": g_stock == g_fixed,
    }
