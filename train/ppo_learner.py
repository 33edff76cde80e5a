"""``snake-train ppo``: PPO (stable-baselines3) on the same task and inputs, the gradient-based rival.

The policy is an MLP (``net_arch``, tanh) from the 27 inputs the deployed controller layer
computes to the network's two raw outputs, which the layer maps to omega and phi0 as it
does for a NEAT genome (train/policy_env.py); its episodes are drawn like NEAT's (jittered
starts, random training layouts, range noise, the same seed functions) and its reward is
the per-step form of NEAT's episode score. The deterministic policy (the Gaussian's mean)
becomes a neat-python genome of fixed topology (train/mlp_genome.py), so it is exported,
compiled, run on the M4F and in SIL like any controller.

Every ``checkpoint_steps`` control steps (whole rollouts) the run saves a checkpoint (the
SB3 model with its optimiser, every random state and each environment's episode count),
exports the policy to ``generations/NNNN.json`` and scores it on ``curve_starts`` nominal
selection starts: the learning curve (``curve.csv``). ``best.pkl`` is the checkpoint that
reached the goal most often there (then fewest collisions, then the later one). At a
checkpoint every environment starts a new episode (the episode cut short is bootstrapped
as a truncation), so ``--resume`` continues from a state the uninterrupted run also
passes through: the resumed run is the uninterrupted one, bit for bit (tested).

Needs the ``rl`` extra: ``pip install -e '.[rl]'`` (stable-baselines3, torch==2.13.0: the
CPU build; an unpinned torch pulls a CUDA build of several GB).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import pickle
import platform
import random
import sys
import time
from pathlib import Path

import numpy as np

from snakeneat import __version__, genome_io
from snakeneat import task as task_mod
from snakeneat.cli_options import fail, summary
from snakeneat.train import curves, options, seeds
from snakeneat.train.mlp_genome import MLP_CONFIG, mlp_config, mlp_genome
from snakeneat.train.policy_env import DeployedInputsEnv, train_rule
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.sim.env import ENV_ID
from snakeneat.train.trainer import GENERATIONS_DIR, Interrupted, SignalsAsInterrupt, provenance

MODEL = "ppo-checkpoint.zip"
STATE = "ppo-checkpoint.pkl"
CURVE_FIELDS = ["checkpoint", "control_steps", "reached", "episodes", "collisions_mean", "collision_free",
                "steps_mean", "train_s"]


def require_sb3():
    """(torch, stable_baselines3), or ValueError saying how to install them."""
    try:
        import stable_baselines3
        import torch
    except ImportError as e:
        raise ValueError(f"snake-train ppo needs the rl extra ({e.name} is missing): "
                         "pip install -e '.[rl]' (stable-baselines3 and torch==2.13.0, the CPU build)") from None
    return torch, stable_baselines3


def net_arch(text: str) -> list[int]:
    try:
        widths = [int(v) for v in str(text).split(",")]
    except ValueError:
        widths = []
    if not widths or min(widths) < 1:
        raise ValueError(f"net_arch = {text!r} is not a comma list of layer widths such as 64,64")
    return widths


def checkpoint_steps(opts: dict) -> int:
    """Control steps between checkpoints: ``checkpoint_steps`` in whole rollouts, at least one."""
    rollout = opts["n_steps"] * opts["n_envs"]
    return max(1, opts["checkpoint_steps"] // rollout) * rollout


def checkpoints(opts: dict) -> int:
    """The checkpoints of a run, each a generations/NNNN.json: the last one ends the budget."""
    return -(-opts["control_steps"] // checkpoint_steps(opts))


def policy_layers(model) -> list[tuple[np.ndarray, np.ndarray]]:
    """The deterministic policy's layers [(W, b), ...]: the policy MLP, then the action head (the Gaussian's mean)."""
    import torch
    linears = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    linears.append(model.policy.action_net)
    return [(m.weight.detach().numpy().astype(np.float64), m.bias.detach().numpy().astype(np.float64)) for m in linears]


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-train ppo", description=summary(__doc__),
                                 epilog="docs/training-options.md: every option, with its recipe key")
    options.add_flags(ap, options.PPO)
    options.add_run_flags(ap, ray=False)
    return ap


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    try:
        opts = options.from_args(args, options.PPO)
        train_ppo(opts, out=args.out, resume=args.resume, command=["snake-train", "ppo", *argv])
    except (ValueError, OSError) as e:
        return fail("snake-train ppo", e)
    except Interrupted:
        return 130
    print(f"snake-train ppo: done; wrote {args.out}/best.pkl", file=sys.stderr)
    return 0


def _envs(arenas, task, rule, n_envs):
    """The run's environments, stepped in this process. Measured on a 2-core VM: SB3's
    SubprocVecEnv (a process an environment, a pipe round trip each step) ran 4 environments
    at 300-500 control steps/s, one process alone at 544; two runs side by side use both cores."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    def make(w):
        return lambda: DeployedInputsEnv(arenas, task, rule, worker=w, workers=n_envs)
    return DummyVecEnv([make(w) for w in range(n_envs)])


