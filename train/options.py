"""The one table of training options: recipe keys and command-line flags both come from it.

Each option has one name (``range_noise_mm`` in a recipe, ``--range-noise-mm`` on the
command line), one default and one meaning, for every learner that takes it (``neat``:
snake-train and a recipe's NEAT stages; ``cma``: snake-train cma and its stages). A stage of
a recipe (train/recipe.py) is a dict of these keys; ``resolve`` checks it and fills in the
defaults, ``rule`` turns it into the TrainRule the evaluation runs, and run.json records the
resolved values. ``add_flags`` gives argparse the same options for a learner's command line.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

from snakeneat.cli_options import JITTER_TEXT, parse_jitter
from snakeneat.task import START_JITTER
from snakeneat.train.evaluate import SCORES, TrainRule
from snakeneat.train.neat_setup import PAPER_CONFIG
from snakeneat.train.sim.perturb import NAMED

NEAT, CMA, PPO = "neat", "cma", "ppo"
LEARNERS = (NEAT, CMA, PPO)
ALL = frozenset(LEARNERS)
EVOLUTION = frozenset({NEAT, CMA})  # options of a population of genomes, not of PPO's one policy


@dataclasses.dataclass(frozen=True)
class Option:
    name: str
    default: Any
    help: str
    learners: frozenset = ALL
    kind: type | str = str  # int, float, str, bool (a switch), "jitter", "path"
    choices: tuple | None = None
    minimum: float | None = None
    strict: bool = False  # the minimum itself is not allowed
    shown: str | None = None  # the default as --help and the docs show it, where its value is not that

    @property
    def shown_default(self) -> str:
        if self.shown is not None:
            return self.shown
        return "(none)" if self.default is None else str(self.default).lower() if isinstance(self.default, bool) \
            else str(self.default)

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")


OPTIONS: tuple[Option, ...] = (
    Option("task", "paper", "task preset or task TOML (snakeneat/presets/)"),
    Option("config", str(PAPER_CONFIG), "NEAT config: the genome's shape and, for NEAT, its evolution", kind="path",
           shown="train/configs/paper.ini", learners=EVOLUTION),
    Option("arena", "paper", "training arena(s): paper, random:SEED, a layout file, or a comma list"),
    Option("seed", 1, "random seed of the run", kind=int),
    Option("generations", 100, "generations to run at most", kind=int, minimum=1, learners=EVOLUTION),
    Option("pop_size", None, "genomes (NEAT) or candidates (CMA-ES) per generation; default: the NEAT config's "
           "pop_size, CMA-ES's own 4 + 3 ln(n)", kind=int, minimum=2,
           learners=EVOLUTION),
    Option("starts", 1, "episodes per layout and genome (PPO: and generation of its episode stream, train/policy_env.py): "
           "the first start, then jittered ones", kind=int, minimum=1),
    Option("resample_starts", "none", "draw the jittered starts anew each generation ('jittered'), the first one "
           "too ('all'), or fix them for the run ('none')", choices=("none", "jittered", "all"),
           learners=EVOLUTION),
    Option("every_start", False, "run every start for every genome, not only for those that reach the goal from "
           "the first", kind=bool, learners=EVOLUTION),
    Option("score", "fitness", "per-episode score: the paper's 'fitness'; 'goal': 2 for the goal + the fraction of "
           "the distance covered - collision_penalty a collision - 0.1 per 1,000 steps of a success; 'clean': as "
           "goal, but the goal is worth 1 + 1 / (1 + collisions) and no collision penalty", choices=SCORES),
    Option("collision_penalty", 0.1, "score 'goal': subtracted per collision", kind=float, minimum=0),
    Option("train_layouts", 0, "random layouts drawn anew each generation beside the arenas (random:100000 and "
           "up, apart from the report's)", kind=int, minimum=0),
    Option("jitter", START_JITTER, "bounds of the jittered starts, metres and degrees (a recipe: [0.02, 2]; "
           "a flag: 0.02,2)", kind="jitter", shown=JITTER_TEXT),
    Option("range_noise_mm", 0.0, "Gaussian LiDAR range noise (standard deviation, mm) in every training episode",
           kind=float, minimum=0),
    Option("episode_offset", 0, "draw generation g's starts, layouts and noise as generation g+N's, so a fine-tune "
           "meets episodes the run it starts from never saw", kind=int, minimum=0),
    Option("randomise", "none", "domain randomisation: every training episode meets a perturbation drawn from its "
           "seed, 'combined' (grip x0.5-1.5, mass x0.7-1.3, servo x1-3, latency 0-2 steps, bearing bias 0-10 deg, "
           "0-10% dead rays) or one kind of train/sim/perturb.py's NAMED", choices=("none", *NAMED)),
    Option("init_from", None, "start from this controller: NEAT seeds generation 0 with it and mutated copies; "
           "CMA-ES starts its mean at its folded weights (an affine genome). In a recipe: a stage or selection "
           "name", kind="path", learners=EVOLUTION),
    Option("accumulate", False, "with resample_starts: a surviving genome's fitness is its mean over every "
           "generation it was evaluated in, and the champion (best.pkl) the fittest by that mean among genomes "
           "evaluated 3 or more times", learners=frozenset({NEAT}), kind=bool),
    Option("keep_going", False, "run every generation even after the config's fitness_threshold is reached",
           learners=frozenset({NEAT}), kind=bool),
    Option("checkpoint_every", 1, "generations between checkpoints (CMA-ES: every generation)",
           learners=frozenset({NEAT}), kind=int, minimum=1),
    Option("sigma", 0.5, "CMA-ES's initial step size", learners=frozenset({CMA}), kind=float, minimum=0, strict=True),
    Option("omega_bias", 1.0, "CMA-ES without init_from: the initial bias of the omega output",
           learners=frozenset({CMA}), kind=float),
    # PPO (stable-baselines3, train/ppo_learner.py): the budget, checkpoints and SB3's hyperparameters
    Option("control_steps", 1_000_000, "PPO's training budget in control steps (every environment's steps)",
           learners=frozenset({PPO}), kind=int, minimum=1),
    Option("checkpoint_steps", 250_000, "PPO: control steps between checkpoints, rounded down to whole rollouts; "
           "at each one every environment starts a new episode, the policy is exported (generations/NNNN.json) "
           "and scored on curve_starts selection starts", learners=frozenset({PPO}), kind=int, minimum=1),
    Option("curve_starts", 20, "PPO: nominal selection starts (seeds.SELECT_EPISODES) that score each checkpoint "
           "for the learning curve and the choice of best.pkl (0: none, best.pkl is the last)",
           learners=frozenset({PPO}), kind=int, minimum=0),
    Option("n_envs", 4, "PPO: environments in each rollout, stepped in one process (run seeds side by side for "
           "more cores)",
           learners=frozenset({PPO}), kind=int, minimum=1),
    Option("n_steps", 512, "PPO: steps per environment in each rollout", learners=frozenset({PPO}), kind=int, minimum=2),
    Option("batch_size", 256, "PPO: minibatch size", learners=frozenset({PPO}), kind=int, minimum=2),
    Option("n_epochs", 10, "PPO: passes over each rollout", learners=frozenset({PPO}), kind=int, minimum=1),
    Option("learning_rate", 3e-4, "PPO: Adam's step size (constant)", learners=frozenset({PPO}), kind=float,
           minimum=0, strict=True),
    Option("gamma", 0.99, "PPO: discount factor", learners=frozenset({PPO}), kind=float, minimum=0),
    Option("gae_lambda", 0.95, "PPO: GAE's lambda", learners=frozenset({PPO}), kind=float, minimum=0),
    Option("ent_coef", 0.0, "PPO: entropy bonus weight", learners=frozenset({PPO}), kind=float, minimum=0),
    Option("log_std_init", 0.0, "PPO: initial log standard deviation of the Gaussian policy",
           learners=frozenset({PPO}), kind=float),
    Option("net_arch", "64,64", "PPO: hidden layer widths of the policy and of the value network (tanh)",
           learners=frozenset({PPO})),
)
BY_NAME = {o.name: o for o in OPTIONS}


def for_learner(learner: str) -> list[Option]:
    return [o for o in OPTIONS if learner in o.learners]


def add_flags(ap: argparse.ArgumentParser, learner: str) -> None:
    """The table's options of ``learner`` as flags; parse with ``from_args``."""
    for o in for_learner(learner):
        text = (f"{o.help} (default: {o.shown_default})" if o.kind is not bool else o.help).replace("%", "%%")
        if o.kind is bool:
            ap.add_argument(o.flag, action="store_true", help=text)
        else:
            ap.add_argument(o.flag, default=None, choices=o.choices, help=text,
                            type=o.kind if o.kind in (int, float) else str, metavar=None if o.choices else o.name.upper())


