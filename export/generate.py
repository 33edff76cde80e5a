"""Render the C source, its header and the Python twin from a plan: pure, byte-reproducible.

``generate(...)`` returns ``{filename: text}``; only the command line writes files.
"""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import jinja2

from snakeneat import __version__, contract
from snakeneat import task as task_mod
from snakeneat.export import ops
from snakeneat.export.plan import (
    ACTIVATIONS,
    AGGREGATIONS,
    AffinePlan,
    NetPlan,
    check_functions,
    fold_affine,
)
from snakeneat.export.quantize import INT8_MAX, TANH_TABLE, input_ranges, quantize


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def c_float(x: float) -> str:
    """A C float literal that round-trips float32: 9 significant digits and an f."""
    s = "%.9g" % f32(x)
    if not any(ch in s for ch in ".en"):
        s += ".0"
    return s + "f"


def py_float(x: float) -> str:
    s = "%.9g" % f32(x)
    return s if any(ch in s for ch in ".en") else s + ".0"


def _split(x: float, bits: int) -> float:
    """x rounded to ``bits`` significant bits: products with small integers stay exact."""
    e = math.frexp(x)[1]
    q = 2.0 ** (e - bits)
    return round(x / q) * q


_PIO2_1 = _split(math.pi / 2, 12)
_PIO2_2 = _split(math.pi / 2 - _PIO2_1, 12)

# The float32 constants of the math functions, one definition for the C and the twin.
MATH_CONSTANTS = {
    "LOG2E": 1 / math.log(2), "LN2_HI": 0.693145752, "LN2_LO": 1.42860677e-06,
    "E7": 1 / 5040, "E6": 1 / 720, "E5": 1 / 120, "E4": 1 / 24, "E3": 1 / 6,
    "T9": 62 / 2835, "T7": -17 / 315, "T5": 2 / 15, "T3": -1 / 3,
    "TWO_OVER_PI": 2 / math.pi, "PIO2_1": _PIO2_1, "PIO2_2": _PIO2_2, "PIO2_3": math.pi / 2 - _PIO2_1 - _PIO2_2,
    "S9": 1 / 362880, "S7": -1 / 5040, "S5": 1 / 120, "S3": -1 / 6,
    "C8": 1 / 40320, "C6": -1 / 720, "C4": 1 / 24,
    "FLT_MAX": 3.4028234663852886e38, "SQRT2": math.sqrt(2),
    "L9": 1 / 9, "L7": 1 / 7, "L5": 1 / 5, "L3": 1 / 3,
    # constants of the activations (ops.py)
    "3_4": 3.4, "0_005": 0.005, "SELU_L": 1.0507009873554805, "SELU_LA": 1.0507009873554805 * 1.6732632423543772,
    "0_2": 0.2, "1E_7": 1e-07,
}

_ENV = jinja2.Environment(
    loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
    undefined=jinja2.StrictUndefined, keep_trailing_newline=True, trim_blocks=False, lstrip_blocks=False,
)


def _rows(items: list[str], per_line: int) -> list[str]:
    return [", ".join(items[i:i + per_line]) + "," for i in range(0, len(items), per_line)]


def _math_needed(plan: NetPlan, net_only: bool) -> set[str]:
    need: set[str] = set()
    for n in plan.nodes:
        need |= ops.MATH.get(n.activation, set())
    if not net_only:
        need |= {"exp", "tanh", "sin"}
    return need


def _runs(nodes) -> bool:
    """Every node's sources one ascending run of the value array, as a dense MLP's are
    (train/mlp_genome.py): the C then names a node's first source and needs no source table."""
    return all(list(n.sources) == list(range(n.sources[0], n.sources[0] + len(n.sources))) for n in nodes if n.sources)


def _quant_context(plan: NetPlan, task: dict | None, net_only: bool) -> dict:
    """What the templates write of the int8 form of ``plan``."""
    resolved = task_mod.from_dict(task, "the export's task") if task is not None else None
    nav = resolved is not None and resolved.inputs.set == "nav"
    ranges = input_ranges(plan.num_inputs, resolved.inputs.set if resolved else None,
                          resolved.inputs.sectors if nav and resolved else 0)
    qp = quantize(plan, ranges)
    rows, first = [], 0
    for n in qp.nodes:
        rows.append({"key": n.key, "first": first, "count": len(n.sources), "src": n.sources[0] if n.sources else 0,
                     "bias": n.bias, "multiplier": n.multiplier, "shift": n.shift, "low": n.low,
                     "tanh": int(n.activation == "tanh")})
        first += len(n.sources)
    sources = [str(s) for n in qp.nodes for s in n.sources]
    weights = [str(w) for n in qp.nodes for w in n.weights]
    out = {"qnodes": rows, "qruns": _runs(qp.nodes) and bool(sources),
           "qsources": _rows([f"{s}u" for s in sources], 16), "qweights": _rows(weights, 16),
           "qsources_py": _rows(sources, 16), "qweights_py": _rows(weights, 16),
           "qsource_type": "uint8_t" if plan.num_inputs + len(plan.nodes) <= 256 else "uint16_t",
           "tanh_table": _rows([str(v) for v in TANH_TABLE], 16) if any(n.activation == "tanh" for n in qp.nodes) else [],
           "output_node": ", ".join(str(i - plan.num_inputs if i >= 0 else -1) for i in plan.outputs),
           "acc_scales": ", ".join(c_float(n.acc_scale) for n in qp.nodes),
           "acc_scales_py": ", ".join(py_float(n.acc_scale) for n in qp.nodes)}
    if not net_only and resolved is not None:
        prox_mm = resolved.inputs.sector_range_mm if nav else resolved.lidar.max_range_mm
        out["q_proximity"] = round(INT8_MAX * 65536 / prox_mm)
        if nav:
            out["q_goal"] = round(INT8_MAX * 65536 / resolved.inputs.goal_range_mm)
    return out


