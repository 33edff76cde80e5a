"""``snake-train run RECIPE.toml``: a whole training pipeline from one file, choosing for itself.

A recipe has training stages, selections and a store (recipes/quick.toml is the shortest):

    [defaults]                 # options every stage shares (docs/training-options.md)
    task = "nav-near"

    [[stage]]                  # one learner run: its name, the learner, any training option
    name = "stage1"
    config = "train/configs/nav.ini"
    generations = 14

    [[stage]]
    name = "stage2"
    init_from = "stage1"       # a stage (its champion, best.json) or a selection (its winner)

    [[selection]]              # rank candidates on the selection seeds (train/seeds.py)
    name = "pick"
    from = "stage2"
    generations = [-1, -1]     # the distinct generation bests of this range (negative: from the end)
    champion = true            # and the stage's champion
    rank = ["reached", "collisions", "steps"]
    conditions = ["nominal", "combined"]   # optional: rank on these of the protocol's conditions

    [store]                    # the pipeline's controller: OUT/model/best.pkl and best.json
    from = "pick"

Nothing is picked by hand: a selection's winner feeds what names it. Ties in a ranking go to
the candidate listed first: the later generation, and the champion after the generations.
Steps run in dependency order (a stage after what its ``init_from`` names, a selection
after its stage), file order otherwise. OUT/run.json records the recipe's text and sha256,
every step's resolved options, outputs, control steps and wall time, and is rewritten after
each step; ``--resume`` skips the steps it records as done and continues an interrupted
stage from its checkpoint, so the result is the uninterrupted run's, bit for bit.
``--reuse RUN`` copies the steps a recipe shares with another recipe's run (the same name
and definition, and everything they start from shared too) instead of running them again:
a recipe adapted from another reruns only what changed.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import shutil
import sys
import time
import tomllib
from pathlib import Path

from snakeneat import genome_io
from snakeneat import task as task_mod
from snakeneat.cli_options import fail, parents
from snakeneat.train import curves, options, pick, protocol
from snakeneat.train.controllers import split_spec
from snakeneat.train.neat_setup import CONFIGS_DIR
from snakeneat.train.trainer import GENERATIONS_DIR, Interrupted, SignalsAsInterrupt, provenance, train_neat

TOP_KEYS = {"description", "defaults", "stage", "selection", "store"}
STAGE_KEYS = {"name", "learner"}
SELECTION_KEYS = {"name", "from", "generations", "champion", "task", "starts", "layouts", "rank", "conditions"}
STORE_KEYS = {"from", "task"}
MODEL_DIR = "model"


@dataclasses.dataclass(frozen=True)
class Stage:
    name: str
    learner: str
    opts: dict  # every option of the learner, resolved (train/options.py); init_from: a step's name or None


@dataclasses.dataclass(frozen=True)
class Selection:
    name: str
    source: str  # the stage whose outputs are the candidates
    generations: tuple[int, int] | None
    champion: bool
    task: str | None  # run every candidate with this task instead of its own
    starts: int
    layouts: int
    rank: tuple[str, ...]
    conditions: tuple[str, ...] | None = None  # of the protocol's, robust or stress; None: the robust set


@dataclasses.dataclass(frozen=True)
class Recipe:
    path: Path
    text: str
    description: str
    stages: list[Stage]
    selections: list[Selection]
    store_from: str
    store_task: str | None

    @property
    def sha256(self) -> str:
        return hashlib.sha256(self.text.encode()).hexdigest()

    def steps(self) -> list[Stage | Selection]:
        """Stages and selections in dependency order, file order otherwise."""
        pending: list[Stage | Selection] = [*self.stages, *self.selections]
        done: set[str] = set()
        out = []
        while pending:
            step = next((s for s in pending if _needs(s) <= done), None)
            if step is None:
                raise ValueError(f"{self.path}: steps {', '.join(s.name for s in pending)} wait on each other "
                                 "(init_from and from make a cycle)")
            pending.remove(step)
            done.add(step.name)
            out.append(step)
        return out


def _needs(step: Stage | Selection) -> set[str]:
    if isinstance(step, Selection):
        return {step.source}
    return {step.opts["init_from"]} if step.opts.get("init_from") else set()


def load(path: str | Path) -> Recipe:
    """Read and check a recipe; ValueError naming the file and the key on anything wrong."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ValueError(f"{path}: {e.strerror}") from None
    return parse(text, path)


