"""``snake-train ablate RECIPE``: the paper's head-angle ablation, by the protocol.

A matrix of recipe runs: for each maximum head angle and each of ``--seeds`` replicates, the
recipe with every stage's task (and every selection's and the store's) at that angle and
every stage's seed moved by ``SEED_STRIDE`` a replicate (replicate 1 is the recipe's own
seeds). Each variant is written as a recipe of its own (OUT/head-A/seed-S/recipe.toml, its
tasks beside it) and run like ``snake-train run`` (resumable: run the ablation again to
continue). Each stored controller is judged as soon as it is trained, by the protocol's
nominal and layouts conditions on the report seeds, its episodes kept beside its run
(OUT/head-A/seed-S/protocol.json.gz), so an interrupted ablation judges only the rest when run
again. The table (OUT/ablation.md) gives each run and each angle's pooled rates with their
Wilson 95% intervals, the paper's row beside it (tab:head_angle_ablation: one start,
collisions and steps); OUT/ablation.png draws the pooled rates and every run's collisions.
Both are written again after every pipeline, saying how many of them are in, so a long
ablation shows what it has found so far.
"""

from __future__ import annotations

import argparse
import gzip
import hashlib
import json
import statistics
import sys
import time
from pathlib import Path

from snakeneat import task as task_mod
from snakeneat.cli_options import fail, parents, summary
from snakeneat.genome_io import read_json, write_atomic
from snakeneat.train import protocol, recipe
from snakeneat.train.sim import plots
from snakeneat.train.sim.results import pooled, wilson
from snakeneat.train.trainer import Interrupted, SignalsAsInterrupt, format_duration, provenance

PAPER = {30: (4, 1523, 2145.6), 45: (0, 1781, 2181.1), 60: (3, 2203, 1872.7), 90: (2, 1927, 1812.2), 180: (4, 2046, 1730.7)}
SEED_STRIDE = 100  # replicate r runs every stage at seed + 100 (r - 1)
CONDITIONS = ("nominal", "layouts")
PROTOCOL_FILE = "protocol.json.gz"  # beside each run: its controller's protocol episodes, gzipped as committed


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise ValueError(f"no TOML form for {v!r}")


def task_toml(task: task_mod.TaskConfig) -> str:
    """A complete task file: every section and key."""
    lines = []
    for section, values in task.to_dict().items():
        lines += [f"[{section}]", *(f"{k} = {toml_value(v)}" for k, v in values.items()), ""]
    return "\n".join(lines)


def variant_text(base: recipe.Recipe, angle: float, replicate: int, tasks: dict[str, str]) -> str:
    """The recipe at one head angle and replicate, every option stated (the stages' resolved
    ones), each task a file of ``tasks`` (its spec -> the variant's task file)."""
    lines = [f"description = {toml_value(f'{base.description} (head angle {angle:g} deg, replicate {replicate})')}", ""]
    for st in base.stages:
        lines += ["[[stage]]", f"name = {toml_value(st.name)}", f"learner = {toml_value(st.learner)}"]
        for k, v in st.opts.items():
            if v is None:
                continue
            if k == "task":
                v = tasks[v]
            elif k == "seed":
                v = v + SEED_STRIDE * (replicate - 1)
            lines.append(f"{k} = {toml_value(v)}")
        lines.append("")
    for sel in base.selections:
        lines += ["[[selection]]", f"name = {toml_value(sel.name)}", f"from = {toml_value(sel.source)}",
                  f"champion = {toml_value(sel.champion)}", f"starts = {sel.starts}", f"layouts = {sel.layouts}",
                  f"rank = {toml_value(list(sel.rank))}"]
        if sel.generations:
            lines.append(f"generations = {toml_value(list(sel.generations))}")
        if sel.task:
            lines.append(f"task = {toml_value(tasks[sel.task])}")
        lines.append("")
    lines += ["[store]", f"from = {toml_value(base.store_from)}"]
    if base.store_task:
        lines.append(f"task = {toml_value(tasks[base.store_task])}")
    return "\n".join(lines) + "\n"


