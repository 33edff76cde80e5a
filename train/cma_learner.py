"""``snake-train cma``: CMA-ES (the ``cma`` package) on a fixed linear topology, the second learner.

The policy is a NEAT genome of the task's input set with no hidden node and every input
connected to both outputs (a fixed topology is a NEAT genome with fixed connections), so it
goes through the same export, C, twin and firmware path as a NEAT-trained one. CMA-ES tunes
its weights and the two output biases (56 numbers for the nav set). Each candidate is scored
by the same evaluation as ``snake-train`` (``evaluate.evaluate``, with the same TrainRule:
resampled jittered starts, random layouts and noise keyed by the generation, ``--score
goal`` or ``clean``). The distribution mean of each generation is the run's controller (``best.pkl``:
the mean, not the luckiest candidate, as measured in NOTES.md), and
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
from snakeneat.cli_options import fail, parents, parse_jitter
from snakeneat.export.plan import build_plan, fold_affine
from snakeneat.neat_config import load_neat_config
from snakeneat.train import neat_setup
from snakeneat.train.evaluate import TrainRule
from snakeneat.train.executors import local_executor
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.trainer import GENERATIONS_DIR, provenance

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
    ap = argparse.ArgumentParser(prog="snake-train cma", description=__doc__.splitlines()[0],
                                 parents=parents(task="nav", arena="paper", jitter=True, seed=1, workers=True))
    ap.add_argument("--out", type=Path, required=True, help="output folder: best.pkl, best.json, run.json, generations/")
    ap.add_argument("--config", default=str(neat_setup.CONFIGS_DIR / "nav.ini"),
                    help="NEAT config giving the genome's shape (default: train/configs/nav.ini)")
    ap.add_argument("--generations", type=int, default=60)
    ap.add_argument("--popsize", type=int, default=12)
    ap.add_argument("--sigma", type=float, default=0.5)
    ap.add_argument("--omega-bias", type=float, default=1.0, help="initial bias of the omega output (default: 1)")
    ap.add_argument("--starts", type=int, default=3, help="jittered starts per layout and candidate (default: 3)")
    ap.add_argument("--train-layouts", type=int, default=0, help="random layouts per generation (default: 0)")
    ap.add_argument("--range-noise-mm", type=float, default=0.0)
    ap.add_argument("--score", choices=("goal", "clean"), default="goal",
                    help="per-episode score, as snake-train's: 'goal' (default) or 'clean', where the goal is "
                         "worth 1 + 1 / (1 + collisions) and --collision-penalty is not used")
    ap.add_argument("--collision-penalty", type=float, default=0.05,
                    help="--score goal: subtracted per collision (default: 0.05, as NOTES.md's spike)")
    ap.add_argument("--init-from", type=Path, default=None, metavar="GENOME",
                    help="start the distribution mean at this affine genome's folded weights (best.pkl or a "
                         "generations/NNNN.json of snake-train): CMA-ES tuning the weights of a topology NEAT found")
    ap.add_argument("--episode-offset", type=int, default=0, metavar="N",
                    help="draw generation g's episodes as generation g+N's (a fine-tune meets episodes its seed never saw)")
    ap.add_argument("--resume", action="store_true")
    return ap


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    err = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    try:
        if min(args.generations, args.popsize, args.starts, args.workers) < 1 or args.sigma <= 0:
            raise ValueError("--generations, --popsize, --starts, --workers must be at least 1 and --sigma positive")
        task = task_mod.load_task(args.task)
        neat_config = load_neat_config(args.config, num_inputs=task.num_inputs)
        neat_text = Path(args.config).read_text()
        arenas = arena_mod.parse_arena_list(args.arena)
        rule = TrainRule(args.starts, resample=True, nominal=False, gate=False, jitter=parse_jitter(args.jitter),
                         score=args.score, layouts=args.train_layouts, range_noise_mm=args.range_noise_mm,
                         collision_penalty=args.collision_penalty, episode_offset=args.episode_offset)
        x0, run_info = (initial_mean(args.init_from, neat_config) if args.init_from
                        else (np.eye(1, 2 * (task.num_inputs + 1), task.num_inputs)[0] * args.omega_bias, {}))
    except (ValueError, OSError) as e:  # GenomeFileError and ExportError are ValueErrors
        return fail("snake-train cma", str(e))
    provenance()  # the code this process runs, before a commit made while it trains
    n_in = task.num_inputs
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    stats: list[dict] = []
    if args.resume and (out / CHECKPOINT).is_file():
        with open(out / CHECKPOINT, "rb") as fh:
            es, stats = pickle.load(fh)  # our own file
        err(f"resumed from {out / CHECKPOINT} at generation {len(stats)}")
    else:
        es = cma.CMAEvolutionStrategy(x0, args.sigma, {"popsize": args.popsize, "seed": args.seed, "verbose": -9})
    executor = local_executor(arenas, task, neat_config, args.workers, rule)
    command = ["snake-train", "cma", *argv]
    wall = sum(r["generation_s"] for r in stats)
    try:
        while len(stats) < args.generations:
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
                   "reached": int(sum(r.reached for r in results)), "sigma": float(es.sigma), "generation_s": dt}
            stats.append(row)
            (out / GENERATIONS_DIR).mkdir(exist_ok=True)
            genome_io.save_controller_json(out / GENERATIONS_DIR / f"{gen:04d}.json", mean_genome, neat_text,
                                           task.to_dict(), args.arena)
            genome_io.save_controller(out, mean_genome, neat_text, task.to_dict(), args.arena)
            genome_io.write_atomic(out / CHECKPOINT, pickle.dumps((es, stats)))
            run = {"command": command, "learner": "cma-es", "seed": args.seed, "generations_run": len(stats),
                   "wall_s": round(wall, 1), "stats": stats, **run_info,
                   "versions": {"snake-neat": __version__, "python": platform.python_version(), "cma": cma.__version__},
                   **provenance()}
            genome_io.write_atomic(out / "run.json", json.dumps(run, indent=1) + "\n")
            err(f"cma gen {gen:3d}  best {row['best_score']:.3f}  mean {row['mean_score']:.3f}  "
                f"episodes reached {row['reached']}  sigma {row['sigma']:.3f}  {dt:.1f} s/gen")
    except KeyboardInterrupt:
        err(f"interrupted: the checkpoint of generation {len(stats)} is in {out}; continue with --resume")
        return 130
    finally:
        executor.close()
    err(f"snake-train cma: done, {len(stats)} generations; wrote {out}/best.pkl (the distribution mean)")
    return 0