def parse(text: str, path: Path) -> Recipe:
    """A recipe from its text (``path``: where it was read, for messages and NEAT configs
    named relative to it)."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: not TOML: {e}") from None
    _known(doc, TOP_KEYS, f"{path}")
    defaults = doc.get("defaults", {})
    if not isinstance(defaults, dict):
        raise ValueError(f"{path}: defaults must be a table")
    stages: list[Stage] = []
    names: set[str] = set()
    for k, raw in enumerate(_tables(doc, "stage", path)):
        where = f"{path}: stage {raw.get('name', k + 1)!r}"
        name = _name(raw, where, names)
        learner = raw.get("learner", options.NEAT)
        shared = {k: v for k, v in defaults.items() if k not in options.BY_NAME or learner in options.BY_NAME[k].learners}
        opts = options.resolve({**shared, **{k: v for k, v in raw.items() if k not in STAGE_KEYS}}, learner, where)
        if "config" in opts:  # PPO's policy has no NEAT config
            opts["config"] = _find_config(opts["config"], where, path)
        _check_task(opts["task"], where)
        stages.append(Stage(name, learner, opts))
        names.add(name)
    if not stages:
        raise ValueError(f"{path}: no [[stage]]")
    stage_by = {s.name: s for s in stages}
    selections = []
    for k, raw in enumerate(_tables(doc, "selection", path)):
        where = f"{path}: selection {raw.get('name', k + 1)!r}"
        _known(raw, SELECTION_KEYS, where)
        name = _name(raw, where, names)
        source = raw.get("from")
        if source not in stage_by:
            raise ValueError(f"{where}: from {source!r} names no stage")
        gens = raw.get("generations")
        if gens is not None and not (isinstance(gens, list) and len(gens) == 2 and all(isinstance(g, int) for g in gens)):
            raise ValueError(f"{where}: generations must be [first, last] (negative counts from the end)")
        champion = raw.get("champion", False)
        n = generations_of(stage_by[source])
        if not isinstance(champion, bool):
            raise ValueError(f"{where}: champion must be true or false")
        if not champion and (gens is None or not _range(gens, n)):
            raise ValueError(f"{where}: no candidates (generations {gens} of a {n}-generation stage, champion false)")
        rank = tuple(raw.get("rank", pick.DEFAULT_RANK))
        bad = [r for r in rank if r not in pick.RANK_KEYS]
        if bad or not rank:
            raise ValueError(f"{where}: rank {list(rank)} must name some of {', '.join(pick.RANK_KEYS)}")
        starts, layouts = raw.get("starts", 20), raw.get("layouts", 10)
        if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in (starts, layouts)):
            raise ValueError(f"{where}: starts and layouts must be integers of 1 or more")
        task = raw.get("task")
        if task is not None:
            _check_task(task, where)
        conditions = raw.get("conditions")
        if conditions is not None:
            known = [c.name for c in protocol.ALL_CONDITIONS]
            if not (isinstance(conditions, list) and conditions and all(c in known for c in conditions)):
                raise ValueError(f"{where}: conditions {conditions} must name some of the protocol's: {', '.join(known)}")
            conditions = tuple(conditions)
        selections.append(Selection(name, source, tuple(gens) if gens else None, champion, task, starts, layouts, rank,
                                    conditions))
        names.add(name)
    for stage in stages:
        if stage.opts.get("init_from") is not None and stage.opts["init_from"] not in names - {stage.name}:
            raise ValueError(f"{path}: stage {stage.name!r}: init_from {stage.opts['init_from']!r} names no stage "
                             "or selection")
    store = doc.get("store")
    if not isinstance(store, dict) or "from" not in store:
        raise ValueError(f"{path}: [store] with from = a stage or selection is missing")
    _known(store, STORE_KEYS, f"{path}: store")
    if store["from"] not in names:
        raise ValueError(f"{path}: store: from {store['from']!r} names no stage or selection")
    if store.get("task") is not None:
        _check_task(store["task"], f"{path}: store")
    out = Recipe(path, text, doc.get("description", ""), stages, selections, store["from"], store.get("task"))
    out.steps()
    return out


def _tables(doc: dict, key: str, path: Path) -> list[dict]:
    items = doc.get(key, [])
    if not isinstance(items, list) or not all(isinstance(t, dict) for t in items):
        raise ValueError(f"{path}: {key} must be [[{key}]] tables")
    return items


def _known(table: dict, allowed: set[str], where: str) -> None:
    for key in table:
        if key not in allowed:
            raise ValueError(f"{where}: unknown key {key!r}")


def _name(raw: dict, where: str, names: set[str]) -> str:
    name = raw.get("name")
    if not isinstance(name, str) or not name or "/" in name or name == MODEL_DIR:
        raise ValueError(f"{where}: name must be a folder name (not {MODEL_DIR!r})")
    if name in names:
        raise ValueError(f"{where}: a step named {name!r} exists already")
    return name


def _check_task(task: str, where: str) -> None:
    try:
        task_mod.load_task(task)
    except (ValueError, OSError) as e:
        raise ValueError(f"{where}: task {task!r}: {e}") from None


def _find_config(name: str, where: str, path: Path) -> str:
    """A NEAT config as named: relative to the current folder, else to the recipe's, else one
    of the project's own (train/configs/NAME)."""
    for place in (Path(name), path.parent / name, CONFIGS_DIR / Path(name).name):
        if place.is_file():
            return str(place)
    raise ValueError(f"{where}: config {name!r}: no such file")


