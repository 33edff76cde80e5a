"""snake-train: evolve a controller with neat-python in the PyBullet world."""

from __future__ import annotations

import argparse
import importlib
import sys

from snakeneat.cli_options import fail, parents
from snakeneat.train import options
from snakeneat.train.trainer import Interrupted, train_neat


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-train", description=__doc__,
                                 parents=parents(workers=True),
                                 epilog="snake-train run --help: a whole pipeline from a recipe file (recipes/); "
                                        "snake-train pick --help: rank trained controllers on held-out starts; "
                                        "snake-train cma --help: CMA-ES on a fixed linear topology; "
                                        "snake-train ppo --help: PPO (stable-baselines3) on the same inputs; "
                                        "snake-train curve --help: learning curves of runs side by side; "
                                        "snake-train ablate --help: the head-angle ablation. "
                                        "docs/training-options.md: every option, with its recipe key")
    options.add_flags(ap, options.NEAT)
    options.add_run_flags(ap)
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    sub = {"run": "snakeneat.train.recipe", "ablate": "snakeneat.train.ablation", "cma": "snakeneat.train.cma_learner",
           "pick": "snakeneat.train.pick", "ppo": "snakeneat.train.ppo_learner",
           "curve": "snakeneat.train.curves"}
    if argv[:1] and argv[0] in sub:
        return importlib.import_module(sub[argv[0]]).main(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        if args.workers < 1:
            raise ValueError("--workers must be at least 1")
        opts = options.from_args(args, options.NEAT)
        state = train_neat(opts, out=args.out, workers=args.workers, resume=args.resume, command=["snake-train", *argv],
                           executor_kind=args.executor, address=args.address)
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