def from_args(args: argparse.Namespace, learner: str) -> dict:
    """The options given on the command line (flags left out take the table's defaults in ``resolve``)."""
    given = {o.name: getattr(args, o.name) for o in for_learner(learner)}
    return resolve({k: v for k, v in given.items() if v is not None and v is not False}, learner, where="the command line")


def resolve(given: dict, learner: str, where: str) -> dict:
    """Every option of ``learner``, ``given``'s value or the default, checked; ValueError naming
    the key and ``where`` (a recipe file and stage, or "the command line")."""
    if learner not in LEARNERS:
        raise ValueError(f"{where}: learner {learner!r} is not one of {', '.join(LEARNERS)}")
    names = {o.name for o in for_learner(learner)}
    for key in given:
        if key not in names:
            other = [n for n in LEARNERS if n != learner and key in BY_NAME and n in BY_NAME[key].learners]
            raise ValueError(f"{where}: unknown key {key!r}" + (f" (a {other[0]} option, not {learner})" if other else ""))
    out = {}
    for o in for_learner(learner):
        v = given.get(o.name, o.default)
        out[o.name] = _check(o, v, where)
    if out.get("accumulate") and out["resample_starts"] == "none":
        raise ValueError(f"{where}: accumulate needs resample_starts (on fixed starts every evaluation is the same)")
    return out