def _range(gens: list[int] | tuple[int, int], n: int) -> range:
    lo, hi = (g + n if g < 0 else g for g in gens)
    return range(max(lo, 0), min(hi, n - 1) + 1)


def generations_of(stage: Stage) -> int:
    """The generations (PPO: checkpoints) a stage's generations/ folder will hold."""
    if stage.learner == options.PPO:
        from snakeneat.train.ppo_learner import checkpoints
        return checkpoints(stage.opts)
    return stage.opts["generations"]


def candidates(sel: Selection, stage_out: Path, generations_run: int) -> list[str]:
    """The selection's candidate files: the distinct genomes among the generation bests of its
    range (a genome that stayed best over several generations counts once, as the latest),
    latest first, then the champion unless it is one of them; each with ``@task`` if set."""
    files: list[Path] = []
    seen: set[str] = set()
    if sel.generations:
        for g in reversed(_range(sel.generations, generations_run)):
            f = stage_out / GENERATIONS_DIR / f"{g:04d}.json"
            genome = _genome_text(f)
            if genome not in seen:
                seen.add(genome)
                files.append(f)
    if sel.champion and _genome_text(stage_out / "best.json") not in seen:
        files.append(stage_out / "best.json")
    return [f"{f}@{sel.task}" if sel.task else str(f) for f in files]


def _genome_text(path: Path) -> str:
    """A genome's genes, without its fitness (a surviving genome's accumulated fitness changes
    from generation to generation; the controller does not)."""
    genome = json.loads(path.read_text())["genome"]
    return json.dumps({k: v for k, v in genome.items() if k != "fitness"}, sort_keys=True)


