"""Where genomes are evaluated: in this process, a pool of worker processes, or a Ray cluster.

Every executor returns results in the order of the genomes it was given, so the run is the
same bit for bit whichever one evaluates it.
"""

from __future__ import annotations

import multiprocessing as mp
from functools import partial

from snakeneat.train import evaluate as ev


class SerialExecutor:
    def __init__(self, arenas, task, neat_config, rule: ev.TrainRule = ev.TrainRule()):
        ev.init_worker(arenas, task, neat_config, rule)

    def map(self, genomes, generation: int = 0):
        for g in genomes:
            yield ev.evaluate(g, generation)

    def close(self):
        for env in ev._WORKER.get("envs", []):
            env.close()


class PoolExecutor:
    """``workers`` spawned processes, each with its own PyBullet worlds built once."""

    def __init__(self, arenas, task, neat_config, workers: int, rule: ev.TrainRule = ev.TrainRule()):
        ctx = mp.get_context("spawn")
        self.pool = ctx.Pool(workers, initializer=ev.init_worker, initargs=(arenas, task, neat_config, rule))

    def map(self, genomes, generation: int = 0):
        return self.pool.imap(partial(ev.evaluate, generation=generation), genomes, chunksize=1)

    def close(self):
        self.pool.terminate()
        self.pool.join()


def local_executor(arenas, task, neat_config, workers: int, rule: ev.TrainRule = ev.TrainRule()):
    """In this process for one worker, else a pool of ``workers`` processes."""
    if workers == 1:
        return SerialExecutor(arenas, task, neat_config, rule)
    return PoolExecutor(arenas, task, neat_config, workers, rule)


class RayExecutor:
    """One Ray actor per worker, each holding its worlds; genomes go out round-robin."""

    def __init__(self, arenas, task, neat_config, workers: int, address: str | None,
                 rule: ev.TrainRule = ev.TrainRule()):
        try:
            import ray
        except ImportError:
            raise RuntimeError("--executor ray needs Ray: pip install 'snake-neat[ray]'") from None
        self.ray = ray
        ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)

        @ray.remote
        class Worker:
            def __init__(self):
                ev.init_worker(arenas, task, neat_config, rule)

            def evaluate(self, genome, generation):
                return ev.evaluate(genome, generation)

        self.actors = [Worker.remote() for _ in range(workers)]  # type: ignore[attr-defined]  # ray.remote's class

    def map(self, genomes, generation: int = 0):
        refs = [self.actors[i % len(self.actors)].evaluate.remote(g, generation) for i, g in enumerate(genomes)]
        for ref in refs:
            yield self.ray.get(ref)

    def close(self):
        for a in self.actors:
            self.ray.kill(a)