def generate(plan: NetPlan, *, c_name: str, header_name: str, twin_name: str, provenance: list[str],
             task: dict | None, net_only: bool, folded: bool, quantized: bool = False) -> dict[str, str]:
    """The three files for ``plan``. ``task`` (the training config) is required unless net_only;
    ``quantized``: the int8 form (export/quantize.py) instead of float32."""
    if quantized and folded:
        raise ValueError("the int8 form is table-driven: it is not also folded")
    for n in plan.nodes:  # a plan made by hand meets the same check as build_plan's
        check_functions(n.key, n.activation, n.aggregation)
    acts = [a for a in ACTIVATIONS if any(n.activation == a for n in plan.nodes)] or ["identity"]
    aggs = [a for a in AGGREGATIONS if any(n.aggregation == a for n in plan.nodes)] or ["sum"]
    float_net = not (folded or quantized)
    math_needed = _math_needed(plan, net_only) if float_net else ({"exp", "tanh", "sin"} if not net_only else set())
    # the C's connection slots: each node's connections, padded to a multiple of four with
    # zero weights on a zero source (controller.c.j2, snake_dot); in the run form (every
    # node's sources one ascending run of the value array, as a dense MLP's are) no source
    # table and no padding: a node names its first source (snake_dot_run)
    runs = float_net and all(a in ops.AGG_WEIGHTED_SUM for a in aggs) and bool(plan.connections) and _runs(plan.nodes)
    nodes: list[dict] = []
    sources: list[str] = []
    weights: list[str] = []
    conn_first = 0
    for n in plan.nodes:
        quads = -(-len(n.sources) // 4)
        pad = 0 if runs else 4 * quads - len(n.sources)
        nodes.append({
            "key": n.key, "activation": n.activation, "aggregation": n.aggregation,
            "act_index": acts.index(n.activation), "agg_index": aggs.index(n.aggregation),
            "bias": c_float(n.bias), "response": c_float(n.response),
            "bias_py": py_float(n.bias), "response_py": py_float(n.response),
            "first": len(weights), "count": len(n.sources), "quads": quads, "conn_first": conn_first,
            "src": n.sources[0] if n.sources else 0,
        })
        conn_first += len(n.sources)
        if not runs:
            sources += [f"&snake_v[{s}]" for s in n.sources] + ["&snake_zero"] * pad
        weights += [c_float(w) for w in n.weights] + [c_float(0.0)] * pad
    guard = "SNAKE_" + "".join(ch if ch.isalnum() else "_" for ch in header_name.upper())
    ctx = {
        "version": __version__, "c_name": c_name, "header_name": header_name, "twin_name": twin_name,
        "provenance": "\n".join(" * " + line for line in provenance),
        "provenance_py": "\n".join(provenance),
        "plan": plan, "nodes": nodes, "connections": plan.connections, "net_only": net_only, "folded": folded,
        "activations": acts, "aggregations": aggs, "math": math_needed,
        "act_code": ops.ACT_C, "agg_code": ops.AGG_C, "act_py": ops.ACT_PY, "agg_py": ops.AGG_PY,
        "runs": runs, "slots": len(weights), "sources": _rows(sources, 8), "weights": _rows(weights, 6),
        "zero_source": "&snake_zero" in sources,  # some node's slots padded (none if all fill their quads)
        "sources_py": _rows([str(s) for n in plan.nodes for s in n.sources], 16),
        "weights_py": _rows([py_float(w) for n in plan.nodes for w in n.weights], 8),
        "output_index": ", ".join(str(i) for i in plan.outputs),
        "agg_needs_x": any(a in aggs for a in ("max", "min", "maxabs", "median")),
        "agg_needs_loop": any(a not in ops.AGG_WEIGHTED_SUM for a in aggs),
        "agg_weighted_sum": any(a in ops.AGG_WEIGHTED_SUM for a in aggs),
        "median_max": max([len(n.sources) for n in plan.nodes if n.aggregation == "median"] or [1]),
        "c": {k: c_float(v) for k, v in MATH_CONSTANTS.items()},
        "guard": guard, "joints": contract.NUM_JOINTS, "servo_limit": contract.SERVO_LIMIT_COUNTS,
        "stride": contract.LIDAR_USED_STRIDE, "rays": contract.LIDAR_RAYS, "rays_used": contract.LIDAR_USED_RAYS,
    }
    ctx["quantized"] = quantized
    constants = dict(MATH_CONSTANTS)
    if quantized:
        ctx.update(_quant_context(plan, task, net_only))
    if folded:
        fp: AffinePlan = fold_affine(plan)
        # input-major (A transposed): one input's weights to every output side by side, so
        # the C loads each input once for all outputs
        ctx["fold_rows"] = [", ".join(c_float(fp.A[j][i]) for j in range(fp.num_outputs)) for i in range(fp.num_inputs)]
        ctx["fold_c"] = ", ".join(c_float(c) for c in fp.c)
        ctx["fold_rows_py"] = [", ".join(py_float(a) for a in row) for row in fp.A]
        ctx["fold_c_py"] = ", ".join(py_float(c) for c in fp.c)
    if not net_only:
        if task is None:
            raise ValueError("a controller export needs the training task config")
        g, m, h, ph = task["gait"], task["mapping"], task["head_angle"], task["physics"]
        resolved = task_mod.from_dict(task, "the export's task")
        inputs = resolved.inputs
        nav = inputs.set == "nav"
        # a proximity is 1 - min(mm, range) / range: the LiDAR's range, or a nav sector's
        prox_mm = inputs.sector_range_mm if nav else resolved.lidar.max_range_mm
        ctrl = {
            "INPUT_SCALE": float(contract.input_scale(prox_mm)), "MAP_A": m["a"], "MAP_B": m["b"], "MAP_TAU": m["tau"],
            "HEADING_LSB": contract.HEADING_LSB_RAD, "HEAD_MAX": math.radians(h["max_deg"]),
            "HEAD_OVERRIDE": h["override_phi0"], "ALPHA": g["alpha_rad"], "DT": ph["control_period_s"],
            "TWO_PI": 2 * math.pi, "OFFSET_SCALE": g["offset_scale"], "SERVO_PER_RAD": 1 / contract.SERVO_LSB_RAD,
        }
        head_rule = h["max_deg"] < 180.0  # 180 degrees: the rule is off
        slew = m.get("phi0_slew", 0.0) > 0.0
        if nav:
            goal_mm = inputs.goal_range_mm
            ctrl.update({"YAW_TO_RAYS": contract.HEADING_LSB_RAD / (contract.LIDAR_STEP_RAD * contract.LIDAR_USED_STRIDE),
                         "HALF_PI": math.pi / 2, "GOAL_SCALE": 1.0 / goal_mm})
            ctx.update({"sectors": inputs.sectors, "rays_per_sector": contract.LIDAR_USED_RAYS // inputs.sectors,
                        "goal_range_mm": goal_mm})
        if slew:
            ctrl["PHI0_SLEW"] = m["phi0_slew"]
        if g["offset_joints"] == "travel":  # the wave moves omega * dt / delta joints a step
            ctrl["TRAVEL_GAIN"] = ph["control_period_s"] / g["delta_rad"]
        ctx.update({"nav": nav, "head_rule": head_rule, "slew": slew, "input_set": inputs.set,
                    "task_json_py": repr(json.dumps(task, sort_keys=True))})
        constants.update(ctrl)
        phases = [i * g["delta_rad"] for i in range(contract.NUM_JOINTS)]
        ctx.update({
            "task_name": f"alpha {g['alpha_rad']}, delta {g['delta_rad']:.6g}, phi0 on {g['offset_joints']}",
            "proximity_range_mm": prox_mm, "head_max_deg": h["max_deg"], "offset_all": g["offset_joints"] == "all",
            "offset_travel": g["offset_joints"] == "travel",
            "dt_ms": "%.1f" % (1000 * ph["control_period_s"]),
            "joint_phase": ", ".join(c_float(x) for x in phases), "joint_phase_py": ", ".join(py_float(x) for x in phases) + ",",
            **{k.lower(): ("(" + c_float(v) + ")" if f32(v) < 0 else c_float(v)) for k, v in ctrl.items()},
        })
    ctx["constants"] = [("_F_" + k, py_float(v)) for k, v in constants.items()]
    header = _ENV.get_template("controller.h.j2").render(ctx)
    source = _ENV.get_template("controller.c.j2").render(ctx)
    twin = _ENV.get_template("controller_twin.py.j2").render(ctx)
    return {c_name: source, header_name: header, twin_name: twin}
