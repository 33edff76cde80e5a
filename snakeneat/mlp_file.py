"""A dense MLP as a controller: the genome it is, and the file that brings one from outside.

The export, its C and twin, the firmware, snake-eval and snake-sil all take a neat-python
genome; a fixed-topology network is a genome with fixed connections. ``mlp_genome_dict``
writes layers ``y = W x + b`` (torch's convention: W is outputs x inputs), every hidden layer
tanh or relu and the last identity, as hidden nodes 2, 3, ... in layer order and connections
in input order, innovation numbers in that order. neat-python's tanh is tanh(2.5 z) with
z = bias + response * sum, so a tanh node carries response 0.4 and bias 0.4 b: the C
computes tanh(2.5 (0.4 b + 0.4 sum)), torch tanh(b + sum), equal up to float32 rounding (and
the order of the sum: torch's matmul does not add in input order). A relu node is relu(b +
sum) as it is. The PPO learner stores its policy this way (train/mlp_genome.py).

A policy trained outside the project comes in as a dense-MLP file (``.npz``, read with
numpy's ``allow_pickle=False``, so it cannot run code): ``W0, b0, W1, b1, ...`` in torch's
convention, an optional ``hidden_activation`` (``tanh``, the default, or ``relu``) and an
optional ``task`` (a preset of the nav input set). ``genome_io.load_controller`` reads it
wherever best.json is read (snake-export, snake-eval, snake-bench; docs/porting.md, "Bring a
policy"). Its NEAT config is the shape-only one of neat-python's network JSON.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from snakeneat import genome_io
from snakeneat import task as task_mod
from snakeneat.neat_config import NEAT_TANH_SCALE

HIDDEN_ACTIVATIONS = ("tanh", "relu")
OUTPUTS = 2  # o1, o2: the task's mapping makes omega and phi0 of them
Layers = list[tuple[np.ndarray, np.ndarray]]


def mlp_genome_dict(layers: Layers, hidden: str = "tanh", key: int = 1) -> dict[str, Any]:
    """The genome of ``layers`` [(W, b), ...] in genome_io's dict form: ``hidden`` between
    them, identity out; inputs -1..-n, outputs 0..m-1 as neat-python numbers them."""
    n_in, n_out = layers[0][0].shape[1], layers[-1][0].shape[0]
    nodes: dict[str, dict[str, Any]] = {}
    connections: list[dict[str, Any]] = []
    previous = [-k for k in range(1, n_in + 1)]
    next_key = n_out
    for depth, (w, b) in enumerate(layers):
        last = depth == len(layers) - 1
        keys = list(range(n_out)) if last else list(range(next_key, next_key + w.shape[0]))
        next_key += 0 if last else w.shape[0]
        for row, node_key in enumerate(keys):
            if last or hidden == "relu":
                response, bias = 1.0, float(b[row])
            else:
                response, bias = 1.0 / NEAT_TANH_SCALE, float(b[row]) / NEAT_TANH_SCALE
            nodes[str(node_key)] = {"bias": bias, "response": response, "activation": "identity" if last else hidden,
                                    "aggregation": "sum"}
            first = len(connections) + 1
            connections += [{"in": src, "out": node_key, "weight": float(w[row, col]), "enabled": True,
                             "innovation": first + col} for col, src in enumerate(previous)]
        previous = keys
    return {"key": key, "fitness": None, "nodes": dict(sorted(nodes.items(), key=lambda kv: int(kv[0]))),
            "connections": connections}


def write(path: str | Path, layers: Layers, hidden: str = "tanh", task: str | None = None) -> None:
    """``layers`` as a dense-MLP file, written whole or not at all."""
    arrays: dict[str, np.ndarray] = {}
    for i, (w, b) in enumerate(layers):
        arrays[f"W{i}"], arrays[f"b{i}"] = np.asarray(w), np.asarray(b)
    arrays["hidden_activation"] = np.array(hidden)
    if task is not None:
        arrays["task"] = np.array(task)
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # type: ignore[arg-type]
    genome_io.write_atomic(path, buf.getvalue())


def read_layers(path: Path) -> tuple[Layers, str, str | None]:
    """(layers, hidden activation, task preset or None) of a dense-MLP file; GenomeFileError,
    naming the file, for anything but finite layers that chain from the nav input set's
    inputs to 2 outputs."""
    def bad(why: str) -> genome_io.GenomeFileError:
        return genome_io.GenomeFileError(f"{path}: {why}")
    try:
        with np.load(path, allow_pickle=False) as f:
            arrays = {k: f[k] for k in f.files}
    except (OSError, ValueError, EOFError) as e:
        raise bad(f"not a readable .npz of arrays ({type(e).__name__}: {e})") from None
    n = sum(1 for k in arrays if k.startswith("W"))
    unknown = sorted(set(arrays) - {f"{c}{i}" for i in range(n) for c in "Wb"} - {"hidden_activation", "task"})
    if n == 0 or unknown:
        raise bad(f"a dense-MLP file holds W0, b0, W1, b1, ... (and hidden_activation, task), not {unknown or sorted(arrays)}")
    hidden = str(arrays.get("hidden_activation", "tanh"))
    if hidden not in HIDDEN_ACTIVATIONS:
        raise bad(f"hidden_activation {hidden!r}: one of {', '.join(HIDDEN_ACTIVATIONS)}")
    layers: Layers = []
    width = None
    for i in range(n):
        if f"b{i}" not in arrays or f"W{i}" not in arrays:
            raise bad(f"W{i} without b{i}, or b{i} without W{i}")
        w, b = arrays[f"W{i}"], arrays[f"b{i}"]
        if w.dtype.kind != "f" or b.dtype.kind != "f" or w.ndim != 2 or b.shape != (w.shape[0],):
            raise bad(f"layer {i}: W{i} must be a float matrix (outputs x inputs, torch's convention) and b{i} a "
                      f"float vector of its outputs; they are {w.dtype} {w.shape} and {b.dtype} {b.shape}")
        if width is not None and w.shape[1] != width:
            raise bad(f"layer {i} takes {w.shape[1]} inputs; layer {i - 1} gives {width}")
        if not (np.isfinite(w).all() and np.isfinite(b).all()):
            raise bad(f"layer {i} has a non-finite weight or bias")
        layers.append((w.astype(np.float64), b.astype(np.float64)))
        width = w.shape[0]
    inputs = task_mod.load_preset("nav").num_inputs
    if (layers[0][0].shape[1], width) != (inputs, OUTPUTS):
        raise bad(f"an MLP of {layers[0][0].shape[1]} inputs and {width} outputs; a controller's takes the nav input "
                  f"set's {inputs} and gives {OUTPUTS} (o1, o2)")
    task = None
    if "task" in arrays:
        task = str(arrays["task"])
        if task not in task_mod.preset_names() or task_mod.load_preset(task).inputs.set != "nav":
            raise bad(f"task {task!r} is not a preset of the nav input set; for a task file, give --task")
    return layers, hidden, task


def record(path: Path) -> dict[str, Any]:
    """The controller record of a dense-MLP file, as genome_io.load_controller takes it."""
    layers, hidden, task = read_layers(path)
    text = genome_io.shape_config(layers[0][0].shape[1], OUTPUTS, ["identity", hidden], ["sum"])
    return {"format": genome_io.FORMAT, "genome": mlp_genome_dict(layers, hidden), "neat_config": text,
            "task": task_mod.load_preset(task).to_dict() if task else None, "arena": None}
