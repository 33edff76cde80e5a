"""``snake-eval compare LEARNERS.toml``: one side-by-side table of learners, from their evidence.

Every figure of the table is read from a file a command made, none is typed in: success in
the protocol's nominal, layouts and loss-5% conditions with Wilson intervals, collisions a
success, collision-free runs and steps (nominal) from a ``snake-eval protocol`` run's
protocol.json; the control steps and wall time to train from the run's run.json (or stated
in the file, with where they come from, for a run that predates run.json's totals); the
parameters from the genome itself (the export's count); flash and instructions a control
step on the Cortex-M4F from ``snake-bench mcu --json``. A learners file:

    [[learner]]
    name = "models/nav (NEAT, nav inputs)"
    controller = "models/nav/best.pkl"            # a genome file, or a baseline name (gap)
    protocol = "models/nav/protocol/protocol.json"  # or .json.gz
    in_protocol = "models/nav/best.pkl"           # its name there (default: controller)
    run = "models/nav-recipe/run.json"            # control_steps and wall_s (PPO: with the
                                                  # steps that scored its checkpoints); or state them:
    control_steps = 6500000
    wall_s = 2830
    training = "models/nav/PROVENANCE.md"         # where stated figures come from
    mcu = "models/nav/mcu.json"

Paths are relative to the current folder, else to the learners file. The paper's own
figures (tab:quantitative: one start, averaged over 5 runs) follow as rows of their own,
labelled as the paper's.
"""

from __future__ import annotations

import argparse
import json
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

from snakeneat import genome_io
from snakeneat.cli_options import error_text, fail, summary
from snakeneat.export.plan import ExportError, build_plan
from snakeneat.train import curves
from snakeneat.train.sim.results import PAPER_ROWS

CONDITIONS = ("nominal", "layouts", "loss-5%")  # the table's success columns, in order
KEYS = {"name", "controller", "protocol", "in_protocol", "run", "control_steps", "wall_s", "training", "mcu", "parameters"}
PAPER_STEP_S = 0.010  # the paper's routing time is steps x 10 ms (docs/paper.md)

# the paper's Table III rows that state a size (train/sim/results.py holds the table)
PAPER = tuple((f"{name.split(' (')[0]} (the paper's Table III)", *figures)
              for name, *figures in PAPER_ROWS if figures[2] is not None)


@dataclass(frozen=True)
class Learner:
    name: str
    controller: str
    protocol: str  # the protocol.json its rows come from
    protocol_rows: dict[str, dict]  # condition -> the protocol's row
    control_steps: int | None
    wall_s: float | None
    training: str  # the file the training figures come from
    parameters: int | None
    flash_bytes: int | None
    step_instructions: int | None


def _path(name: str, base: Path) -> Path:
    p = Path(name)
    return p if p.exists() or p.is_absolute() else base / p


def _rows(entry: dict, where: str, base: Path) -> dict[str, dict]:
    path = _path(entry["protocol"], base)
    doc = genome_io.read_json(path)
    wanted = entry.get("in_protocol", entry["controller"])
    rows = {r["condition"]: r for r in doc.get("rows", []) if r["controller"] == wanted}
    missing = [c for c in CONDITIONS if c not in rows]
    if missing:
        have = sorted({r["controller"] for r in doc.get("rows", [])})
        raise ValueError(f"{where}: {path} has no {', '.join(missing)} row of {wanted!r} (it has: {', '.join(have)}); "
                         "run snake-eval protocol with those conditions, or name the controller with in_protocol")
    return rows


def _training(entry: dict, where: str, base: Path) -> tuple[int | None, float | None, str]:
    stated_steps, stated_wall = entry.get("control_steps"), entry.get("wall_s")
    if (stated_steps is not None or stated_wall is not None) and "training" not in entry:
        raise ValueError(f"{where}: stated control_steps or wall_s need a training key naming where they come from")
    if "run" not in entry:
        return stated_steps, stated_wall, entry.get("training", "")
    path = _path(entry["run"], base)
    rec = genome_io.read_json(path)
    if "control_steps" not in rec or "wall_s" not in rec:
        raise ValueError(f"{where}: {path} records no control_steps and wall_s; state them with a training source")
    steps, source = int(rec["control_steps"]), str(entry["run"])
    if rec.get("learner") == "ppo":
        scoring = curves.scoring_steps(rec["curve"])
        steps += scoring
        source += f" ({rec['control_steps']:,} control steps of training and {scoring:,} scoring its checkpoints)"
    if stated_wall is not None:  # a run's wall time that holds pauses: stated, with why
        return steps, float(stated_wall), f"{source}; wall time: {entry['training']}"
    return steps, float(rec["wall_s"]), source


def _parameters(entry: dict, where: str, base: Path) -> int | None:
    if "parameters" in entry:
        return int(entry["parameters"])
    path = _path(entry["controller"], base)
    if not path.exists():
        return None  # a baseline (gap): no trained parameters
    try:
        genome, cfg, *_ = genome_io.load_controller(path)
        return build_plan(genome, cfg).parameters
    except (ValueError, OSError, ExportError) as e:
        raise ValueError(f"{where}: {path}: {e}") from None


def _mcu(entry: dict, base: Path) -> tuple[int | None, int | None]:
    if "mcu" not in entry:
        return None, None
    path = _path(entry["mcu"], base)
    table = genome_io.read_json(path).get("table")
    if not table:
        raise ValueError(f"{path}: no table-form measurement (make it with snake-bench mcu --model MODEL --json)")
    return int(table["flash_bytes"]), int(table["instructions"]["controller_step"])


