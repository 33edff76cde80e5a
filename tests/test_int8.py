"""snake-export --quantize int8: the C and the twin compute the same integers and bits, the
int8 network stays close to the float one, and what it cannot carry is refused on one line."""

import ctypes
import random
import subprocess

import numpy as np
import pytest

from conftest import ROOT, run_cli, targets
from exporting import CtrlState, bits, build_shared, export, genomes, load_twin, save
from snakeneat import SHIPPED_MODEL, contract
from snakeneat.export.plan import ExportError, NetPlan, NodePlan
from snakeneat.export.quantize import INT8_MAX, TANH_INPUT_SCALE, TANH_TABLE, input_ranges, quantize, quantize_multiplier
from snakeneat.neat_config import load_neat_config
from snakeneat.task import load_preset
from snakeneat.train.mlp_genome import MLP_CONFIG, mlp_config, mlp_genome
from snakeneat.train.neat_setup import CONFIGS_DIR

FIRMWARE = ROOT / "firmware"


class Goal(ctypes.Structure):
    _fields_ = [("bearing", ctypes.c_int16), ("distance_mm", ctypes.c_uint16), ("head_yaw", ctypes.c_int16)]


def relu_genome(tmp_path, seed):
    """A nav genome with relu hidden nodes (nav-relu.ini grows them), mutated to have some."""
    ini = CONFIGS_DIR / "nav-relu.ini"
    task = load_preset("nav-brisk")
    cfg = load_neat_config(ini, num_inputs=task.num_inputs)
    g = genomes(cfg, seed=seed, count=1)[0]
    for node in g.nodes.values():
        if node.key not in cfg.genome_config.output_keys:
            node.activation = "relu"
    return save(tmp_path, g, ini, f"relu{seed}.pkl", task=task.to_dict()), g


def tanh_mlp(tmp_path, seed, widths=(27, 16, 16, 2)):
    """A dense tanh MLP of the nav inputs, as a PPO policy is exported (train/mlp_genome.py)."""
    rng = np.random.default_rng(seed)
    layers = [(rng.normal(0, 1.5 / np.sqrt(a), (b, a)), rng.normal(0, 0.3, b)) for a, b in zip(widths, widths[1:])]
    g = mlp_genome(layers, mlp_config(27))
    return save(tmp_path, g, MLP_CONFIG, f"mlp{seed}.pkl", task=load_preset("nav-brisk").to_dict()), g


@pytest.mark.parametrize("kind, seed", [("relu", 6), ("relu", 12), ("tanh", 3)])  # 3 and 4 relu hidden nodes; 32 tanh
def test_int8_controller_c_equals_twin(tmp_path, kind, seed):
    path, g = (relu_genome if kind == "relu" else tanh_mlp)(tmp_path, seed)
    assert sum(n.activation == kind for n in g.nodes.values()) >= 3
    code, c = export(tmp_path, path, "--quantize", "int8", out_dir=f"q{seed}")
    assert code == 0 and "Evaluation is int8" in c.read_text()
    assert ("snake_tanh_q" in c.read_text()) == (kind == "tanh")  # the table only where a node needs it
    # a dense MLP's nodes read runs of the value array (27 inputs: a pass of four leaves 3): no source table
    assert ("snake_qsource" in c.read_text()) == (kind == "relu")
    assert "typedef int8_t snake_net_in_t;" in c.with_suffix(".h").read_text()
    lib = build_shared(c)
    module = load_twin(c.with_name("controller_twin.py"))
    twin = module.Controller()
    state = CtrlState()
    lib.snake_ctrl_init(ctypes.byref(state))
    rng = random.Random(seed)
    seen = set()
    for step in range(2000):
        scan = [rng.choice([rng.randrange(0, 6000), contract.LIDAR_NO_RETURN]) for _ in range(120)]
        goal = (rng.randrange(-31416, 31417), rng.choice([rng.randrange(0, 9000), contract.GOAL_BEYOND]),
                rng.randrange(-31416, 31417))
        q = (ctypes.c_int8 * 27)()
        lib.snake_ctrl_inputs((ctypes.c_uint16 * 120)(*scan), ctypes.byref(Goal(*goal)), q)
        expected_in = module.inputs_from_sensors(scan, goal)
        assert list(q) == expected_in and all(-127 <= v <= 127 for v in expected_in), step
        out = (ctypes.c_float * 2)()
        lib.snake_net_eval(q, out)
        assert bits(list(out)) == bits(module.net_eval(expected_in)), step
        servo = (ctypes.c_int16 * 8)()
        lib.snake_ctrl_step(ctypes.byref(state), (ctypes.c_uint16 * 120)(*scan), ctypes.c_int16(0),
                            ctypes.byref(Goal(*goal)), servo)
        assert list(servo) == twin.step(scan, 0, goal), step
        seen.add(tuple(expected_in[-3:]))
    assert len(seen) > 1000  # the goal inputs really moved