def write_variant(base: recipe.Recipe, angle: float, replicate: int, folder: Path) -> Path:
    """OUT/head-A/seed-S/recipe.toml and its task files; the recipe's path."""
    specs = {st.opts["task"] for st in base.stages} | {s.task for s in base.selections if s.task}
    specs |= {base.store_task} if base.store_task else set()
    tasks = {}
    for k, spec in enumerate(sorted(specs)):
        # named as --out is (relative to the current folder by default), never resolved: the
        # recipe's text, which a resume checks by its sha256, stays the same when the run's
        # folder moves with its checkout
        path = folder / f"task-{k}-{Path(spec).stem}.toml"
        write_atomic(path, task_toml(task_mod.load_task(spec).replace(head_angle={"max_deg": angle})))
        tasks[spec] = str(path)
    path = folder / "recipe.toml"
    write_atomic(path, variant_text(base, angle, replicate, tasks))
    return path


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="snake-train ablate", description=summary(__doc__),
                                 parents=parents(workers=True))
    ap.add_argument("recipe", type=Path, help="the pipeline to ablate (recipes/nav.toml)")
    ap.add_argument("--head-angles", default="30,45,60,90,180", help="maximum head angles in degrees (default: the paper's)")
    ap.add_argument("--seeds", type=int, default=3, help="replicates of each angle (default: 3)")
    ap.add_argument("--starts", type=int, default=200, help="nominal starts of each controller's protocol (default: 200)")
    ap.add_argument("--layouts", type=int, default=50, help="layouts of each controller's protocol (default: 50)")
    ap.add_argument("--out", type=Path, default=Path("runs/ablation"),
                    help="folder of the runs and of ablation.md, ablation.json; the same --out, from the same "
                         "folder, continues it (default: runs/ablation)")
    args = ap.parse_args(argv)
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    try:
        angles = [float(a) for a in args.head_angles.split(",")]
        if min(args.seeds, args.workers, args.starts, args.layouts) < 1:
            raise ValueError("--seeds, --workers, --starts and --layouts must be at least 1")
        if any(not 0 < a <= 180 for a in angles):
            raise ValueError("--head-angles must be in (0, 180] degrees")
        base = recipe.load(args.recipe)
        total = len(angles) * args.seeds
        runs: list[tuple[float, int, Path, dict]] = []  # angle, replicate, stored model, run record
        judgements: list[tuple[dict, list[dict]]] = []  # the commit that judged each, its episodes
        protocol_s: list[float | None] = []  # seconds each controller's protocol took, where recorded
        with SignalsAsInterrupt():
            for angle in angles:
                for rep in range(1, args.seeds + 1):
                    folder = variant_folder(args.out, angle, rep)
                    check_not_moved(folder)
                    variant = recipe.load(write_variant(base, angle, rep, folder))
                    log(f"snake-train ablate: head angle {angle:g} deg, replicate {rep} -> {folder} "
                        f"(pipeline {len(runs) + 1} of {total})")
                    runner = recipe.Runner(variant, folder / "run", args.workers, True,
                                           ["snake-train", "ablate", *argv], log)
                    model = runner.run()
                    git, episodes, seconds = judged(
                        model / "best.pkl", folder, len(runs), args,
                        lambda d, t, a=angle, r=rep: log(f"  protocol, head angle {a:g} deg, replicate {r}: {d}/{t} episodes"))
                    judgements.append((git, episodes))
                    protocol_s.append(seconds)
                    runs.append((angle, rep, model, runner.record))
                    text = report(args.out, runs, judgements, total, argv)
                    if len(runs) < total:
                        log(f"snake-train ablate: {len(runs)} of {total} pipelines judged; "
                            f"{time_left(runs, protocol_s, total - len(runs))}")
    except (ValueError, OSError, RuntimeError) as e:
        return fail("snake-train ablate", e)
    except (Interrupted, KeyboardInterrupt):
        log(f"snake-train ablate: interrupted; run it again to continue ({args.out})")
        return 130
    print(text)
    return 0


def report(out: Path, runs, judgements, total: int, argv: list[str]) -> str:
    """OUT/ablation.json, ablation.md and ablation.png of the pipelines judged so far (of
    ``total``); the table's text."""
    specs = [str(model / "best.pkl") for _, _, model, _ in runs]
    rows = protocol.summarise([episode for _, episodes in judgements for episode in episodes], specs)
    write_atomic(out / "ablation.json", json.dumps({"command": "snake-train ablate " + " ".join(argv),
                                                    "pipelines": total,
                                                    "runs": [{"head_angle_deg": a, "replicate": r, "model": str(m),
                                                              "control_steps": rec["control_steps"],
                                                              "trained_at": rec["git"], "judged_at": git}
                                                             for (a, r, m, rec), (git, _) in zip(runs, judgements)],
                                                    "rows": rows}, indent=1) + "\n")
    text = table(runs, rows, specs, argv, total)
    write_atomic(out / "ablation.md", text)
    plots.head_angles(by_angle(runs, rows, specs), PAPER, out / "ablation.png")
    return text


def variant_folder(out: Path, angle: float, replicate: int) -> Path:
    """OUT/head-A/seed-S: one variant's recipe, tasks, run and protocol episodes."""
    return out / f"head-{angle:g}" / f"seed-{replicate}"


def check_not_moved(folder: Path) -> None:
    """ValueError if ``folder`` holds a pipeline run under another path. Its recipe names its
    task files by the path it was run as (write_variant), so a copied ablation continues
    only under that path; said before write_variant would write the recipe again."""
    record = folder / "run" / "run.json"
    if not record.is_file():
        return
    made_as = Path(json.loads(record.read_text())["recipe"]["path"]).parent
    if made_as != folder:
        raise ValueError(f"{folder} was run as {made_as}, and its recipe names its task files by that path: "
                         f"copy it to {made_as.parent.parent} and give --out {made_as.parent.parent}")


