"""snake-train: evolve a controller with neat-python in the PyBullet world."""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from snakeneat import task as task_mod
from snakeneat.cli_options import fail, parents
from snakeneat.neat_config import load_neat_config
from snakeneat.train import neat_setup, options
from snakeneat.train.executors import RayExecutor, local_executor
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.trainer import Interrupted, train


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-train", description=__doc__,
                                 parents=parents(workers=True),
                                 epilog="snake-train run --help: a whole pipeline from a recipe file (recipes/); "
                                        "snake-train pick --help: rank trained controllers on held-out starts; "
                                        "snake-train cma --help: CMA-ES on a fixed linear topology; "
                                        "snake-train ablate --help: the head-angle ablation. "
                                        "docs/training-options.md: every option, with its recipe key")
    options.add_flags(ap, options.NEAT)
    add_run_flags(ap)
    return ap


def add_run_flags(ap: argparse.ArgumentParser) -> None:
    """The flags of where and how a run executes, not what it trains (not recipe keys)."""
    ap.add_argument("--executor", choices=["local", "ray"], default="local", help="local processes or a Ray cluster")
    ap.add_argument("--address", default=None, help="Ray cluster address (with --executor ray; default: start a local Ray)")
    ap.add_argument("--out", required=True, type=Path,
                    help="output folder: best.pkl, best.json, statistics.csv, fitness.png, run.json, checkpoint")
    ap.add_argument("--resume", action="store_true", help="continue from the checkpoint in --out")


def train_neat(opts: dict, *, out: Path, workers: int, resume: bool, command: list[str], executor_kind: str = "local",
               address: str | None = None, init_from: Path | None = None, run_info: dict | None = None):
    """One NEAT run of resolved options (train/options.py); the RunState. ValueError or OSError
    on bad input, before anything runs; RuntimeError if Ray is missing; Interrupted."""
    task = task_mod.load_task(opts["task"])
    neat_config = load_neat_config(opts["config"], num_inputs=task.num_inputs)
    neat_text = Path(opts["config"]).read_text()
    if opts["pop_size"] is not None:
        neat_config.pop_size = opts["pop_size"]
    if opts["keep_going"]:
        neat_config.no_fitness_termination = True
    arenas = arena_mod.parse_arena_list(opts["arena"])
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
                     run_info={**seed_info, "options": _jsonable(opts), **(run_info or {})},
                     accumulate=opts["accumulate"])
    finally:
        executor.close()


def _jsonable(opts: dict) -> dict:
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in opts.items()}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    sub = {"run": "snakeneat.train.recipe", "ablate": "snakeneat.train.ablation", "cma": "snakeneat.train.cma_learner",
           "pick": "snakeneat.train.pick"}
    if argv[:1] and argv[0] in sub:
        return importlib.import_module(sub[argv[0]]).main(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        if args.workers < 1:
            raise ValueError("--workers must be at least 1")
        opts = options.from_args(args, options.NEAT)
        init_from = Path(opts["init_from"]) if opts["init_from"] else None
        state = train_neat(opts, out=args.out, workers=args.workers, resume=args.resume, command=["snake-train", *argv],
                           executor_kind=args.executor, address=args.address, init_from=init_from)
    except (ValueError, OSError, RuntimeError) as e:
        return fail("snake-train", str(e))
    except Interrupted:
        return 130
    best = state.best_genome
    print(f"snake-train: done, {len(state.stats)} generations, best fitness {best.fitness:.1f}; "
          f"first goal at generation {state.first_goal_generation}; wrote {args.out}/best.pkl", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
