"""snake-eval protocol: the evaluation protocol (train/protocol.py) for one or more controllers."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from snakeneat import genome_io
from snakeneat.cli_options import fail, parents, summary
from snakeneat.train import protocol
from snakeneat.train.controllers import load, split_spec
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.sim import plots
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import jittered_start, run_episode


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-eval protocol", description=summary(protocol.__doc__),
                                 parents=parents(workers=True, json=True),
                                 epilog="Conditions: " + "; ".join(f"{c.name}: {c.what}" for c in protocol.CONDITIONS)
                                 + ". The stress set: " + "; ".join(f"{c.name}: {c.what}" for c in protocol.STRESS))
    ap.add_argument("controllers", nargs="+",
                    help="best.pkl / best.json / policy.npz, a baseline (straight, reactive, gap) or twin:PATH, each with @TASK "
                         "to run it with another task (best.pkl@nav-brisk); each runs every episode")
    ap.add_argument("--seeds", choices=["report", "select"], default="report",
                    help="report: the held-out range every published figure uses (default); select: the range for "
                         "choosing and tuning controllers")
    ap.add_argument("--starts", type=int, default=200, help="episodes per paper condition (default: 200)")
    ap.add_argument("--layouts", type=int, default=50, help="random layouts, one episode each (default: 50)")
    ap.add_argument("--set", dest="condition_set", choices=list(protocol.CONDITION_SETS), default="robust",
                    help="robust: starts, range noise, layouts and frame loss (default); stress: the robot it will "
                         "meet (servo lag, latency, grip, drag, mass, torque, localisation error, dead rays, all of "
                         "them at once), on the nominal starts; all: both")
    ap.add_argument("--conditions", default=None, metavar="NAME,...",
                    help="only these conditions of the set (default: all; each episode's seed is the same either way)")
    ap.add_argument("--out", type=Path, default=Path("out/protocol"),
                    help="folder: protocol.md, protocol.json, protocol.png, collisions.png, representative runs "
                         "(default: out/protocol)")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser().parse_args(argv)
    err = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    if args.starts < 1 or args.layouts < 1 or args.workers < 1:
        return fail("snake-eval protocol", "--starts, --layouts and --workers must be at least 1")
    t0 = time.perf_counter()

    def progress(done, total):
        if not done:  # the controllers are read and the episodes planned
            err(f"snake-eval protocol: {len(args.controllers)} controller(s), {total:,} episodes on {args.workers} "
                f"worker(s), {args.seeds} seeds, {args.condition_set} set")
            return
        dt = time.perf_counter() - t0
        err(f"  {done}/{total} episodes, {dt:.0f} s, ETA {dt / done * (total - done):.0f} s")

    try:
        conditions = tuple(c.strip() for c in args.conditions.split(",")) if args.conditions else None
        results = protocol.run(args.controllers, args.starts, args.layouts, args.seeds, args.workers, progress,
                               conditions=conditions, condition_set=args.condition_set)
    except (ValueError, OSError) as e:  # a bad controller or layout count, before any episode runs
        return fail("snake-eval protocol", e)
    rows = protocol.summarise(results, args.controllers)
    command = "snake-eval protocol " + " ".join(argv)
    md = protocol.table(rows, command, args.seeds)
    out = args.out
    genome_io.write_atomic(out / "protocol.md", md)
    plots.protocol_rates(rows, out / "protocol.png")
    episodes = sum(r["episodes"] for r in rows if r["obstacles_hit"] is not None) // len(args.controllers)
    plots.collision_map(arena_mod.load_layout("paper"),
                        {spec: protocol.paper_obstacles_hit(rows, spec) for spec in dict.fromkeys(args.controllers)},
                        out / "collisions.png", title=f"collision events per cylinder, {episodes} episodes in paper")
    figures = {}
    for ci, spec in enumerate(args.controllers):
        picks = protocol.representative(results, ci)
        if picks:
            path, task = split_spec(spec)
            name = Path(path).parent.name if Path(path).suffix in (".pkl", ".json") else path.replace(":", "-").replace("/", "_")
            name += f"@{Path(task).stem}" if task else ""
            figures[spec] = str(out / f"representative-{name}.png")
            _draw_representative(spec, picks, Path(figures[spec]))
    doc = {"command": command, "seeds": args.seeds, "set": args.condition_set, "wall_s": round(time.perf_counter() - t0, 1), "rows": rows,
           "representative": {s: str(p) for s, p in figures.items()}, "episodes": results}
    genome_io.write_atomic(out / "protocol.json", json.dumps(doc, indent=1) + "\n")
    if args.json:
        print(json.dumps({k: v for k, v in doc.items() if k != "episodes"}))
    else:
        print(md)
    err(f"snake-eval protocol: wrote {out}/protocol.md, protocol.json, protocol.png, collisions.png in {doc['wall_s']:.0f} s")
    return 0


def _draw_representative(spec: str, picks: dict, path: Path) -> None:
    """The chosen episodes again, recorded (episodes are deterministic), on one figure."""
    controller, task = load(spec)
    layout = arena_mod.load_layout("paper")
    env = SnakeEnv(layout, task, goal_radius="eval")
    cond = protocol.CONDITIONS[0]
    paths = {}
    for label, r in picks.items():
        m, trace = run_episode(env, controller, seed=r["seed"], record=True,
                               start_offset=jittered_start(r["seed"], cond.jitter))
        paths[f"{label}: seed {r['seed']}, {m['steps']} steps, {m['collisions']} collisions"] = trace.head_xy
    env.close()
    plots.trajectory(layout, paths, path, title=f"{spec}\n{cond.what}: representative runs")