class Runner:
    """Runs a recipe's steps into ``out``, recording each in OUT/run.json. ``reuse``: the
    folder of another recipe's run whose shared steps are copied instead of run again."""

    def __init__(self, recipe: Recipe, out: Path, workers: int, resume: bool, command: list[str], log,
                 reuse: Path | None = None):
        self.recipe, self.out, self.workers, self.log = recipe, out, workers, log
        self.shared = _shared_steps(recipe, reuse) if reuse else {}
        self.record_path = out / "run.json"
        if self.record_path.is_file():
            record = json.loads(self.record_path.read_text())
            if not resume:
                raise ValueError(f"{out} holds a run already: --resume to continue it, or another --out")
            if record["recipe"]["sha256"] != recipe.sha256:
                raise ValueError(f"{out} holds a run of another recipe (sha256 {record['recipe']['sha256'][:12]}): "
                                 "another --out")
            self.record = record
        else:
            self.record = {"command": command, "recipe": {"path": str(recipe.path), "sha256": recipe.sha256,
                                                          "text": recipe.text}, "steps": {}, **provenance()}

    def run(self) -> Path:
        """Every step not done yet, then the store; Interrupted on Ctrl-C or SIGTERM."""
        try:
            with SignalsAsInterrupt():
                return self._run()
        except KeyboardInterrupt:
            raise Interrupted from None

    def _run(self) -> Path:
        for step in self.recipe.steps():
            done = self.record["steps"].get(step.name, {}).get("status") == "done"
            if done:
                self.log(f"snake-train run: {step.name}: done already")
                continue
            if step.name in self.shared:
                info = self._copy(step.name, *self.shared[step.name])
            else:
                self.log(f"snake-train run: {step.name} ({type(step).__name__.lower()})")
                info = self._stage(step) if isinstance(step, Stage) else self._select(step)
            self.record["steps"][step.name] = {**info, "status": "done"}
            self._save()
        model = self.out / MODEL_DIR
        source, task = self._winner(self.recipe.store_from)
        task = self.recipe.store_task or task
        genome_io.store(source, model, task)
        steps = self.record["steps"].values()
        self.record["store"] = {"from": self.recipe.store_from, "controller": str(source), "task": task, "out": str(model)}
        self.record["control_steps"] = sum(s["control_steps"] for s in steps)
        self.record["wall_s"] = round(sum(s["wall_s"] for s in steps), 1)
        self._save()
        return model

    def _copy(self, name: str, prefix: str, entry: dict, source: dict) -> dict:
        """Step ``name`` of the run at ``prefix``: its folder copied here (to a temporary name,
        then renamed) and its record with this run's paths. A stage's entry is made again from
        its run.json, so its cost is counted as this code counts a stage's (a record written
        before a PPO stage counted its checkpoints' scoring does not carry the old count on)."""
        dest, tmp = self.out / name, self.out / f".{name}.copying"
        shutil.rmtree(tmp, ignore_errors=True)
        shutil.copytree(Path(prefix) / name, tmp)
        shutil.rmtree(dest, ignore_errors=True)  # an interrupted attempt at the step
        tmp.rename(dest)
        self.log(f"snake-train run: {name}: the same step as in {prefix}; copied from there")
        if entry.get("kind") == "stage":
            entry = stage_info(entry.get("learner", options.NEAT), Path(prefix) / name)
        info = json.loads(json.dumps(entry).replace(json.dumps(prefix + "/")[1:-1], json.dumps(f"{self.out}/")[1:-1]))
        return {**info, "reused_from": source}

    def _save(self) -> None:
        genome_io.write_atomic(self.record_path, json.dumps(self.record, indent=1) + "\n")

    def _winner(self, name: str) -> tuple[Path, str | None]:
        """A stage's champion file, or a selection's winner file and the task it was ranked with."""
        step = self.record["steps"][name]
        if "winner" not in step:
            return Path(step["out"]) / "best.json", None
        path, task = split_spec(step["winner"])
        return Path(path), task

    def _stage(self, stage: Stage) -> dict:
        from snakeneat.train.cma_learner import train_cma
        from snakeneat.train.ppo_learner import train_ppo
        out = self.out / stage.name
        init_from = self._winner(stage.opts["init_from"])[0] if stage.opts.get("init_from") else None
        opts = {**stage.opts, **({"init_from": str(init_from) if init_from else None} if "init_from" in stage.opts else {})}
        command = ["snake-train", "run", str(self.recipe.path), "--out", str(self.out)]
        self.record["steps"][stage.name] = {"status": "running", "out": str(out)}
        self._save()
        run_info = {"recipe": {"path": str(self.recipe.path), "sha256": self.recipe.sha256, "stage": stage.name}}
        if stage.learner == options.PPO:  # its parallelism is its n_envs option
            train_ppo(opts, out=out, resume=True, command=command, run_info=run_info)
        else:
            learn = train_neat if stage.learner == options.NEAT else train_cma
            learn(opts, out=out, workers=self.workers, resume=True, command=command, run_info=run_info)
        return stage_info(stage.learner, out)

    def _select(self, sel: Selection) -> dict:
        stage = self.record["steps"][sel.source]
        cands = candidates(sel, Path(stage["out"]), stage["generations_run"])
        t0 = time.perf_counter()
        ranking, results = pick.rank(cands, sel.starts, sel.layouts, self.workers, order=sel.rank,
                                     progress=lambda d, t: self.log(f"  {sel.name}: {d}/{t} episodes"),
                                     conditions=sel.conditions)
        wall = time.perf_counter() - t0
        out = self.out / sel.name
        genome_io.write_atomic(out / "pick.json", json.dumps({"ranking": ranking, "episodes": results}, indent=1) + "\n")
        for r in ranking:
            self.log(f"  {r['candidate']}: {r['reached']}/{r['episodes']} reached, {r['collision_free']} clean, "
                     f"{r['collisions_mean']:.2f} collisions, {r['steps_mean']:.0f} steps")
        return {"kind": "selection", "out": str(out), "candidates": cands, "rank": list(sel.rank), "starts": sel.starts,
                "layouts": sel.layouts, **({"conditions": list(sel.conditions)} if sel.conditions else {}),
                "winner": ranking[0]["candidate"],
                "control_steps": sum(r["control_steps"] for r in ranking), "wall_s": round(wall, 1)}


