"""``snake-train ablate``: the paper's head-angle ablation (tab:head_angle_ablation).

One evolution per maximum head angle, each with the same seed and budget; each row is the
best genome of its run, evaluated from the nominal start (0.5 m goal rule): collisions,
steps to the goal (or "-"), and its final training fitness. The table and the exact command
go to OUT/ablation.md, every run's files (checkpoints included) to RUNS/head-DEG/; an
interrupted ablation continues where it stopped when run again.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from snakeneat import task as task_mod
from snakeneat.cli_options import fail, parents
from snakeneat.genome_io import write_atomic
from snakeneat.neat_config import load_neat_config
from snakeneat.train import neat_setup
from snakeneat.train.evaluate import TrainRule
from snakeneat.train.executors import local_executor
from snakeneat.train.neat_controller import NeatController
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode
from snakeneat.train.trainer import Interrupted, train

PAPER = {30: (4, 1523, 2145.6), 45: (0, 1781, 2181.1), 60: (3, 2203, 1872.7), 90: (2, 1927, 1812.2), 180: (4, 2046, 1730.7)}


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="snake-train ablate", description=__doc__.splitlines()[0],
                                 parents=parents(task="steer", arena="paper", seed=1, workers=True))
    ap.add_argument("--head-angles", default="30,45,60,90,180", help="maximum head angles in degrees (default: the paper's)")
    ap.add_argument("--config", default=str(neat_setup.PAPER_CONFIG))
    ap.add_argument("--generations", type=int, default=20, help="budget of each run (default: 20)")
    ap.add_argument("--starts", type=int, default=1, help="episodes per genome, as snake-train --starts (default: 1)")
    ap.add_argument("--init-from", type=Path, default=None,
                    help="fine-tune this controller for each angle instead of evolving from random genomes "
                         "(as snake-train --init-from; use --config train/configs/finetune.ini)")
    ap.add_argument("--out", type=Path, default=Path("out/ablation"), help="folder of ablation.md (default: out/ablation)")
    ap.add_argument("--runs-dir", type=Path, default=Path("runs/ablation"), help="folder of the runs (default: runs/ablation)")
    args = ap.parse_args(argv)
    try:
        angles = [float(a) for a in args.head_angles.split(",")]
        if min(args.generations, args.workers, args.starts) < 1:
            raise ValueError("--generations, --workers and --starts must be at least 1")
        neat_config = load_neat_config(args.config)
        init_genome, run_info = neat_setup.load_seed_genome(args.init_from, neat_config) if args.init_from else (None, None)
        base = task_mod.load_task(args.task)
        arenas = arena_mod.parse_arena_list(args.arena)
    except (ValueError, OSError) as e:
        return fail("snake-train ablate", str(e))
    neat_config.no_fitness_termination = True
    rows = []
    for angle in angles:
        task = base.replace(head_angle={"max_deg": angle})
        out = args.runs_dir / f"head-{angle:g}"
        print(f"snake-train ablate: max head angle {angle:g} deg -> {out}", file=sys.stderr)
        executor = local_executor(arenas, task, neat_config, args.workers, TrainRule(args.starts))
        try:
            state = train(neat_config=neat_config, neat_config_text=Path(args.config).read_text(), task=task,
                          arena_spec=args.arena, executor=executor, generations=args.generations, seed=args.seed,
                          out_dir=out, resume=True, checkpoint_every=1, command=["snake-train", "ablate", *argv],
                          init_from=init_genome, run_info=run_info)
        except Interrupted:
            return 130
        finally:
            executor.close()
        best = state.population.best_genome
        env = SnakeEnv(arenas[0], task, goal_radius="eval")
        m, _ = run_episode(env, NeatController(best, neat_config, task))
        env.close()
        rows.append((angle, m["collisions"], m["steps"] if m["reached_goal"] else None, best.fitness))
    origin = (f"fine-tuned from `{args.init_from}` (generation 0: it and mutated copies)" if args.init_from
              else "evolved from random genomes")
    lines = [f"# Head-angle ablation in `{args.arena}`", "",
             f"Made by `snake-train ablate {' '.join(argv)}`: each run {args.generations} generations of "
             f"`{args.config}`, {origin}, seed {args.seed}, task `{args.task}`, {args.starts} start(s) per genome; "
             "the best genome of each run from the nominal start (0.5 m goal rule). A reduced budget: the paper "
             "trains each angle from scratch and does not give its budget.", "",
             "| max head angle (deg) | collisions | steps to goal | final fitness | paper: collisions / steps / fitness |",
             "| --- | --- | --- | --- | --- |"]
    for angle, coll, steps, fit in rows:
        p = PAPER.get(int(angle))
        lines.append(f"| {angle:g} | {coll} | {steps if steps is not None else '- (not reached)'} | {fit:.1f} | "
                     f"{'%d / %d / %.1f' % p if p else '-'} |")
    write_atomic(args.out / "ablation.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0