def _progress_callback(log, checkpoint: int, chunks: int, total_steps: int, every_s: float = 30.0):
    """An SB3 callback that logs, at most every ``every_s`` seconds, how far the run is between
    checkpoints (a checkpoint takes minutes). It only reads the model: the run's random
    stream and so its result are the same with it."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Progress(BaseCallback):
        def _on_training_start(self) -> None:
            self.t0 = self.last = time.perf_counter()
            self.start_steps = self.num_timesteps

        def _on_step(self) -> bool:
            now = time.perf_counter()
            if now - self.last >= every_s:
                self.last = now
                done = self.num_timesteps - self.start_steps
                rate = done / (now - self.t0)
                eta = (total_steps - self.num_timesteps) / rate if rate > 0 else float("inf")
                log(f"ppo checkpoint {checkpoint + 1} of {chunks}: {self.num_timesteps:,} of {total_steps:,} "
                    f"control steps, {rate:,.0f} a second, {eta / 60:.0f} min of training left")
            return True

    return Progress()


def _random_state(torch) -> dict:
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}


def _set_random_state(torch, state: dict) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])


def train_ppo(opts: dict, *, out: Path, resume: bool, command: list[str], run_info: dict | None = None,
              log=lambda s: print(s, file=sys.stderr, flush=True)) -> None:
    """One PPO run of resolved options (train/options.py). ValueError or OSError on bad input,
    before anything runs; Interrupted (the last checkpoint kept) on Ctrl-C or SIGTERM."""
    torch, _sb3 = require_sb3()
    from stable_baselines3 import PPO

    task = task_mod.load_task(opts["task"])
    arenas = arena_mod.parse_arena_list(opts["arena"])
    rule = train_rule(opts)
    widths = net_arch(opts["net_arch"])
    DeployedInputsEnv.check(task, rule)
    rollout = opts["n_steps"] * opts["n_envs"]
    if opts["batch_size"] > rollout:
        raise ValueError(f"batch_size = {opts['batch_size']} is more than a rollout's {rollout} steps "
                         f"(n_steps x n_envs)")
    chunk, chunks = checkpoint_steps(opts), checkpoints(opts)
    neat_config = mlp_config(task.num_inputs)
    neat_text = MLP_CONFIG.read_text()
    provenance()  # the code this process runs, before a commit made while it trains
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)  # measured: 2 threads run SB3's small MLP more than 10 times slower
    venv = _envs(arenas, task, rule, opts["n_envs"])
    curve: list[dict] = []
    try:
        if resume and (out / STATE).is_file():
            with open(out / STATE, "rb") as fh:
                state = pickle.load(fh)  # our own file
            model = PPO.load(out / MODEL, env=venv, device="cpu")
            _set_random_state(torch, state["random"])
            for w, n in enumerate(state["episodes_started"]):
                venv.env_method("set_episodes_started", n, indices=[w])
            curve = state["curve"]
            log(f"resumed from {out / STATE} at checkpoint {len(curve)} ({model.num_timesteps:,} control steps)")
        else:
            model = PPO("MlpPolicy", venv, learning_rate=opts["learning_rate"], n_steps=opts["n_steps"],
                        batch_size=opts["batch_size"], n_epochs=opts["n_epochs"], gamma=opts["gamma"],
                        gae_lambda=opts["gae_lambda"], ent_coef=opts["ent_coef"], seed=opts["seed"], device="cpu",
                        policy_kwargs={"net_arch": {"pi": widths, "vf": widths}, "activation_fn": torch.nn.Tanh,
                                       "log_std_init": opts["log_std_init"]}, verbose=0)
        train_s = curve[-1]["train_s"] if curve else 0.0
        with SignalsAsInterrupt() as signals:
            while len(curve) < chunks:
                k = len(curve)
                t0 = time.perf_counter()
                model._last_obs = None  # every environment starts a new episode at a checkpoint
                model.learn(total_timesteps=min(chunk, opts["control_steps"] - model.num_timesteps),
                            reset_num_timesteps=False,
                            callback=_progress_callback(log, k, chunks, opts["control_steps"]))
                train_s += time.perf_counter() - t0
                genome = mlp_genome(policy_layers(model), neat_config, key=k + 1)
                (out / GENERATIONS_DIR).mkdir(exist_ok=True)
                path = out / GENERATIONS_DIR / f"{k:04d}.json"
                genome_io.save_controller_json(path, genome, neat_text, task.to_dict(), opts["arena"])
                row = {"checkpoint": k, "control_steps": int(model.num_timesteps), "train_s": round(train_s, 1),
                       **curves.score(path, opts["curve_starts"])}
                with signals.held():  # the model, its state and the outputs of one checkpoint: all or none
                    curve.append(row)
                    _save_checkpoint(out, model, venv, torch, curve)
                    _write_outputs(out, curve, opts, command, run_info, neat_text, task)
                log(f"ppo checkpoint {k:3d}  {row['control_steps']:,} control steps  "
                    + (f"curve {row['reached']}/{row['episodes']} reached, {row['collisions_mean']:.2f} collisions  "
                       if row["episodes"] else "") + f"{train_s:.0f} s")
    except KeyboardInterrupt:
        log(f"interrupted: the checkpoint after {len(curve)} of {chunks} is in {out}; continue with --resume")
        raise Interrupted from None
    finally:
        venv.close()


def best_checkpoint(curve: list[dict]) -> int:
    """The checkpoint that reached the goal most often on the curve's starts, then fewest
    collisions a success, then the later one (the last one when the curve scores nothing)."""
    return max(range(len(curve)), key=lambda k: (curve[k]["reached"], -curve[k]["collisions_mean"], k))


def _save_checkpoint(out: Path, model, venv, torch, curve: list[dict]) -> None:
    buf = io.BytesIO()
    model.save(buf)
    genome_io.write_atomic(out / MODEL, buf.getvalue())
    state = {"random": _random_state(torch), "episodes_started": venv.get_attr("episodes_started"), "curve": curve}
    genome_io.write_atomic(out / STATE, pickle.dumps(state))


def _write_outputs(out: Path, curve: list[dict], opts: dict, command: list[str], run_info: dict | None,
                   neat_text: str, task) -> None:
    best = best_checkpoint(curve)
    record = json.loads((out / GENERATIONS_DIR / f"{best:04d}.json").read_text())
    best_genome = genome_io.genome_from_dict(record["genome"], mlp_config(task.num_inputs).genome_config)
    genome_io.save_controller(out, best_genome, neat_text, task.to_dict(), opts["arena"])
    text = io.StringIO()
    w = csv.DictWriter(text, fieldnames=CURVE_FIELDS, lineterminator="\n")
    w.writeheader()
    w.writerows(curve)
    genome_io.write_atomic(out / "curve.csv", text.getvalue())
    import stable_baselines3
    import torch
    run = {"command": command, "learner": "ppo", "env": ENV_ID, "seed": opts["seed"],
           "generations_run": len(curve),  # checkpoints, each a generations/NNNN.json, as a recipe's selection counts them
           "best_checkpoint": best,
           "control_steps": curve[-1]["control_steps"], "wall_s": curve[-1]["train_s"],
           "curve_seeds": f"nominal condition of the selection range (episodes {seeds.SELECT_EPISODES.start:,} and up)",
           "curve": curve, "options": options.to_json(opts), **(run_info or {}),
           "versions": {"snake-neat": __version__, "python": platform.python_version(),
                        "stable-baselines3": stable_baselines3.__version__, "torch": torch.__version__},
           **provenance()}
    genome_io.write_atomic(out / "run.json", json.dumps(run, indent=1) + "\n")
