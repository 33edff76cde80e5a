"""``snake-train cma``: CMA-ES (the ``cma`` package) on a fixed linear topology, the second learner.

The policy is a NEAT genome of the task's input set with no hidden node and every input
connected to both outputs (a fixed topology is a NEAT genome with fixed connections), so it
goes through the same export, C, twin and firmware path as a NEAT-trained one. CMA-ES tunes
its weights and the two output biases (56 numbers for the nav set). Each candidate is scored
by the same evaluation as ``snake-train`` (``evaluate.evaluate``), with the same training
options (train/options.py: starts, their resampling, random layouts and noise keyed by the
generation, the score), under the same names and defaults. The distribution mean of each generation is the run's controller (``best.pkl``:
the mean, not the luckiest candidate), and
``generations/NNNN.json`` keeps every generation's mean for a selection on held-out seeds.

Checkpoints are the pickled ``CMAEvolutionStrategy`` after each generation; ``--resume``
continues exactly (the strategy holds its own random state).
"""

from __future__ import annotations

import argparse
import json
import pickle
import platform
import sys
import time
from pathlib import Path

import cma
import neat
import numpy as np
from neat.innovation import InnovationTracker

from snakeneat import __version__, genome_io
from snakeneat import task as task_mod
from snakeneat.cli_options import fail, parents, summary
from snakeneat.export.plan import build_plan, fold_affine
from snakeneat.neat_config import load_neat_config
from snakeneat.train import neat_setup, options
from snakeneat.train.executors import local_executor
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.trainer import (
    GENERATIONS_DIR,
    Interrupted,
    SignalsAsInterrupt,
    provenance,
)

CHECKPOINT = "cma-checkpoint.pkl"


def linear_genome(config: neat.Config, x: np.ndarray, key: int = 1):
    """The genome of weight vector ``x``: ``num_inputs`` weights then a bias, per output."""
    gc = config.genome_config
    if gc.innovation_tracker is None:  # set by neat's reproduction; a fixed topology has none
        gc.innovation_tracker = InnovationTracker()
    g = neat.DefaultGenome(key)
    g.configure_new(gc)
    n_in = gc.num_inputs
    for j, out in enumerate(gc.output_keys):
        row = x[j * (n_in + 1): (j + 1) * (n_in + 1)]
        for i, inp in enumerate(gc.input_keys):
            conn = g.connections[(inp, out)]
            conn.weight, conn.enabled = float(row[i]), True
        g.nodes[out].bias = float(row[n_in])
        g.nodes[out].response = 1.0
        g.nodes[out].activation, g.nodes[out].aggregation = "identity", "sum"
    return g


def initial_mean(path: Path, neat_config: neat.Config) -> tuple[np.ndarray, dict]:
    """The weight vector of an affine genome (its folded form: the same outputs, exactly as
    the firmware computes them) and what run.json records of it."""
    try:
        genome, run_info = neat_setup.load_seed_genome(path, neat_config)
        folded = fold_affine(build_plan(genome, neat_config))
    except ValueError as e:
        raise ValueError(str(e) if str(e).startswith("--init-from") else f"--init-from {path}: {e}") from None
    if folded.num_outputs != 2:
        raise ValueError(f"--init-from {path}: {folded.num_outputs} outputs, the policy has 2")
    x0 = np.concatenate([np.append(folded.A[j], folded.c[j]) for j in range(folded.num_outputs)])
    return x0, run_info


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-train cma", description=summary(__doc__),
                                 parents=parents(workers=True),
                                 epilog="docs/training-options.md: every option, with its recipe key")
    options.add_flags(ap, options.CMA)
    options.add_run_flags(ap, ray=False)
    return ap


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.workers < 1:
            raise ValueError("--workers must be at least 1")
        opts = options.from_args(args, options.CMA)
        train_cma(opts, out=args.out, workers=args.workers, resume=args.resume, command=["snake-train", "cma", *argv])
    except (ValueError, OSError) as e:  # GenomeFileError and ExportError are ValueErrors
        return fail("snake-train cma", e)
    except Interrupted:
        return 130
    print(f"snake-train cma: done; wrote {args.out}/best.pkl (the distribution mean)", file=sys.stderr)
    return 0


