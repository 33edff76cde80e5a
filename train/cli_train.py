"""snake-train: evolve a controller with neat-python in the PyBullet world."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from snakeneat import task as task_mod
from snakeneat.cli_options import fail, parents, parse_jitter
from snakeneat.neat_config import load_neat_config
from snakeneat.train import neat_setup
from snakeneat.train.evaluate import SCORES, TrainRule
from snakeneat.train.executors import RayExecutor, local_executor
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.trainer import Interrupted, train


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-train", description=__doc__,
                                 parents=parents(task="paper", arena="paper", jitter=True, seed=1, workers=True),
                                 epilog="snake-train ablate --help: the head-angle ablation (one run per angle); "
                                        "snake-train pick --help: rank trained controllers on held-out starts; "
                                        "snake-train cma --help: CMA-ES on a fixed linear topology")
    ap.add_argument("--config", default=str(neat_setup.PAPER_CONFIG), help="NEAT config (default: the paper's, train/configs/paper.ini)")
    ap.add_argument("--starts", type=int, default=1,
                    help="episodes per layout: the layout's start, then K-1 fixed offsets within +-2 cm, +-2 deg "
                         "for genomes that reach the goal from it (default: 1)")
    ap.add_argument("--resample-starts", nargs="?", const="jittered", choices=["jittered", "all"], default=None,
                    help="draw the jittered starts anew each generation (seeded by it) instead of fixing them for the run; "
                         "'all': the first start too, so no start is seen twice")
    ap.add_argument("--every-start", action="store_true",
                    help="run all K starts for every genome, not only for those that reach the goal from the first")
    ap.add_argument("--pop-size", type=int, default=None, help="genomes per generation, instead of the config's pop_size")
    ap.add_argument("--max-collisions", type=int, default=None,
                    help="end training episodes on this many collisions plus one, fewer than the task's limit (6), which "
                         "evaluation keeps: select genomes that reach the goal with collisions to spare")
    ap.add_argument("--accumulate", action="store_true",
                    help="with --resample-starts: a surviving genome's fitness is its mean over every generation it was "
                         "evaluated in, and best.pkl is the fittest by that mean among genomes evaluated in 3 or more")
    ap.add_argument("--score", choices=SCORES, default="fitness",
                    help="per-episode score: the paper's fitness (default); 'goal': 2 for the goal + fraction of the "
                         "distance covered - 0.1 a collision - 0.1 per 1,000 steps of a successful run; 'clean': as "
                         "goal, but the goal is worth 1 + 1 / (1 + collisions) and no collision penalty")
    ap.add_argument("--collision-penalty", type=float, default=0.1,
                    help="--score goal: subtracted per collision (default: 0.1)")
    ap.add_argument("--margin-m", type=float, default=0.0, metavar="M",
                    help="--score goal or clean: score the body coming within M metres of an obstacle as a collision "
                         "(contact still ends the episode as before): select for clearance (default: 0, contact only)")
    ap.add_argument("--inflate-m", type=float, default=0.0, metavar="M",
                    help="train among cylinders M metres wider in radius than the layouts' own (to the LiDAR and the "
                         "physics): narrower gaps in training than in deployment (default: 0)")
    ap.add_argument("--episode-offset", type=int, default=0, metavar="N",
                    help="draw generation g's starts, layouts and noise as generation g+N's: a fine-tune (--init-from) "
                         "meets episodes the run it starts from never saw (default: 0)")
    ap.add_argument("--train-layouts", type=int, default=0, metavar="N",
                    help="also run every genome's starts in N random layouts drawn anew each generation "
                         "(random:100000 and up, apart from the report's random:1-50)")
    ap.add_argument("--segment-m", type=float, default=0.0, metavar="M",
                    help="train on course segments: each episode starts at a random point of the course clear of the "
                         "obstacles (heading within the --jitter degrees) and ends M metres further up it, or at the "
                         "goal; needs --score goal or clean (default: 0, the whole course from the layout's start)")
    ap.add_argument("--race", action="store_true",
                    help="score every genome on the first half of its layouts (the arenas, then --train-layouts), and "
                         "only the better half of the generation on the rest too; the other half keeps its first-half "
                         "score: about a quarter fewer episodes (needs two layouts or more)")
    ap.add_argument("--range-noise-mm", type=float, default=0.0,
                    help="Gaussian LiDAR range noise of this standard deviation in every training episode")
    ap.add_argument("--generations", type=int, default=100, help="generations to run at most (default: 100)")
    ap.add_argument("--executor", choices=["local", "ray"], default="local", help="local processes or a Ray cluster")
    ap.add_argument("--address", default=None, help="Ray cluster address (with --executor ray; default: start a local Ray)")
    ap.add_argument("--out", required=True, type=Path, help="output folder: best.pkl, best.json, statistics.csv, fitness.png, run.json, checkpoint")
    ap.add_argument("--resume", action="store_true", help="continue from the checkpoint in --out")
    ap.add_argument("--keep-going", action="store_true",
                    help="run all --generations even after the config's fitness_threshold is reached (the best genome is kept)")
    ap.add_argument("--init-from", type=Path, default=None,
                    help="seed generation 0 with this trained controller (best.pkl or best.json) and mutated copies of it; "
                         "with --config train/configs/finetune.ini to fine-tune it")
    ap.add_argument("--checkpoint-every", type=int, default=5, help="generations between checkpoints (default: 5)")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["ablate"]:
        from snakeneat.train.ablation import main as ablate
        return ablate(argv[1:])
    if argv[:1] == ["cma"]:
        from snakeneat.train.cma_learner import main as cma_main
        return cma_main(argv[1:])
    if argv[:1] == ["pick"]:
        from snakeneat.train.pick import main as pick
        return pick(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        if min(args.generations, args.workers, args.checkpoint_every, args.starts) < 1:
            raise ValueError("--generations, --workers, --starts and --checkpoint-every must be at least 1")
        task = task_mod.load_task(args.task)
        neat_config = load_neat_config(args.config, num_inputs=task.num_inputs)
        neat_text = Path(args.config).read_text()
        if args.max_collisions is not None and args.max_collisions < 0:
            raise ValueError("--max-collisions must be 0 or more")
        if args.accumulate and not args.resample_starts:
            raise ValueError("--accumulate needs --resample-starts: on fixed starts every evaluation is the same")
        if args.pop_size is not None:
            if args.pop_size < 2:
                raise ValueError("--pop-size must be at least 2")
            neat_config.pop_size = args.pop_size
        if args.keep_going:
            neat_config.no_fitness_termination = True
        arenas = arena_mod.parse_arena_list(args.arena)
        jitter = parse_jitter(args.jitter)
        if min(args.train_layouts, args.range_noise_mm, args.collision_penalty, args.episode_offset, args.margin_m) < 0:
            raise ValueError("--train-layouts, --range-noise-mm, --collision-penalty, --episode-offset and --margin-m "
                             "must be 0 or more")
        if not 0 <= args.inflate_m <= 0.1:
            raise ValueError("--inflate-m must be in [0, 0.1] m (the narrowest random-layout gap is 0.65 m)")
        if args.race and len(arenas) + args.train_layouts < 2:
            raise ValueError("--race needs two layouts or more (--arena A,B or --train-layouts N)")
        if args.segment_m < 0:
            raise ValueError("--segment-m must be 0 or more")
        if args.segment_m and args.score == "fitness":
            raise ValueError("--segment-m needs --score goal or clean (the paper's fitness pays its goal bonus at the goal)")
        if args.margin_m and args.score == "fitness":
            raise ValueError("--margin-m needs --score goal or clean (the paper's fitness counts contacts only)")
        init_genome, run_info = neat_setup.load_seed_genome(args.init_from, neat_config) if args.init_from else (None, None)
    except (ValueError, OSError) as e:
        return fail("snake-train", str(e))
    rule = TrainRule(args.starts, resample=args.resample_starts is not None, nominal=args.resample_starts != "all",
                     gate=not args.every_start, max_collisions=args.max_collisions, jitter=jitter, score=args.score,
                     layouts=args.train_layouts, range_noise_mm=args.range_noise_mm,
                     collision_penalty=args.collision_penalty, episode_offset=args.episode_offset, margin_m=args.margin_m,
                     inflate_m=args.inflate_m, segment_m=args.segment_m)
    if args.executor == "ray":
        try:
            executor = RayExecutor(arenas, task, neat_config, args.workers, args.address, rule)
        except RuntimeError as e:
            return fail("snake-train", str(e))
    else:
        executor = local_executor(arenas, task, neat_config, args.workers, rule)
    command = ["snake-train", *argv]
    try:
        state = train(neat_config=neat_config, neat_config_text=neat_text, task=task, arena_spec=args.arena,
                      executor=executor, generations=args.generations, seed=args.seed, out_dir=args.out,
                      resume=args.resume, checkpoint_every=args.checkpoint_every, command=command,
                      init_from=init_genome, run_info=run_info, accumulate=args.accumulate, race=args.race)
    except Interrupted:
        return 130
    finally:
        executor.close()
    best = state.best_genome
    print(f"snake-train: done, {len(state.stats)} generations, best fitness {best.fitness:.1f}; "
          f"first goal at generation {state.first_goal_generation}; wrote {args.out}/best.pkl", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