def load(path: Path) -> list[Learner]:
    """The learners of a learners file, each with its figures read, or ValueError naming the file and entry."""
    try:
        doc = tomllib.loads(path.read_text())
    except OSError as e:
        raise ValueError(error_text(e)) from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: {e}") from None
    entries = doc.get("learner")
    if not isinstance(entries, list) or not entries:
        raise ValueError(f"{path}: no [[learner]] entries")
    learners = []
    for k, entry in enumerate(entries):
        where = f"{path}, learner {k + 1}"
        unknown = sorted(set(entry) - KEYS)
        if unknown:
            raise ValueError(f"{where}: unknown key {unknown[0]!r} (keys: {', '.join(sorted(KEYS))})")
        for key in ("name", "controller", "protocol"):
            if key not in entry:
                raise ValueError(f"{where}: {key} is missing")
        steps, wall, training = _training(entry, where, path.parent)
        flash, instructions = _mcu(entry, path.parent)
        learners.append(Learner(entry["name"], entry["controller"], entry["protocol"], _rows(entry, where, path.parent), steps, wall,
                                training, _parameters(entry, where, path.parent), flash, instructions))
    return learners


def _rate(r: dict) -> str:
    lo, hi = r["wilson95"]
    return f"{100 * r['success_rate']:.1f}% ({100 * lo:.1f}-{100 * hi:.1f})"


def _n(v, fmt: str = ",") -> str:
    return "-" if v is None else format(v, fmt)


def table(learners: list[Learner], command: str) -> str:
    lines = ["# Every learner side by side", "",
             f"Made by `{command}`. Success: goal reached, with its Wilson 95% interval, by the protocol on the report "
             "seeds (200 nominal starts, 50 unseen layouts, 200 starts with 5% of LiDAR frames lost); collisions a "
             "success, collision-free runs and steps (83.3 ms each) of the nominal condition; parameters as the "
             "export counts them; flash (the controller's own code and tables) and instructions a control step on "
             "the Cortex-M4F under QEMU (`snake-bench mcu`).", "",
             "| learner | nominal | layouts | 5% frames lost | collisions a success | collision-free | steps | "
             "control steps to train | wall time, 2 cores | parameters | C flash (M4F) | M4F instructions a step |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for ln in learners:
        nom = ln.protocol_rows["nominal"]
        steps = "-" if ln.control_steps is None else f"{ln.control_steps / 1e6:.2f} M"
        wall = "-" if ln.wall_s is None else f"{ln.wall_s / 60:.0f} min"
        flash = "-" if ln.flash_bytes is None else f"{ln.flash_bytes:,} B"
        lines.append(f"| {ln.name} | {' | '.join(_rate(ln.protocol_rows[c]) for c in CONDITIONS)} | "
                     f"{_n(nom['collisions_mean_success'], '.2f')} | {nom['collision_free']} of {nom['episodes']} | "
                     f"{_n(nom['steps_mean_success'], ',.0f')} | {steps} | {wall} | {_n(ln.parameters)} | {flash} | "
                     f"{_n(ln.step_instructions)} |")
    for name, routing_s, collisions, size_kb, params in PAPER:
        lines.append(f"| {name} | - | - | - | {collisions} (one start, 5 runs) | - | {routing_s / PAPER_STEP_S:,.0f} "
                     f"({routing_s:.2f} s at 10 ms) | - | - | {params:,} | {size_kb} KB (its size) | - |")
    sources = [f"- {ln.name}: `{ln.controller}` in {ln.protocol}" + (f"; training: {ln.training}" if ln.training else "")
               for ln in learners]
    lines += ["", "The paper's rows are its own figures (one start, averaged over 5 runs; routing time is steps x 10 "
              "ms), not measured here. Where each learner's figures come from:", "", *sources]
    return "\n".join(lines) + "\n"


def as_json(learners: list[Learner], command: str) -> dict:
    return {"command": command, "learners": [
        {"name": ln.name, "controller": ln.controller, "control_steps": ln.control_steps, "wall_s": ln.wall_s,
         "training": ln.training, "parameters": ln.parameters, "flash_bytes": ln.flash_bytes,
         "step_instructions": ln.step_instructions, "rows": {c: ln.protocol_rows[c] for c in CONDITIONS}}
        for ln in learners]}


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="snake-eval compare", description=summary(__doc__),
                                 epilog="models/learners.toml: the project's learners")
    ap.add_argument("learners", type=Path, help="a learners file (models/learners.toml)")
    ap.add_argument("--out", type=Path, default=Path("out/learners.md"),
                    help="the table (markdown), and beside it the same as JSON (default: out/learners.md)")
    args = ap.parse_args(argv)
    command = f"snake-eval compare {args.learners}"  # what makes the table; --out only says where it goes
    try:
        learners = load(args.learners)
    except ValueError as e:
        return fail("snake-eval compare", e)
    text = table(learners, command)
    genome_io.write_atomic(args.out, text)
    genome_io.write_atomic(args.out.with_suffix(".json"), json.dumps(as_json(learners, command), indent=1) + "\n")
    print(f"snake-eval compare: {len(learners)} learners; wrote {args.out} and {args.out.with_suffix('.json')}", file=sys.stderr)
    return 0
