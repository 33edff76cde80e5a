"""``snake-train curve``: learning curves of several runs in one figure, success on held-out
starts against the control steps spent.

Every point is the same measurement: a controller's nominal episodes on the selection seeds
(``seeds.SELECT_EPISODES``, the protocol's nominal condition; no training run uses them), its
share that reached the goal and its collisions a success. A PPO run records its points as it
trains (curve.csv, one a checkpoint). A NEAT or CMA-ES pipeline, one or more stage folders in
the order they ran (a recipe's OUT/stage1, OUT/stage2), is scored here: each generation's best
(generations/NNNN.json) at the control steps the pipeline had spent by the end of that
generation (statistics.csv's generation_steps, summed over the stages before). Scores are kept
in OUT's folder (curve-LABEL.csv), so a second call scores only what is new, and such a file
drawn again (``--scored``) needs no stage folders: models/nav-recipe/curve.csv is one.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from pathlib import Path

import numpy as np

from snakeneat import genome_io
from snakeneat.cli_options import fail, summary
from snakeneat.train import protocol
from snakeneat.train.sim.results import wilson
from snakeneat.train.trainer import GENERATIONS_DIR

FIELDS = ["point", "control_steps", "reached", "episodes", "collisions_mean", "collision_free", "steps_mean"]


def score(path: Path, starts: int) -> dict:
    """A controller's nominal selection starts: reached, collisions a success, clean runs, steps."""
    if not starts:
        return {"reached": 0, "episodes": 0, "collisions_mean": 0.0, "collision_free": 0, "steps_mean": 0.0}
    rs = protocol.run([str(path)], starts, 0, "select", workers=1, conditions=("nominal",))
    ok = [r for r in rs if r["reached_goal"]]
    return {"reached": len(ok), "episodes": len(rs),
            "collisions_mean": round(float(np.mean([r["collisions"] for r in ok])), 3) if ok else 0.0,
            "collision_free": sum(r["collisions"] == 0 for r in ok),
            "steps_mean": round(float(np.mean([r["steps"] for r in rs])), 1)}


def scoring_steps(curve: list[dict]) -> int:
    """The control steps spent scoring these curve points: a PPO run's selection of its best
    checkpoint, counted in its cost as a recipe counts a NEAT selection's episodes."""
    return round(sum(row["episodes"] * row["steps_mean"] for row in curve))


def pipeline_points(stages: list[Path]) -> list[tuple[Path, int]]:
    """(generation best, control steps spent by then) for every generation of the stages, in order."""
    out, spent = [], 0
    for stage in stages:
        with open(stage / "statistics.csv") as fh:
            rows = list(csv.DictReader(fh))
        if rows and "generation_steps" not in rows[0]:
            raise ValueError(f"{stage}/statistics.csv has no generation_steps (a run older than the step count)")
        for row in rows:
            spent += int(row["generation_steps"])
            best = stage / GENERATIONS_DIR / f"{int(row['generation']):04d}.json"
            if not best.is_file():
                raise ValueError(f"{best}: no such file (the stage keeps no generation bests)")
            out.append((best, spent))
    return out


def pipeline_curve(stages: list[Path], starts: int, cache: Path, log=print) -> list[dict]:
    """The scored points of a pipeline, from ``cache`` where already scored."""
    done: dict[str, dict] = {}
    if cache.is_file():
        with open(cache) as fh:
            done = {row["point"]: row for row in csv.DictReader(fh)}
    rows = []
    points = pipeline_points(stages)
    for k, (best, spent) in enumerate(points):
        key = str(best)
        if key in done and int(done[key]["episodes"]) == starts:
            rows.append({f: done[key][f] for f in FIELDS})
            continue
        log(f"  {k + 1}/{len(points)} {best}")
        rows.append({"point": key, "control_steps": spent, **score(best, starts)})
        _write(cache, rows)
    return [{k: (v if k == "point" else float(v)) for k, v in r.items()} for r in rows]


