"""``snake-train pick``: choose among trained controllers on held-out starts.

Training scores a genome on few starts, and in this chaotic contact physics a genome can be
selected for lucky ones. ``pick`` runs every candidate from the same N jittered starts
(seeds S..S+N-1 of snake-eval's jitter: keep them apart from the seeds a controller is
finally reported on, 0-4 by default) under the evaluation rule and ranks them by goals
reached, then mean collisions, then mean steps. The table and the command go to stdout
(``--json``: one object) so the choice of a shipped controller can be repeated.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from snakeneat.train import arena as arena_mod
from snakeneat.train import config as task_mod
from snakeneat.train import genome_io
from snakeneat.train.env import SnakeEnv
from snakeneat.train.episode import outcome, run_episode
from snakeneat.train.evaluate import START_JITTER
from snakeneat.train.neat_controller import NeatController


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="snake-train pick", description=__doc__.splitlines()[0])
    ap.add_argument("candidates", nargs="+", type=Path, help="best.pkl or best.json files")
    ap.add_argument("--arena", default="paper")
    ap.add_argument("--runs", type=int, default=10, help="jittered starts per candidate (default: 10)")
    ap.add_argument("--seed", type=int, default=100, help="seed of the first start (default: 100, apart from snake-eval's 0-4)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    try:
        if args.runs < 1:
            raise ValueError("--runs must be at least 1")
        layout = arena_mod.load_layout(args.arena)
        loaded = [(p, *genome_io.load_controller(p)) for p in args.candidates]
    except (ValueError, OSError) as e:
        print(f"snake-train pick: error: {e}", file=sys.stderr)
        return 2
    rows = []
    for path, genome, neat_config, _text, task_dict, _arena in loaded:
        task = task_mod.resolve_task(None, task_dict, str(path))
        env = SnakeEnv(layout, task, goal_radius="eval", start_jitter=START_JITTER)
        controller = NeatController(genome, neat_config, task)
        runs = [run_episode(env, controller, seed=args.seed + k)[0] for k in range(args.runs)]
        env.close()
        rows.append({"candidate": str(path), **outcome(runs)})
        print(f"{path}: goal in {rows[-1]['reached']}/{args.runs}", file=sys.stderr)
    rows.sort(key=lambda r: (-r["reached"], r["collisions_mean"], r["steps_mean"]))
    command = "snake-train pick " + " ".join(argv)
    if args.json:
        print(json.dumps({"command": command, "arena": layout.name, "seeds": [args.seed, args.seed + args.runs - 1],
                          "ranking": rows}))
    else:
        print(f"`{command}`\n\n| candidate | goal reached | mean collisions | mean steps |\n| --- | --- | --- | --- |")
        for r in rows:
            print(f"| {r['candidate']} | {r['reached']}/{r['runs']} | {r['collisions_mean']:.1f} | {r['steps_mean']:.0f} |")
    return 0