@pytest.mark.parametrize("model", [SHIPPED_MODEL, "models/ppo-robust-contact/best.json"])
def test_int8_network_is_close_to_the_float_one(model):
    """A controller's int8 network against its float32 network on random inputs: within 2% of
    the outputs' range (the error of rounding the inputs, the weights, each hidden value, and
    for the PPO policy's 128 tanh nodes their table's input)."""
    from snakeneat import genome_io
    from snakeneat.export.plan import build_plan
    from snakeneat.export.runtime import TableNet
    genome, cfg, *_ = genome_io.load_controller(ROOT / model)
    plan = build_plan(genome, cfg)
    qp = quantize(plan, input_ranges(27, "nav", 24))
    net = TableNet(plan)
    rng = np.random.default_rng(1)
    worst, span = 0.0, 0.0
    for _ in range(300):
        b = rng.uniform(-3.1, 3.1)
        x = np.concatenate([rng.uniform(0, 1, 24), [np.sin(b), np.cos(b)], rng.uniform(0, 1, 1)])
        xq = [int(round(v * INT8_MAX)) for v in x]
        want = net([v / INT8_MAX for v in xq])  # the float network on the same, quantised inputs
        got = _int8_reference(qp, xq)
        worst = max(worst, max(abs(a - b) for a, b in zip(got, want)))
        span = max(span, max(abs(v) for v in want))
    assert worst < 0.02 * span, (worst, span)


def _int8_reference(qp, xq):
    """The int8 plan in exact integers and float64 (the rounding of the requantisation aside)."""
    v = list(xq)
    acc_of = []
    for n in qp.nodes:
        acc = n.bias + sum(w * v[s] for w, s in zip(n.weights, n.sources))
        acc_of.append(acc)
        if n.activation == "tanh":
            y = max(-127, min(127, round(acc * n.acc_scale / TANH_INPUT_SCALE)))
            v.append(TANH_TABLE[y + INT8_MAX])
        else:
            y = round(acc * n.acc_scale / n.scale)
            v.append(max(n.low, min(127, y)))
    return [acc_of[i - qp.num_inputs] * qp.nodes[i - qp.num_inputs].acc_scale if i >= 0 else 0.0 for i in qp.outputs]


def test_tanh_table_is_neat_pythons_tanh_in_int8():
    """Entry q + 127 is neat-python's tanh(2.5 z) at z = q 1.6/127, at the scale 1/127: odd,
    rising, and 127 at the ends (tanh(4) = 0.99933)."""
    assert len(TANH_TABLE) == 255 and TANH_TABLE[0] == -127 and TANH_TABLE[127] == 0 and TANH_TABLE[-1] == 127
    assert all(TANH_TABLE[127 + q] == -TANH_TABLE[127 - q] for q in range(128))
    assert all(a <= b for a, b in zip(TANH_TABLE, TANH_TABLE[1:]))
    assert TANH_TABLE[127 + 40] == round(127 * np.tanh(2.5 * 40 * 1.6 / 127))


def test_quantize_multiplier_is_tflites():
    for m in (0.5, 0.75, 1.0, 1e-3, 3.9, 2 ** -20):
        q, shift = quantize_multiplier(m)
        assert 1 << 30 <= q < 1 << 31
        assert q * 2.0 ** (shift - 31) == pytest.approx(m, rel=1e-9)
    with pytest.raises(ExportError, match="positive"):
        quantize_multiplier(0.0)


def test_what_int8_cannot_carry_is_refused_on_one_line(tmp_path):
    from snakeneat.export.cli import main
    plan = NetPlan(2, 1, (NodePlan(0, "sigmoid", "sum", 0.0, 1.0, (0, 1), (1.0, 1.0)),), (2,))
    with pytest.raises(ExportError, match="node 0: activation 'sigmoid' has no int8 form"):
        quantize(plan, input_ranges(2, None))
    plan = NetPlan(2, 1, (NodePlan(0, "identity", "max", 0.0, 1.0, (0, 1), (1.0, 1.0)),), (2,))
    with pytest.raises(ExportError, match="aggregation 'max' has no int8 form"):
        quantize(plan, input_ranges(2, None))
    path, _ = relu_genome(tmp_path, 6)
    r = run_cli("snake-export", str(path), "--quantize", "int8", "--fold-affine", "-o", str(tmp_path / "x" / "controller.c"))
    assert r.returncode == 2 and r.stderr.strip().splitlines()[-1] == (
        "snake-export: error: --quantize int8 is table-driven: it does not go with --fold-affine")
    assert not (tmp_path / "x").exists()
    plan = NetPlan(2, 1, (NodePlan(0, "relu", "sum", 0.0, 1.0, (0, 1), (1.0, 1.0)),), (2,))
    with pytest.raises(ExportError, match="node 0: an output's int8 form is its sum, so it takes identity, not 'relu'"):
        quantize(plan, input_ranges(2, None))
    relu_out = tmp_path / "relu-out.pkl"
    _, g = relu_genome(tmp_path, 6)
    g.nodes[0].activation = "relu"  # an output node
    save(tmp_path, g, CONFIGS_DIR / "nav-relu.ini", relu_out.name, task=load_preset("nav-brisk").to_dict())
    assert main([str(relu_out), "--quantize", "int8", "-o", str(tmp_path / "y" / "controller.c")]) == 2
    assert not (tmp_path / "y").exists()


@pytest.mark.slow
@pytest.mark.parametrize("target", targets())
@pytest.mark.parametrize("kind", ["relu", "tanh"])
def test_int8_form_is_bit_exact_on_every_target(tmp_path, target, kind):
    """The shipped controller's int8 form (a relu node), and a tanh MLP's (the table)."""
    model = ROOT / SHIPPED_MODEL if kind == "relu" else tanh_mlp(tmp_path, 3)[0]
    code, c = export(tmp_path, model, "--quantize", "int8")
    assert code == 0
    r = subprocess.run(["make", "-C", str(FIRMWARE), "mcu-test", f"TARGET={target}", f"CTRL={c.parent}",
                        f"BUILD={tmp_path / 'build'}"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "parity: 48 of 48 steps bit-exact" in r.stdout
