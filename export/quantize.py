"""The int8 form of a network, for parts without an FPU: ``snake-export --quantize int8``.

TensorFlow Lite Micro's integer arithmetic (and CMSIS-NN's), on a NEAT graph instead of
layers:

- every value is int8 with a scale and zero point 0 (symmetric): the network's inputs
  share the scale 1/127 (the nav inputs all lie in [-1, 1]: sector proximities and the goal
  distance in [0, 1], sin and cos of the bearing), each hidden node has its own;
- a node's weights are int8, symmetric per node (its accumulator scale S): a weight from a
  source of scale s is round(w s / S), so every product lands in the node's one int32
  accumulator of scale S; S is chosen so the node's largest such weight is 127 (the node's
  response is folded into its weights first). The bias is int32, round(b / S);
- a hidden node's int32 sum is requantised to its int8 scale by a Q31 multiplier and a
  shift (TFLite's MultiplyByQuantizedMultiplier: gemmlowp's saturating rounding doubling
  high multiply, then a rounding right shift), then clamped ([0, 127] for relu, [-127, 127]
  for identity); an output node's sum is turned back into a float32, sum x S, for the gait;
- a tanh node (neat-python's tanh(2.5 z)) has its sum z requantised to one shared input
  scale, 1.6/127 (its int8 value covers z in [-1.6, 1.6], where tanh(2.5 z) reaches 1 to
  within int8's step), and looked up in one table of 255 int8 values, round(127 tanh(2.5 q
  1.6/127)), at the output scale 1/127 (TFLite Micro's int8 tanh is a table of the same
  kind). One table serves every tanh node: 255 bytes.

The integer arithmetic itself is written once per language, in the C template and the twin
template (the twin is the reference the C is held to, bit for bit).

Scales come from interval bounds, not from a calibration set: a hidden node's scale covers
every value its inputs' ranges allow, so nothing ever saturates and no data is needed.
Only what integers can carry is accepted: identity, relu and tanh hidden nodes, identity
output nodes (an output's value is its sum), sum aggregation.
"""

from __future__ import annotations

import dataclasses
import math

from snakeneat.export.plan import ExportError, NetPlan
from snakeneat.neat_config import NEAT_TANH_SCALE

INT8_MAX = 127
INT8_ACTIVATIONS = ("identity", "relu", "tanh")
TANH_INPUT_SCALE = 1.6 / INT8_MAX  # a tanh node's int8 input: z in [-1.6, 1.6], tanh(2.5 z) to +-0.9993
TANH_TABLE = tuple(int(round(INT8_MAX * math.tanh(NEAT_TANH_SCALE * q * TANH_INPUT_SCALE)))
                   for q in range(-INT8_MAX, INT8_MAX + 1))
EXACT_FLOAT_INT = 2 ** 24  # |sum| below this converts to float32 exactly


@dataclasses.dataclass(frozen=True)
class QuantNode:
    key: int
    activation: str  # identity, relu or tanh
    output: bool  # an output node: its sum is dequantised, not requantised
    sources: tuple[int, ...]
    weights: tuple[int, ...]  # int8
    bias: int  # int32, in the accumulator's scale
    acc_scale: float  # S: the real value of one unit of the accumulator
    multiplier: int  # Q31, hidden nodes: S / (the node's own scale) = multiplier 2^-31 2^shift
    shift: int
    scale: float  # the node's own int8 scale (hidden nodes)

    @property
    def low(self) -> int:
        """The least int8 value of the node: 0 for relu, -127 otherwise."""
        return 0 if self.activation == "relu" else -INT8_MAX


@dataclasses.dataclass(frozen=True)
class QuantPlan:
    num_inputs: int
    num_outputs: int
    input_scale: float
    nodes: tuple[QuantNode, ...]
    outputs: tuple[int, ...]  # value-array index of each output, or -1: never computed (0)

    @property
    def connections(self) -> int:
        return sum(len(n.sources) for n in self.nodes)


