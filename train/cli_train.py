"""snake-train: evolve a controller with neat-python in the PyBullet world."""

from __future__ import annotations

import argparse
import sys

from snakeneat.cli_options import fail, no_command, nothing_named, parents, run_command, with_commands
from snakeneat.train import options
from snakeneat.train.trainer import Interrupted, train_neat

COMMANDS = {  # name: (module, what it does)
    "run": ("snakeneat.train.recipe", "a whole pipeline from a recipe file (recipes/): stages, selection, store"),
    "pick": ("snakeneat.train.pick", "rank trained controllers on held-out starts"),
    "cma": ("snakeneat.train.cma_learner", "CMA-ES on a fixed linear topology"),
    "ppo": ("snakeneat.train.ppo_learner", "PPO (stable-baselines3) on the same task and inputs"),
    "curve": ("snakeneat.train.curves", "learning curves of runs side by side, in one figure"),
    "ablate": ("snakeneat.train.ablation", "the head-angle ablation of a recipe, judged by the protocol"),
}

DESCRIPTION = with_commands(__doc__, COMMANDS,
                            "without a command: one NEAT run, with the options below.")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-train", usage="snake-train [COMMAND] [options]",
                                 description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter,
                                 parents=parents(workers=True),
                                 epilog="docs/training-options.md: every option, with its recipe key")
    options.add_flags(ap, options.NEAT)
    options.add_run_flags(ap)
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        return nothing_named("snake-train", COMMANDS, "--out DIR for one NEAT run")
    if (code := run_command(argv, COMMANDS)) is not None:
        return code
    if not argv[0].startswith("-"):
        return no_command("snake-train", argv[0], COMMANDS)
    args = build_parser().parse_args(argv)
    try:
        if args.workers < 1:
            raise ValueError("--workers must be at least 1")
        opts = options.from_args(args, options.NEAT)
        state = train_neat(opts, out=args.out, workers=args.workers, resume=args.resume, command=["snake-train", *argv],
                           executor_kind=args.executor, address=args.address)
    except (ValueError, OSError, RuntimeError) as e:
        return fail("snake-train", e)
    except Interrupted:
        return 130
    best = state.best_genome
    print(f"snake-train: done, {len(state.stats)} generations, best fitness {best.fitness:.1f}; "
          f"first goal at generation {state.first_goal_generation}; wrote {args.out}/best.pkl", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
