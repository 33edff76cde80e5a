"""A gradient-trained policy as a neat-python genome, so it takes the export path.

``mlp_genome(layers, config)`` is the genome of a dense MLP (snakeneat/mlp_file.py has the
one definition of how layers become nodes and connections) under this learner's config,
``configs/mlp.ini``, which every PPO record holds. ``mlp_forward`` is the MLP in float64, the
reference the float32 deployed form is held to.

``python -m snakeneat.train.mlp_genome POLICY.zip OUT.npz`` writes a stable-baselines3 PPO
policy trained elsewhere as a dense-MLP file, which snake-export, snake-eval and snake-bench
read (docs/porting.md, "Bring a policy").
"""

from __future__ import annotations

import sys
from pathlib import Path

import neat
import numpy as np

from snakeneat import genome_io, mlp_file
from snakeneat import task as task_mod
from snakeneat.neat_config import load_neat_config

MLP_CONFIG = Path(__file__).resolve().parent / "configs" / "mlp.ini"


def mlp_config(num_inputs: int) -> neat.Config:
    return load_neat_config(str(MLP_CONFIG), num_inputs=num_inputs)


def mlp_genome(layers: mlp_file.Layers, config: neat.Config, key: int = 1, hidden: str = "tanh"):
    """The genome of ``layers`` [(W, b), ...]: ``hidden`` (tanh or relu) between them, identity out."""
    gc = config.genome_config
    sizes = [layers[0][0].shape[1]] + [w.shape[0] for w, _b in layers]
    if sizes[0] != gc.num_inputs or sizes[-1] != gc.num_outputs:
        raise ValueError(f"an MLP of {sizes[0]} inputs and {sizes[-1]} outputs does not fit a config of "
                         f"{gc.num_inputs} and {gc.num_outputs}")
    return genome_io.genome_from_dict(mlp_file.mlp_genome_dict(layers, hidden, key), gc)


def mlp_forward(layers: mlp_file.Layers, x: np.ndarray, hidden: str = "tanh") -> np.ndarray:
    """The MLP in float64, as a reference for the float32 deployed form."""
    h = np.asarray(x, dtype=np.float64)
    for depth, (w, b) in enumerate(layers):
        h = w.astype(np.float64) @ h + b
        if depth < len(layers) - 1:
            h = np.tanh(h) if hidden == "tanh" else np.maximum(h, 0.0)
    return h


def sb3_layers(path: Path) -> tuple[mlp_file.Layers, str]:
    """A stable-baselines3 PPO policy's deterministic MLP and its hidden activation. Loading
    an SB3 zip unpickles parts of it: load only a file you trust."""
    import torch
    from stable_baselines3 import PPO

    from snakeneat.train.ppo_learner import policy_layers
    try:
        model = PPO.load(str(path), device="cpu")
    except Exception as e:  # SB3 raises what its zip, pickle and torch readers raise
        raise ValueError(f"{path}: not a stable-baselines3 PPO file ({type(e).__name__}: {e})") from None
    act = model.policy.activation_fn
    hidden = {torch.nn.Tanh: "tanh", torch.nn.ReLU: "relu"}.get(act)
    if hidden is None:
        raise ValueError(f"{path}: a policy of {act.__name__} layers; the export takes tanh or relu")
    return policy_layers(model), hidden


def main(argv: list[str] | None = None) -> int:
    """``python -m snakeneat.train.mlp_genome POLICY.zip OUT.npz [--task PRESET]``: a
    stable-baselines3 PPO policy (an MlpPolicy of tanh or relu layers on the nav inputs, as
    snakeneat.train.policy_env gives them) as a dense-MLP file that snake-export, snake-eval
    and snake-bench read. Needs the rl extra."""
    import argparse

    from snakeneat.cli_options import fail, summary
    from snakeneat.train.ppo_learner import require_sb3
    prog = "python -m snakeneat.train.mlp_genome"
    ap = argparse.ArgumentParser(prog=prog, description=summary(main.__doc__))
    ap.add_argument("policy", type=Path, help="a stable-baselines3 PPO .zip (PPO.save); convert only one you trust")
    ap.add_argument("out", type=Path, help="the dense-MLP file to write (.npz)")
    ap.add_argument("--task", choices=task_mod.preset_names(), help="the task preset it was trained on, stored with it")
    args = ap.parse_args(argv)
    if args.out.suffix != ".npz":
        return fail(prog, f"{args.out}: the output is a .npz file")
    try:
        require_sb3()
        layers, hidden = sb3_layers(args.policy)
        tmp = args.out.with_name(f".{args.out.stem}.check.npz")
        try:  # it must read back as a controller (the nav set's shape) before it takes the name
            mlp_file.write(tmp, layers, hidden, args.task)
            mlp_file.read_layers(tmp)
            tmp.replace(args.out)
        finally:
            tmp.unlink(missing_ok=True)
    except (ValueError, OSError) as e:
        return fail(prog, str(e).splitlines()[0])
    widths = " -> ".join(str(n) for n in [layers[0][0].shape[1]] + [w.shape[0] for w, _ in layers])
    print(f"{prog}: wrote {args.out} ({widths}, {hidden} hidden layers)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
