"""The network evaluated fast in float32 for training.

When every node on the way to the outputs is identity with sum aggregation (the paper's
config), the network is affine, ``y = A x + c``; ``FastNet`` folds it once per genome into a
2 x 120 float32 matrix. Other genomes are evaluated node by node in float32 with numpy
versions of neat-python's activations. Neither is a bit-exact reference (numpy sums in its
own order): the exported C and its twin are; tests/test_fastnet.py bounds the difference
from neat-python's float64 ``activate``.
"""

from __future__ import annotations

import numpy as np
import neat

_F = np.float32


def _sigmoid(z):
    return 1.0 / (1.0 + np.exp(-np.clip(5.0 * z, -60.0, 60.0)))


def _softplus(z):
    return 0.2 * np.log1p(np.exp(np.clip(5.0 * z, -60.0, 60.0)))


def _inv(z):
    return 0.0 if z == 0 else 1.0 / z


def _log(z):
    return np.log(max(1e-7, z))


def _exp(z):
    return np.exp(np.clip(z, -60.0, 60.0))


ACTIVATIONS = {
    "identity": lambda z: z,
    "sigmoid": _sigmoid,
    "tanh": lambda z: np.tanh(np.clip(2.5 * z, -60.0, 60.0)),
    "sin": lambda z: np.sin(np.clip(5.0 * z, -60.0, 60.0)),
    "gauss": lambda z: np.exp(-5.0 * np.clip(z, -3.4, 3.4) ** 2),
    "relu": lambda z: z if z > 0 else 0.0,
    "elu": lambda z: z if z > 0 else np.exp(z) - 1,
    "lelu": lambda z: z if z > 0 else 0.005 * z,
    "selu": lambda z: 1.0507009873554804934193349852946 * z if z > 0
    else 1.0507009873554804934193349852946 * 1.6732632423543772848170429916717 * (np.exp(z) - 1),
    "softplus": _softplus,
    "clamped": lambda z: np.clip(z, -1.0, 1.0),
    "inv": _inv,
    "log": _log,
    "exp": _exp,
    "abs": abs,
    "hat": lambda z: max(0.0, 1 - abs(z)),
    "square": lambda z: z * z,
    "cube": lambda z: z * z * z,
}

AGGREGATIONS = {
    "sum": np.sum,
    "product": lambda v: np.prod(v) if len(v) else 1.0,
    "max": lambda v: np.max(v) if len(v) else 0.0,
    "min": lambda v: np.min(v) if len(v) else 0.0,
    "maxabs": lambda v: v[np.argmax(np.abs(v))] if len(v) else 0.0,
    "median": lambda v: np.median(v) if len(v) else 0.0,
    "mean": lambda v: np.mean(v) if len(v) else 0.0,
}


class FastNet:
    def __init__(self, genome, config: neat.Config):
        gc = config.genome_config
        self.input_keys = list(gc.input_keys)
        self.output_keys = list(gc.output_keys)
        net = neat.nn.FeedForwardNetwork.create(genome, config)
        self._evals = []
        affine = True
        for node, _act, _agg, bias, response, links in net.node_evals:
            ng = genome.nodes[node]
            affine &= ng.activation == "identity" and ng.aggregation == "sum"
            self._evals.append((node, ng.activation, ng.aggregation, bias, response, links))
        self.affine = affine
        if affine:
            self.A, self.c = self._fold()
        else:
            self._steps, self._outputs = self._slots()
            self._size = len(self.input_keys) + len(self._steps) + 1  # inputs, nodes, the zero slot

    def _fold(self) -> tuple[np.ndarray, np.ndarray]:
        """Compose the affine nodes in float64, then round once to float32."""
        n_in = len(self.input_keys)
        rows = {k: (np.eye(n_in)[i], 0.0) for i, k in enumerate(self.input_keys)}
        for node, _a, _g, bias, response, links in self._evals:
            w = np.zeros(n_in)
            b = 0.0
            for src, weight in links:
                sw, sb = rows[src]
                w += weight * sw
                b += weight * sb
            rows[node] = (response * w, bias + response * b)
        zero = (np.zeros(n_in), 0.0)
        A = np.array([rows.get(k, zero)[0] for k in self.output_keys], dtype=np.float64)
        # an output no path reaches outputs act(bias); neat-python leaves it 0 (never evaluated)
        c = np.array([rows.get(k, zero)[1] for k in self.output_keys], dtype=np.float64)
        return A.astype(_F), c.astype(_F)

    def _slots(self):
        """Each node as (source slots, float32 weights, functions, bias, response) over one value
        array, inputs first: a node costs one gather and one multiply instead of a loop in Python."""
        slot = {k: i for i, k in enumerate(self.input_keys)}
        steps = []
        for node, act, agg, bias, response, links in self._evals:
            steps.append((np.array([slot[s] for s, _w in links], dtype=np.intp), np.array([w for _s, w in links], dtype=_F),
                          ACTIVATIONS[act], AGGREGATIONS[agg], _F(bias), _F(response)))
            slot[node] = len(slot)
        # an output no path reaches stays 0, as in neat-python (the slot past the last node)
        return steps, np.array([slot.get(k, len(slot)) for k in self.output_keys], dtype=np.intp)

    def activate(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=_F)
        if self.affine:
            return self.A @ x + self.c
        values = np.zeros(self._size, dtype=_F)
        values[:x.size] = x
        for i, (sources, weights, act, agg, bias, response) in enumerate(self._steps, start=x.size):
            values[i] = act(bias + response * _F(agg(values[sources] * weights)))
        return values[self._outputs]