def stage_info(learner: str, out: Path) -> dict:
    """A finished stage's entry in the recipe's record, from its run.json in ``out``. A PPO
    stage's cost includes the episodes that scored its checkpoints: its selection of one."""
    run = json.loads((out / "run.json").read_text())
    info = {"kind": "stage", "learner": learner, "out": str(out), "options": run["options"],
            "generations_run": run["generations_run"], "control_steps": run["control_steps"], "wall_s": run["wall_s"]}
    if learner == options.PPO:
        scoring = curves.scoring_steps(run["curve"])
        info.update(training_control_steps=run["control_steps"], scoring_control_steps=scoring,
                    control_steps=run["control_steps"] + scoring)
    return info


def _shared_steps(recipe: Recipe, run: Path) -> dict[str, tuple[str, dict, dict]]:
    """The steps of ``recipe`` that the recipe run in folder ``run`` has done already, by name:
    the same definition (resolved options, candidates, ranking) and everything they start from
    shared as well, so their outputs are the ones this recipe would compute. Each as (the
    folder its step folders are in, its record, where it came from)."""
    try:
        record = json.loads((run / "run.json").read_text())
        other = parse(record["recipe"]["text"], Path(record["recipe"]["path"]))
    except (OSError, ValueError, KeyError) as e:
        raise ValueError(f"--reuse {run}: not a recipe run ({e})") from None
    theirs = {s.name: s for s in other.steps()}
    shared: dict[str, tuple[str, dict, dict]] = {}
    for step in recipe.steps():
        entry = record["steps"].get(step.name, {})
        if theirs.get(step.name) != step or entry.get("status") != "done" or not _needs(step) <= set(shared):
            continue
        prefix = entry["out"][: -len(step.name) - 1]
        shared[step.name] = (prefix, entry, {"run": str(run), "recipe_sha256": record["recipe"]["sha256"],
                                             "git": record.get("git")})
    return shared


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="snake-train run", description=(__doc__ or "").replace("``", "`"),
                                 formatter_class=argparse.RawDescriptionHelpFormatter, parents=parents(workers=True),
                                 epilog="Every training option, as a recipe key and a flag: docs/training-options.md")
    ap.add_argument("recipe", type=Path, help="the recipe file (recipes/quick.toml, recipes/nav.toml, "
                                               "recipes/nav-robust.toml, recipes/paper.toml, recipes/cma-linear.toml, "
                                               "recipes/ppo-nav.toml)")
    ap.add_argument("--out", type=Path, default=None, help="output folder (default: runs/RECIPE-NAME)")
    ap.add_argument("--resume", action="store_true", help="continue the run in --out where it stopped")
    ap.add_argument("--reuse", type=Path, default=None, metavar="RUN",
                    help="copy, instead of running again, the steps this recipe shares with the recipe run in RUN: "
                         "the same name and definition, and everything they start from shared too (run.json "
                         "records where each came from, with its cost)")
    args = ap.parse_args(argv)
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    out = args.out or Path("runs") / args.recipe.stem
    try:
        if args.workers < 1:
            raise ValueError("--workers must be at least 1")
        recipe = load(args.recipe)
        runner = Runner(recipe, out, args.workers, args.resume, ["snake-train", "run", *argv], log, args.reuse)
        model = runner.run()
    except (ValueError, OSError, RuntimeError) as e:
        return fail("snake-train run", e)
    except Interrupted:
        log(f"snake-train run: interrupted; continue with: snake-train run {args.recipe} --out {out} --resume")
        return 130
    rec = runner.record
    log(f"snake-train run: done: {model}/best.pkl, {rec['control_steps']:,} control steps, {rec['wall_s']:.0f} s\n"
        f"  judge it:  snake-eval protocol {model}/best.pkl\n"
        f"  export it: snake-export {model}/best.pkl --fold-when-affine -o controller.c")
    return 0