def quantize_multiplier(m: float) -> tuple[int, int]:
    """``m`` (> 0) as a Q31 multiplier in [2^30, 2^31) and a shift: m = q 2^-31 2^shift (TFLite's QuantizeMultiplier)."""
    if not m > 0 or not math.isfinite(m):
        raise ExportError(f"a requantisation multiplier must be positive and finite, not {m!r}")
    mantissa, shift = math.frexp(m)  # m = mantissa 2^shift, mantissa in [0.5, 1)
    q = round(mantissa * (1 << 31))
    if q == 1 << 31:
        q //= 2
        shift += 1
    if shift < -31:
        return 0, 0
    return q, shift


def input_ranges(num_inputs: int, input_set: str | None, sectors: int = 0) -> list[tuple[float, float]]:
    """Each input's interval: nav sectors and the goal distance in [0, 1], sin and cos in
    [-1, 1]; the paper set's proximities in [0, 1]; a bare network's (no task) [-1, 1]."""
    if input_set == "nav":
        return [(0.0, 1.0)] * sectors + [(-1.0, 1.0), (-1.0, 1.0), (0.0, 1.0)]
    if input_set == "paper":
        return [(0.0, 1.0)] * num_inputs
    return [(-1.0, 1.0)] * num_inputs


def quantize(plan: NetPlan, ranges: list[tuple[float, float]]) -> QuantPlan:
    """The int8 plan of ``plan``, its inputs within ``ranges`` (``input_ranges``); ExportError
    naming the first node the int8 form cannot carry."""
    for n in plan.nodes:
        if n.activation not in INT8_ACTIVATIONS:
            raise ExportError(f"node {n.key}: activation {n.activation!r} has no int8 form "
                              f"(--quantize int8 takes {', '.join(INT8_ACTIVATIONS)})")
        if n.aggregation != "sum":
            raise ExportError(f"node {n.key}: aggregation {n.aggregation!r} has no int8 form (--quantize int8 takes sum)")
    output_index = set(plan.outputs)
    for i, n in enumerate(plan.nodes):
        if plan.num_inputs + i in output_index and n.activation != "identity":
            raise ExportError(f"node {n.key}: an output's int8 form is its sum, so it takes identity, "
                              f"not {n.activation!r} (--quantize int8)")
    input_scale = 1.0 / INT8_MAX
    scales = [input_scale] * plan.num_inputs  # by value-array index
    ranges = list(ranges)
    nodes = []
    for i, n in enumerate(plan.nodes):
        index = plan.num_inputs + i
        w_real = [w * n.response for w in n.weights]
        per_unit = [abs(w) * scales[s] for w, s in zip(w_real, n.sources)]
        acc_scale = max(per_unit, default=0.0) / INT8_MAX or input_scale  # a node with no inputs: any scale
        weights = tuple(int(round(w * scales[s] / acc_scale)) for w, s in zip(w_real, n.sources))
        bias = int(round(n.bias / acc_scale))
        lo = hi = n.bias
        for w, s in zip(w_real, n.sources):
            a, b = ranges[s]
            lo += min(w * a, w * b)
            hi += max(w * a, w * b)
        if n.activation == "relu":
            lo, hi = max(lo, 0.0), max(hi, 0.0)
        elif n.activation == "tanh":
            lo, hi = math.tanh(NEAT_TANH_SCALE * lo), math.tanh(NEAT_TANH_SCALE * hi)
        bound = max(abs(lo), abs(hi))
        total = abs(bias) + sum(abs(w) * INT8_MAX for w in weights)
        if total >= EXACT_FLOAT_INT:
            raise ExportError(f"node {n.key}: its int32 sum can reach {total}, beyond 2^24 (float32's exact integers)")
        output = index in output_index
        if n.activation == "tanh":  # requantised to the table's input, looked up at 1/127
            scale = 1.0 / INT8_MAX
            multiplier, shift = quantize_multiplier(acc_scale / TANH_INPUT_SCALE)
        else:
            scale = (bound / INT8_MAX) if bound > 0 else input_scale
            multiplier, shift = quantize_multiplier(acc_scale / scale)
        nodes.append(QuantNode(n.key, n.activation, output, n.sources, weights, bias, acc_scale,
                               multiplier, shift, scale))
        scales.append(scale)
        ranges.append((lo, hi))
    return QuantPlan(plan.num_inputs, plan.num_outputs, input_scale, tuple(nodes), plan.outputs)