def _check(o: Option, v: Any, where: str) -> Any:
    bad = f"{where}: {o.name} = {v!r}"
    if v is None:
        return None
    if o.kind is bool:
        if not isinstance(v, bool):
            raise ValueError(f"{bad} is not true or false")
        return v
    if o.kind == "jitter":
        if isinstance(v, str):
            v = parse_jitter(v)
        if not (isinstance(v, (list, tuple)) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v)) \
                or min(v) < 0:
            raise ValueError(f"{bad} is not [metres, degrees], both 0 or more")
        return (float(v[0]), float(v[1]))
    if o.kind is int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise ValueError(f"{bad} is not an integer")
    elif o.kind is float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"{bad} is not a number")
        v = float(v)
    elif not isinstance(v, str):
        raise ValueError(f"{bad} is not a string")
    if o.choices and v not in o.choices:
        raise ValueError(f"{bad} is not one of {', '.join(o.choices)}")
    if o.minimum is not None and (v < o.minimum or (o.strict and v == o.minimum)):
        raise ValueError(f"{bad} must be {'above' if o.strict else 'at least'} {o.minimum:g}")
    return v


def rule(opts: dict) -> TrainRule:
    """The evaluation's TrainRule of resolved options."""
    return TrainRule(opts["starts"], resample=opts["resample_starts"] != "none", nominal=opts["resample_starts"] != "all",
                     gate=not opts["every_start"], jitter=opts["jitter"], score=opts["score"],
                     layouts=opts["train_layouts"], range_noise_mm=opts["range_noise_mm"],
                     collision_penalty=opts["collision_penalty"], episode_offset=opts["episode_offset"],
                     randomise=opts["randomise"])


def flags(opts: dict, learner: str) -> list[str]:
    """The command line that gives ``opts`` (for run.json and the docs): only values off the default."""
    out = []
    for o in for_learner(learner):
        v = opts[o.name]
        if v == o.default or (o.kind == "jitter" and tuple(v) == tuple(o.default)) or v is None:
            continue
        if o.kind is bool:
            out.append(o.flag)
        elif o.kind == "jitter":
            out += [o.flag, "%g,%g" % tuple(v)]
        else:
            out += [o.flag, str(v)]
    return out


def to_json(opts: dict) -> dict:
    """Resolved options as run.json records them (the jitter pair as a list)."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in opts.items()}


def add_run_flags(ap: argparse.ArgumentParser, ray: bool = True) -> None:
    """The flags of where and how a run executes, not what it trains (not recipe keys)."""
    if ray:
        ap.add_argument("--executor", choices=["local", "ray"], default="local", help="local processes or a Ray cluster")
        ap.add_argument("--address", default=None,
                        help="Ray cluster address (with --executor ray; default: start a local Ray)")
    ap.add_argument("--out", required=True, type=Path,
                    help="output folder: best.pkl, best.json, statistics.csv, fitness.png, run.json, checkpoint")
    ap.add_argument("--resume", action="store_true", help="continue from the checkpoint in --out")


def table_markdown() -> str:
    """The options as the Markdown table docs/training-options.md shows (tests check they agree)."""
    rows = ["| recipe key | flag | default | learners | meaning |", "| --- | --- | --- | --- | --- |"]
    for o in OPTIONS:
        rows.append(f"| `{o.name}` | `{o.flag}` | {o.shown_default} | {', '.join(sorted(o.learners))} | {o.help} |")
    return "\n".join(rows) + "\n"
