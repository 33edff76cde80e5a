"""From a neat-python genome to the evaluation plan the C and the twin both follow.

The plan is exactly what neat-python's ``FeedForwardNetwork`` evaluates: the nodes it keeps,
layer by layer as it takes them (each layer in key order), each with its links in genome order. Anything the exporter cannot reproduce
bit for bit is refused here, before any file is written, with a one-line ``ExportError``.
"""

from __future__ import annotations

import dataclasses
import math

import neat
import numpy as np

ACTIVATIONS = ("identity", "sigmoid", "tanh", "sin", "gauss", "relu", "elu", "lelu", "selu", "softplus",
               "clamped", "inv", "log", "exp", "abs", "hat", "square", "cube")
AGGREGATIONS = ("sum", "product", "max", "min", "maxabs", "median", "mean")


class ExportError(ValueError):
    """The genome or config cannot be exported; the message says why."""


@dataclasses.dataclass(frozen=True)
class NodePlan:
    key: int
    activation: str
    aggregation: str
    bias: float
    response: float
    sources: tuple[int, ...]  # indices into the value array: inputs first, then nodes in order
    weights: tuple[float, ...]


@dataclasses.dataclass(frozen=True)
class NetPlan:
    num_inputs: int
    num_outputs: int
    nodes: tuple[NodePlan, ...]
    outputs: tuple[int, ...]  # value-array index of each output, or -1: never computed (0)

    @property
    def connections(self) -> int:
        return sum(len(n.sources) for n in self.nodes)

    @property
    def parameters(self) -> int:
        """As the paper counts: weights, biases and responses of the nodes in use."""
        return self.connections + 2 * len(self.nodes)

    @property
    def affine(self) -> bool:
        return all(n.activation == "identity" and n.aggregation == "sum" for n in self.nodes)


@dataclasses.dataclass(frozen=True)
class AffinePlan:
    """``y = A x + c``: the folded form of an all-identity, all-sum network."""

    num_inputs: int
    num_outputs: int
    A: tuple[tuple[float, ...], ...]  # num_outputs rows of num_inputs
    c: tuple[float, ...]

    @property
    def parameters(self) -> int:
        return self.num_inputs * self.num_outputs + self.num_outputs


def check_functions(node: int, activation: str, aggregation: str) -> None:
    """ExportError unless the exporter writes the node's activation and aggregation (never a
    C switch that would fall through to 0 for it)."""
    if activation not in ACTIVATIONS:
        raise ExportError(f"node {node}: activation {activation!r} is not one the exporter knows ({', '.join(ACTIVATIONS)})")
    if aggregation not in AGGREGATIONS:
        raise ExportError(f"node {node}: aggregation {aggregation!r} is not one the exporter knows "
                          f"({', '.join(AGGREGATIONS)})")


def _finite(value: float, what: str) -> float:
    if not math.isfinite(value):
        raise ExportError(f"{what} is {value}: only finite values can be exported")
    return float(value)


def _connection_in_cycle(connections: list[tuple[int, int]]) -> tuple[int, int] | None:
    """A connection on a cycle of the graph, or None: Kahn's topological sort, O(V + E).

    (neat-python's ``creates_cycle`` per connection is O(E) each, 0.3 s for a paper-size genome.)
    """
    indegree: dict[int, int] = {}
    out: dict[int, list[int]] = {}
    for a, b in connections:
        indegree.setdefault(a, 0)
        indegree[b] = indegree.get(b, 0) + 1
        out.setdefault(a, []).append(b)
    ready = [n for n, d in indegree.items() if d == 0]
    while ready:
        n = ready.pop()
        for m in out.get(n, ()):
            indegree[m] -= 1
            if indegree[m] == 0:
                ready.append(m)
    left = {n for n, d in indegree.items() if d > 0}
    return next((k for k in connections if k[0] in left and k[1] in left), None)


def build_plan(genome, config: neat.Config) -> NetPlan:
    gc = config.genome_config
    if not gc.feed_forward:
        raise ExportError("config has feed_forward = False: only feed-forward networks can be exported")
    inputs, outputs = list(gc.input_keys), list(gc.output_keys)
    missing = [k for k in outputs if k not in genome.nodes]
    if missing:
        raise ExportError(f"genome has no output node(s) {missing} of its config's {len(outputs)} outputs")
    enabled = [k for k, c in genome.connections.items() if c.enabled]
    for k in enabled:
        if k[0] < 0 and k[0] not in inputs:
            raise ExportError(f"connection {k} reads input {k[0]}, but the config has {len(inputs)} inputs")
        if k[0] >= 0 and k[0] not in genome.nodes or k[1] not in genome.nodes:
            raise ExportError(f"connection {k} names a node the genome does not have")
    cyclic = _connection_in_cycle(enabled)
    if cyclic is not None:
        raise ExportError(f"connection {cyclic} closes a cycle: the genome is recurrent")
    for node, gene in sorted(genome.nodes.items()):
        check_functions(node, gene.activation, gene.aggregation)
    net = neat.nn.FeedForwardNetwork.create(genome, config)
    # neat-python evaluates layer by layer, each layer in a set's order; no node reads another
    # of its own layer, so taking each layer in key order gives every value the same bits, and
    # the hidden layers of a dense MLP (train/mlp_genome.py) contiguous runs of the value array
    layers, _required = neat.graphs.feed_forward_layers(inputs, outputs, enabled)
    layer_of = {node: depth for depth, layer in enumerate(layers) for node in layer}
    index = {k: i for i, k in enumerate(inputs)}
    nodes = []
    for node, _act, _agg, bias, response, links in sorted(net.node_evals, key=lambda e: (layer_of[e[0]], e[0])):
        gene = genome.nodes[node]
        nodes.append(NodePlan(
            key=node, activation=gene.activation, aggregation=gene.aggregation,
            bias=_finite(bias, f"node {node} bias"), response=_finite(response, f"node {node} response"),
            sources=tuple(index[src] for src, _w in links),
            weights=tuple(_finite(w, f"weight of connection ({src}, {node})") for src, w in links),
        ))
        index[node] = len(inputs) + len(nodes) - 1
    return NetPlan(len(inputs), len(outputs), tuple(nodes), tuple(index.get(k, -1) for k in outputs))


def fold_affine(plan: NetPlan) -> AffinePlan:
    """Compose an affine network into ``A x + c`` (in float64; rounded once to float32 when emitted)."""
    if not plan.affine:
        bad = next(n for n in plan.nodes if not (n.activation == "identity" and n.aggregation == "sum"))
        raise ExportError(f"--fold-affine needs identity activation and sum aggregation on every node; "
                          f"node {bad.key} is {bad.activation}/{bad.aggregation}")
    n_in = plan.num_inputs
    # Row i holds (weights over the inputs, constant) of value i; numpy's elementwise float64
    # multiply and add round exactly as the scalar loop they replace, in the same order.
    weights = [np.eye(1, n_in, i)[0] for i in range(n_in)]
    consts = [0.0] * n_in
    for node in plan.nodes:
        w = np.zeros(n_in)
        b = 0.0
        for src, weight in zip(node.sources, node.weights):
            w = w + weight * weights[src]
            b += weight * consts[src]
        weights.append(node.response * w)
        consts.append(node.bias + node.response * b)
    out_w = [tuple(float(v) for v in weights[i]) if i >= 0 else (0.0,) * n_in for i in plan.outputs]
    out_c = [consts[i] if i >= 0 else 0.0 for i in plan.outputs]
    return AffinePlan(n_in, plan.num_outputs, tuple(out_w), tuple(out_c))