def train_cma(opts: dict, *, out: Path, workers: int, resume: bool, command: list[str], run_info: dict | None = None,
              log=lambda s: print(s, file=sys.stderr, flush=True)) -> None:
    """One CMA-ES run of resolved options (train/options.py; ``init_from`` an affine genome
    file or None). ValueError or OSError on bad input, before anything runs; Interrupted
    (with the checkpoint saved) on Ctrl-C or SIGTERM."""
    task = task_mod.load_task(opts["task"])
    neat_config = load_neat_config(opts["config"], num_inputs=task.num_inputs)
    neat_text = Path(opts["config"]).read_text()
    arenas = arena_mod.parse_arena_list(opts["arena"])
    rule = options.rule(opts)
    init_from = Path(opts["init_from"]) if opts["init_from"] else None
    x0, seed_info = (initial_mean(init_from, neat_config) if init_from
                     else (np.eye(1, 2 * (task.num_inputs + 1), task.num_inputs)[0] * opts["omega_bias"], {}))
    provenance()  # the code this process runs, before a commit made while it trains
    out.mkdir(parents=True, exist_ok=True)
    stats: list[dict] = []
    if resume and (out / CHECKPOINT).is_file():
        with open(out / CHECKPOINT, "rb") as fh:
            es, stats = pickle.load(fh)  # our own file
        log(f"resumed from {out / CHECKPOINT} at generation {len(stats)}")
    else:
        cma_opts = {"seed": opts["seed"], "verbose": -9, **({"popsize": opts["pop_size"]} if opts["pop_size"] else {})}
        es = cma.CMAEvolutionStrategy(x0, opts["sigma"], cma_opts)
    executor = local_executor(arenas, task, neat_config, workers, rule)
    wall = sum(r["generation_s"] for r in stats)
    try:
        with SignalsAsInterrupt():
            while len(stats) < opts["generations"]:
                gen = len(stats)
                t0 = time.perf_counter()
                xs = es.ask()
                genomes = [linear_genome(neat_config, np.asarray(x), key=k + 1) for k, x in enumerate(xs)]
                results = list(executor.map(genomes, gen))
                es.tell(xs, [-r.fitness for r in results])
                dt = time.perf_counter() - t0
                wall += dt
                mean_genome = linear_genome(neat_config, es.mean, key=0)
                row = {"generation": gen, "best_score": max(r.fitness for r in results),
                       "mean_score": float(np.mean([r.fitness for r in results])),
                       "reached": int(sum(r.reached for r in results)), "sigma": float(es.sigma),
                       "generation_steps": int(sum(r.steps for r in results)), "generation_s": dt}
                stats.append(row)
                (out / GENERATIONS_DIR).mkdir(exist_ok=True)
                genome_io.save_controller_json(out / GENERATIONS_DIR / f"{gen:04d}.json", mean_genome, neat_text,
                                               task.to_dict(), opts["arena"])
                genome_io.save_controller(out, mean_genome, neat_text, task.to_dict(), opts["arena"])
                genome_io.write_atomic(out / CHECKPOINT, pickle.dumps((es, stats)))
                run = {"command": command, "learner": "cma-es", "seed": opts["seed"], "generations_run": len(stats),
                       "wall_s": round(wall, 1), "control_steps": sum(r.get("generation_steps", 0) for r in stats),
                       "stats": stats, "options": options.to_json(opts),
                       **seed_info, **(run_info or {}),
                       "versions": {"snake-neat": __version__, "python": platform.python_version(), "cma": cma.__version__},
                       **provenance()}
                genome_io.write_atomic(out / "run.json", json.dumps(run, indent=1) + "\n")
                log(f"cma gen {gen:3d}  best {row['best_score']:.3f}  mean {row['mean_score']:.3f}  "
                    f"episodes reached {row['reached']}  sigma {row['sigma']:.3f}  {dt:.1f} s/gen")
    except KeyboardInterrupt:
        log(f"interrupted: the checkpoint of generation {len(stats)} is in {out}; continue with --resume")
        raise Interrupted from None
    finally:
        executor.close()
