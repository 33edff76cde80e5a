"""``snake-train pick``: choose among trained controllers on the protocol's selection seeds.

Training scores a genome on few episodes, and in this chaotic contact physics a genome can
be selected for lucky ones. ``pick`` runs every candidate through the evaluation protocol
(train/protocol.py) on its *selection* range (episode seeds 3,000,000 and up, layouts
random:60000 and up; train/seeds.py), which no training run and no report uses, and ranks
them by episodes that reached the goal over all conditions, then mean collisions, then mean
steps. The shipped controller is then reported on the report range, which nothing chose
on. The table, the seeds and the command go to stdout (``--json``: one object), so the
choice can be repeated.

Having ranked many candidates on the same episodes, the best of them has been selected
partly for those episodes; ``--skip N`` measures the finalists again on selection episodes
none of them met (each condition's episodes from the N-th on: with ``--skip 20``, new to a
pick of the default 20 starts and 10 layouts).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

from snakeneat import genome_io
from snakeneat.cli_options import fail, parents, summary
from snakeneat.train import protocol, seeds
from snakeneat.train.sim.results import wilson

RANK_KEYS = {"reached": "episodes that reached the goal, most first", "clean": "collision-free successes, most first",
             "collisions": "mean collisions an episode, fewest first", "steps": "mean steps an episode, fewest first"}
DEFAULT_RANK = ("reached", "collisions", "steps")


def rank(candidates: list[str], starts: int, layouts: int, workers: int, skip: int = 0,
         order: tuple[str, ...] = DEFAULT_RANK, progress=None,
         conditions: tuple[str, ...] | None = None) -> tuple[list[dict], list[dict]]:
    """Every candidate on the same selection episodes, ranked by ``order`` (keys of
    ``RANK_KEYS``), ties kept in the candidates' order; (ranking, every episode).
    ``conditions``: these of the protocol's conditions, robust or stress (default: the robust set)."""
    results = protocol.run(candidates, starts, layouts, "select", workers, progress=progress, skip=skip,
                           conditions=conditions, condition_set="all" if conditions else "robust")
    ranking = []
    for ci, spec in enumerate(candidates):
        rs = [r for r in results if r["controller"] == ci]
        reached = sum(r["reached_goal"] for r in rs)
        ranking.append({"candidate": spec, "reached": reached, "episodes": len(rs), "wilson95": list(wilson(reached, len(rs))),
                        "collision_free": sum(r["reached_goal"] and r["collisions"] == 0 for r in rs),
                        "collisions_mean": statistics.fmean(r["collisions"] for r in rs),
                        "steps_mean": statistics.fmean(r["steps"] for r in rs),
                        "control_steps": sum(r["steps"] for r in rs)})
    sort_value = {"reached": lambda r: -r["reached"], "clean": lambda r: -r["collision_free"],
                  "collisions": lambda r: r["collisions_mean"], "steps": lambda r: r["steps_mean"]}
    ranking.sort(key=lambda r: tuple(sort_value[k](r) for k in order))  # a stable sort: ties keep the given order
    return ranking, results


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="snake-train pick", description=summary(__doc__),
                                 parents=parents(workers=True, json=True))
    ap.add_argument("candidates", nargs="+",
                    help="best.pkl / best.json / policy.npz files (or baselines, twin:PATH), each with @TASK to run it with another "
                         "task (a preset or a TOML file: best.pkl@nav-brisk)")
    ap.add_argument("--starts", type=int, default=30, help="episodes per paper condition and candidate (default: 30)")
    ap.add_argument("--layouts", type=int, default=20, help="selection layouts, one episode each (default: 20)")
    ap.add_argument("--skip", type=int, default=0, metavar="N",
                    help="leave out each condition's first N episodes, for a second look on new ones (default: 0)")
    ap.add_argument("--conditions", default=None, metavar="A,B",
                    help="rank on these of the protocol's conditions, robust or stress (snake-eval protocol --list): "
                         "for example nominal,layouts,combined (default: the robust set)")
    ap.add_argument("--out", type=Path, default=None, help="also write pick.json (the ranking and every episode) here")
    args = ap.parse_args(argv)
    err = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    try:
        if min(args.starts, args.layouts, args.workers) < 1:
            raise ValueError("--starts, --layouts and --workers must be at least 1")
        if args.skip < 0:
            raise ValueError("--skip must be 0 or more")
        conditions = tuple(args.conditions.split(",")) if args.conditions else None
        ranking, results = rank(args.candidates, args.starts, args.layouts, args.workers, args.skip,
                                progress=lambda d, t: err(f"  {d}/{t} episodes"), conditions=conditions)
    except (ValueError, OSError) as e:  # a bad candidate or layout count, before any episode runs
        return fail("snake-train pick", e)
    command = "snake-train pick " + " ".join(argv)
    first = seeds.SELECT_LAYOUTS.start + args.skip
    span = (f"selection seeds: episodes {seeds.SELECT_EPISODES.start:,} and up"
            + (f" (each condition's from index {args.skip} on)" if args.skip else "")
            + f", layouts random:{first}-{first + args.layouts - 1} (train/seeds.py)")
    doc = {"command": command, "seeds": span, "ranking": ranking, "rows": protocol.summarise(results, args.candidates)}
    if args.out:
        genome_io.write_atomic(args.out / "pick.json", json.dumps({**doc, "episodes": results}, indent=1) + "\n")
    if args.json:
        print(json.dumps(doc))
    else:
        print(f"`{command}`\n\n{span}\n\n| candidate | goal reached (95% interval) | collision-free | mean collisions "
              "| mean steps |\n| --- | --- | --- | --- | --- |")
        for r in ranking:
            lo, hi = r["wilson95"]
            print(f"| {r['candidate']} | {r['reached']}/{r['episodes']} ({100 * lo:.1f}-{100 * hi:.1f}%) | "
                  f"{r['collision_free']}/{r['episodes']} | {r['collisions_mean']:.2f} | {r['steps_mean']:.0f} |")
    return 0
