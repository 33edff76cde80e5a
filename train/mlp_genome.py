"""A dense tanh MLP as a neat-python genome, so a gradient-trained policy takes the export path.

The export, its C and twin, the firmware, snake-eval and snake-sil all take a neat-python
genome; a fixed-topology network is a genome with fixed connections (as the CMA-ES learner's
linear policy is). ``mlp_genome(layers)`` writes layers ``y = W x + b`` (torch's convention:
W is outputs x inputs), every hidden layer tanh and the last identity, as hidden nodes
2, 3, ... in layer order and connections in input order. neat-python's tanh is tanh(2.5 z)
with z = bias + response * sum, so a hidden node carries response 0.4 and bias 0.4 b: the
C computes tanh(2.5 (0.4 b + 0.4 sum)), torch tanh(b + sum), equal up to float32 rounding
(and the order of the sum: torch's matmul does not add in input order).
"""

from __future__ import annotations

from pathlib import Path

import neat
import numpy as np
from neat.innovation import InnovationTracker

from snakeneat.export.ops import NEAT_TANH_SCALE
from snakeneat.neat_config import load_neat_config

MLP_CONFIG = Path(__file__).resolve().parent / "configs" / "mlp.ini"


def mlp_config(num_inputs: int) -> neat.Config:
    return load_neat_config(str(MLP_CONFIG), num_inputs=num_inputs)


def mlp_genome(layers: list[tuple[np.ndarray, np.ndarray]], config: neat.Config, key: int = 1):
    """The genome of ``layers`` [(W, b), ...]: tanh between them, identity out."""
    gc = config.genome_config
    if gc.innovation_tracker is None:  # set by neat's reproduction; a fixed topology has none
        gc.innovation_tracker = InnovationTracker()
    sizes = [layers[0][0].shape[1]] + [w.shape[0] for w, _b in layers]
    if sizes[0] != gc.num_inputs or sizes[-1] != gc.num_outputs:
        raise ValueError(f"an MLP of {sizes[0]} inputs and {sizes[-1]} outputs does not fit a config of "
                         f"{gc.num_inputs} and {gc.num_outputs}")
    g = neat.DefaultGenome(key)
    g.configure_new(gc)  # output nodes only: the config is unconnected, with no hidden nodes
    previous = list(gc.input_keys)
    next_key = max(gc.output_keys) + 1
    for depth, (w, b) in enumerate(layers):
        last = depth == len(layers) - 1
        if last:
            keys = list(gc.output_keys)
        else:
            keys = list(range(next_key, next_key + w.shape[0]))
            next_key += w.shape[0]
        for row, node_key in enumerate(keys):
            node = g.nodes.get(node_key) or gc.node_gene_type(node_key)
            node.aggregation = "sum"
            if last:
                node.activation, node.response, node.bias = "identity", 1.0, float(b[row])
            else:
                node.activation, node.response = "tanh", 1.0 / NEAT_TANH_SCALE
                node.bias = float(b[row]) / NEAT_TANH_SCALE
            g.nodes[node_key] = node
            for col, src in enumerate(previous):
                conn = gc.connection_gene_type((src, node_key), innovation=gc.innovation_tracker.get_innovation_number(
                    src, node_key, "mlp"))
                conn.weight, conn.enabled = float(w[row, col]), True
                g.connections[(src, node_key)] = conn
        previous = keys
    return g


def mlp_forward(layers: list[tuple[np.ndarray, np.ndarray]], x: np.ndarray) -> np.ndarray:
    """The MLP in float64, as a reference for the float32 deployed form."""
    h = np.asarray(x, dtype=np.float64)
    for depth, (w, b) in enumerate(layers):
        h = w.astype(np.float64) @ h + b
        if depth < len(layers) - 1:
            h = np.tanh(h)
    return h
