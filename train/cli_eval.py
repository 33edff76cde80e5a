"""snake-eval: run a controller in the simulated arena and report the paper's metrics."""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

from snakeneat import genome_io
from snakeneat.cli_options import fail, no_command, nothing_named, parents, parse_jitter, run_command, with_commands
from snakeneat.train.controllers import load
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.sim import plots, results
from snakeneat.train.sim.baselines import BASELINES
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import failure, outcome, representative, run_episode

SUMMARY_KEYS = ("steps", "routing_time_10ms_s", "collisions", "fitness", "final_distance_m", "path_length_m")


COMMANDS = {  # name: (module, what it does)
    "protocol": ("snakeneat.train.cli_protocol", "the evaluation protocol: success with 95% intervals on held-out seeds"),
    "compare": ("snakeneat.train.compare", "one side-by-side table of learners, from their records"),
}


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-eval", usage="snake-eval [COMMAND] [options] [genome]",
                                 description=with_commands(__doc__, COMMANDS,
                                                           "without a command: episodes of one controller, "
                                                           "with the options below."),
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 parents=parents(arena="paper", task=None, jitter=True, seed=0, json=True))
    ap.add_argument("genome", nargs="?", help="a trained controller: best.pkl, best.json or a dense-MLP policy.npz "
                                              "(or a bare genome pickle with --config)")
    ap.add_argument("--controller", help="a baseline (straight, reactive) or twin:PATH, an exported controller_twin.py")
    ap.add_argument("--config", help="NEAT config for a bare pickled genome")
    ap.add_argument("--runs", type=int, default=1, help="episodes; with more than one, the start pose is jittered (default: 1)")
    ap.add_argument("--plot", type=Path, default=None, help="trajectory PNG (default: out/trajectory-CONTROLLER-ARENA.png)")
    ap.add_argument("--figures", type=Path, default=None,
                    help="folder for the paper's figures (path, dynamics, torques, snapshots) and results.md, "
                         "which adds the straight and reactive baselines measured on the same starts; with a list "
                         "of layouts: layouts.png (every layout's path) and layouts.json")
    return ap


def _fail(msg: str | BaseException) -> int:
    return fail("snake-eval", msg)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        return nothing_named("snake-eval", COMMANDS, "a controller file (or --controller NAME) for its episodes")
    if (code := run_command(argv, COMMANDS)) is not None:
        return code
    if not argv[0].startswith("-") and not Path(argv[0]).suffix and not Path(argv[0]).exists():
        return no_command("snake-eval", argv[0], COMMANDS, also=" or controller file")
    args = build_parser().parse_args(argv)
    if (args.genome is None) == (args.controller is None):
        return _fail("give either a genome file or --controller straight|reactive")
    if args.runs < 1:
        return _fail("--runs must be at least 1")
    try:
        jitter = parse_jitter(args.jitter)
    except ValueError as e:
        return _fail(e)
    try:
        layouts = arena_mod.parse_arena_list(args.arena)
        layout = layouts[0]
        if args.controller and not (args.controller in BASELINES or args.controller.startswith("twin:")):
            raise ValueError(f"--controller must be one of {', '.join(sorted(BASELINES))} or twin:PATH, not {args.controller!r}")
        controller, task = load(args.controller or args.genome, args.task, args.config)
        name = controller.name
        size = genome_io.controller_size(controller.genome, controller.neat_config) if args.genome else None
    except (ValueError, OSError) as e:
        return _fail(e)

    if len(layouts) > 1:
        return _over_layouts(layouts, task, controller, name, args, jitter)
    env = SnakeEnv(layout, task, goal_radius="eval", start_jitter=jitter if args.runs > 1 else (0.0, 0.0),
                   visuals=args.figures is not None)
    runs, traces = _runs(env, controller, name, args)
    result = dict(runs[0]) if args.runs == 1 else _summary(name, layout.name, runs)
    if size:
        result.update(size)
    plot = args.plot or Path("out") / f"trajectory-{name}-{layout.name.replace(':', '')}.png"
    plots.trajectory(layout, {f"{name} run {k + 1}": t.head_xy for k, t in enumerate(traces)}, plot,
                     title=f"{name} in {layout.name}")
    result["trajectory_png"] = str(plot)
    if args.figures:
        baselines = {}
        for b in ("straight", "reactive"):
            print(f"baseline {b}:", file=sys.stderr)
            baselines[b] = _runs(env, BASELINES[b](), b, args)
        _figures(args, env, controller, layout, name, runs, traces, size, baselines)
        result["figures"] = str(args.figures)
    env.close()
    if args.json:
        print(json.dumps(result))
    else:
        for k, v in result.items():
            if k != "runs":
                print(f"{k:22s} {v}")
    return 0