def time_left(runs, protocol_s: list[float | None], left: int) -> str:
    """The time the ``left`` pipelines will take at the pace of those done: the median of
    their training's wall time (run.json, resumed stretches included) and of their
    protocol's where it was timed. The median, because one pipeline that shared the
    machine with other work (the nav ablation's first took 2 h 16 min, the rest 26-36
    min) would move a mean by many minutes a pipeline."""
    timed = [s for s in protocol_s if s is not None]
    pace = statistics.median(record["wall_s"] for *_, record in runs) + (statistics.median(timed) if timed else 0.0)
    return (f"about {format_duration(pace * left)} left at {format_duration(pace)} a pipeline "
            f"(the training{' and protocol' if timed else ''} time of those done)")


def judged(model: Path, folder: Path, index: int, args, progress) -> tuple[dict, list[dict], float | None]:
    """The commit that judged one stored controller, its protocol episodes, as controller
    ``index`` of the ablation, and the seconds they took (None where not recorded). Read
    from FOLDER/protocol.json.gz when that holds this model's (by its sha256) at these
    counts; otherwise run and kept there. An episode's seed does not depend on the
    controller's index (protocol.plan), so one controller at a time gives the same episodes
    as all at once."""
    key = {"model_sha256": hashlib.sha256(model.read_bytes()).hexdigest(), "starts": args.starts,
           "layouts": args.layouts, "conditions": list(CONDITIONS)}
    cache = folder / PROTOCOL_FILE
    doc = read_json(cache) if cache.exists() else {}
    if {k: doc.get(k) for k in key} != key:
        started = time.monotonic()
        episodes = protocol.run([str(model)], args.starts, args.layouts, "report", args.workers,
                                conditions=CONDITIONS, progress=progress)
        doc = {**key, "git": provenance()["git"], "wall_s": round(time.monotonic() - started, 1), "episodes": episodes}
        write_atomic(cache, gzip.compress((json.dumps(doc) + "\n").encode(), 9, mtime=0))
    return doc["git"], [{**episode, "controller": index} for episode in doc["episodes"]], doc.get("wall_s")


def by_angle(runs, rows, specs) -> dict[float, dict]:
    """Per angle: each condition's (successes, collision-free successes, episodes) of every
    replicate, and every replicate's mean collisions a nominal success (None: it never
    reached the goal)."""
    by = {(r["controller"], r["condition"]): r for r in rows}
    points: dict[float, dict] = {}
    for (angle, _rep, _model, _rec), spec in zip(runs, specs):
        point = points.setdefault(angle, {"collisions": [], **{c: [] for c in CONDITIONS}})
        for cond in CONDITIONS:
            r = by[(spec, cond)]
            point[cond].append((r["success"], r["collision_free"], r["episodes"]))
        point["collisions"].append(by[(spec, "nominal")]["collisions_mean_success"])
    return points


def table(runs, rows, specs, argv, total: int) -> str:
    by = {(r["controller"], r["condition"]): r for r in rows}
    lines = [f"# Head-angle ablation of `{argv[0]}`", "",
             f"Made by `snake-train ablate {' '.join(argv)}`; each controller judged by the protocol on the report "
             "seeds. Success with its Wilson 95% interval; collisions a success; collision-free runs.", ""]
    if len(runs) < total:
        lines += [f"**So far: {len(runs)} of the {total} pipelines** trained and judged; the same command "
                  "continues the rest.", ""]
    lines += ["| max head angle (deg) | replicate | control steps | nominal | layouts | paper (one start): collisions / "
              "steps / fitness |", "| --- | --- | --- | --- | --- | --- |"]
    for (angle, rep, _model, rec), spec in zip(runs, specs):
        cells = []
        for cond in CONDITIONS:
            r = by[(spec, cond)]
            lo, hi = r["wilson95"]
            coll = r["collisions_mean_success"]
            cells.append(f"{r['success']}/{r['episodes']} ({100 * lo:.1f}-{100 * hi:.1f}%); "
                         f"{'-' if coll is None else format(coll, '.2f')}, {r['collision_free']} clean")
        p = PAPER.get(int(angle)) if float(angle).is_integer() else None
        lines.append(f"| {angle:g} | {rep} | {rec['control_steps']:,} | {cells[0]} | {cells[1]} | "
                     f"{'%d / %d / %.1f' % p if p else '-'} |")
    lines += ["", "Pooled over the replicates: goal reached, and reached without a collision (the intervals are "
              "over episodes; the replicates' own rates show how much the training seed moves them):", "",
              "| max head angle (deg) | nominal | nominal, collision-free | layouts | layouts, collision-free | "
              "replicates, nominal: reached / collision-free |", "| --- | --- | --- | --- | --- | --- |"]
    for angle, point in by_angle(runs, rows, specs).items():
        cells = []
        for cond in CONDITIONS:
            ok, clean, n = pooled(point[cond])
            for k in (ok, clean):
                lo, hi = wilson(k, n)
                cells.append(f"{k}/{n} = {100 * k / n:.1f}% ({100 * lo:.1f}-{100 * hi:.1f}%)")
        spread = ", ".join(f"{100 * ok / n:.1f} / {100 * clean / n:.1f}%" for ok, clean, n in point["nominal"])
        lines.append(f"| {angle:g} | {' | '.join(cells)} | {spread} |")
    return "\n".join(lines) + "\n"