def scored_curve(path: Path) -> list[dict]:
    """A pipeline's points as ``pipeline_curve`` wrote them (curve-LABEL.csv)."""
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    if not rows or set(FIELDS) - set(rows[0]):
        raise ValueError(f"{path}: not a scored curve (a curve-LABEL.csv of snake-train curve: {', '.join(FIELDS)})")
    return [{k: (r[k] if k == "point" else float(r[k])) for k in FIELDS} for r in rows]


def ppo_curve(run: Path) -> list[dict]:
    with open(run / "curve.csv") as fh:
        return [{"point": r["checkpoint"], **{k: float(r[k]) for k in FIELDS[1:]}} for r in csv.DictReader(fh)]


def _write(path: Path, rows: list[dict]) -> None:
    text = io.StringIO()
    w = csv.DictWriter(text, fieldnames=FIELDS, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    genome_io.write_atomic(path, text.getvalue())


def figure(curves: dict[str, list[dict]], path: Path, starts: int) -> None:
    from snakeneat.train.sim.plots import plt, save
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for label, rows in curves.items():
        x = [r["control_steps"] / 1e6 for r in rows]
        n = [max(r["episodes"], 1) for r in rows]
        rate = [r["reached"] / m for r, m in zip(rows, n)]
        line, = top.plot(x, rate, marker=".", label=label)
        lo, hi = zip(*(wilson(int(r["reached"]), int(m)) for r, m in zip(rows, n)))
        top.fill_between(x, lo, hi, color=line.get_color(), alpha=0.12)
        bottom.plot(x, [r["collisions_mean"] for r in rows], marker=".", color=line.get_color())
    top.set_ylabel(f"goal reached\n({starts} nominal selection starts, 95% band)")
    top.set_ylim(-0.02, 1.02)
    top.legend(fontsize=8, loc="lower right")
    bottom.set_ylabel("collisions a success")
    bottom.set_xlabel("control steps spent training (millions)")
    save(fig, path)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="snake-train curve", description=summary(__doc__))
    ap.add_argument("--ppo", action="append", default=[], metavar="LABEL=DIR", help="a snake-train ppo run's folder")
    ap.add_argument("--pipeline", action="append", default=[], metavar="LABEL=DIR[,DIR...]",
                    help="NEAT or CMA-ES stage folders in the order they ran (a recipe's OUT/stage1,OUT/stage2)")
    ap.add_argument("--scored", action="append", default=[], metavar="LABEL=CSV",
                    help="a pipeline's curve scored before (a curve-LABEL.csv this command wrote)")
    ap.add_argument("--starts", type=int, default=20, help="nominal selection starts a pipeline point (default: 20, "
                                                           "as snake-train ppo's curve_starts)")
    ap.add_argument("--out", type=Path, required=True, help="the figure (PNG); curve-LABEL.csv go beside it")
    args = ap.parse_args(argv)
    err = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    curves: dict[str, list[dict]] = {}
    try:
        if args.starts < 1 or not (args.ppo or args.pipeline or args.scored):
            raise ValueError("give at least one --ppo, --pipeline or --scored, and --starts of 1 or more")
        for spec in args.ppo:
            label, _, folder = spec.partition("=")
            curves[label] = ppo_curve(Path(folder))
        for spec in args.scored:
            label, _, path = spec.partition("=")
            curves[label] = scored_curve(Path(path))
        for spec in args.pipeline:
            label, _, folders = spec.partition("=")
            safe = "".join(ch if ch.isalnum() else "-" for ch in label)
            curves[label] = pipeline_curve([Path(f) for f in folders.split(",")], args.starts,
                                           args.out.parent / f"curve-{safe}.csv", log=err)
    except (ValueError, OSError, KeyError) as e:
        return fail("snake-train curve", e)
    figure(curves, args.out, args.starts)
    err(f"snake-train curve: wrote {args.out}")
    return 0