def _over_layouts(layouts, task, controller, name, args, jitter) -> int:
    """Each layout in turn: success per layout, and over all of them."""
    rows, mosaic = [], []
    for layout in layouts:
        env = SnakeEnv(layout, task, goal_radius="eval", start_jitter=jitter if args.runs > 1 else (0.0, 0.0))
        print(f"{layout.name}:", file=sys.stderr)
        runs, traces = _runs(env, controller, name, args)
        env.close()
        mosaic.append((layout, traces[0].head_xy, bool(runs[0]["reached_goal"])))
        rows.append({"arena": layout.name, **outcome(runs)})
    total = sum(r["runs"] for r in rows)
    result = {"controller": name, "arenas": rows, "success_rate": sum(r["reached"] for r in rows) / total}
    if args.figures:
        source = args.genome or args.controller
        plots.layouts_mosaic(mosaic, args.figures / "layouts.png",
                             f"{source}: goal in {sum(r['reached'] for r in rows)} of {total} episodes")
        genome_io.write_atomic(args.figures / "layouts.json", json.dumps(
            {"command": "snake-eval " + " ".join(sys.argv[1:]), **result}, indent=1) + "\n")
        result["figures"] = str(args.figures)
    if args.json:
        print(json.dumps(result))
    else:
        for r in rows:
            print(f"{r['arena']:12s} {r['reached']}/{r['runs']} reached, {r['steps_mean']:.0f} steps, "
                  f"{r['collisions_mean']:.1f} collisions")
        print(f"success rate {result['success_rate']:.2f}")
    return 0


def _runs(env, controller, name, args):
    runs, traces = [], []
    for k in range(args.runs):
        m, trace = run_episode(env, controller, seed=args.seed + k, record=True)
        m["failure"] = failure(m, env.max_collisions)
        m["controller"] = name
        runs.append(m)
        traces.append(trace)
        print(f"run {k + 1}/{args.runs}: {'GOAL' if m['reached_goal'] else 'no goal'}, {m['steps']} steps, "
              f"{m['collisions']} collisions, fitness {m['fitness']:.1f}, {m['final_distance_m']:.2f} m to go", file=sys.stderr)
    return runs, traces


def _figures(args, env, controller, layout, name, runs, traces, size, baselines) -> None:
    """The paper's figures drawn from representative runs, labelled with what they are."""
    d = args.figures
    picks = representative(runs)  # runs carry their failure kind (_runs)
    label = {k: f"{name} {what} (run {k + 1} of {len(runs)}: {runs[k]['steps']} steps, {runs[k]['collisions']} collisions)"
             for what, k in picks.items()}
    paths = {label[k]: traces[k].head_xy for k in picks.values()}
    paths.update({f"{b} (run 1)": ts[0].head_xy for b, (_rs, ts) in baselines.items()})
    plots.trajectory(layout, paths, d / "path.png", title=f"paths in {layout.name}")
    main_k = next(iter(picks.values()))  # the median success if there is one
    plots.dynamics({label[main_k]: traces[main_k], **{f"{b} (run 1)": ts[0] for b, (_rs, ts) in baselines.items()}},
                   d / "dynamics.png")
    plots.torques(traces[main_k], d / "torques.png")
    _m, rendered = run_episode(env, controller, seed=args.seed + main_k, record=True, render_every=25)  # deterministic
    plots.snapshots(rendered.frames, d / "snapshots.png")
    command = "snake-eval " + " ".join(sys.argv[1:])
    rows = [(name.upper() if name == "neat" else name, runs, size)]
    rows += [(b, rs, None) for b, (rs, _ts) in baselines.items()]
    note = "Figures: " + "; ".join(label[k] for k in picks.values()) + "."
    genome_io.write_atomic(d / "results.md", results.table(rows, layout.name, args.runs, command) + "\n" + note + "\n")


def _summary(name: str, arena: str, runs: list[dict]) -> dict:
    out = {"controller": name, "arena": arena, "runs": runs, "reached_goal": all(r["reached_goal"] for r in runs),
           "success_rate": sum(r["reached_goal"] for r in runs) / len(runs)}
    for key in SUMMARY_KEYS:
        vals = [float(r[key]) for r in runs]
        out[f"{key}_mean"] = statistics.fmean(vals)
        out[f"{key}_std"] = statistics.pstdev(vals)
    return out


if __name__ == "__main__":
    sys.exit(main())
