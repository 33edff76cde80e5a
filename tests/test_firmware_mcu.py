"""Every target's image under QEMU: parity bit for bit (the M4F with an FPU; the M3, the M0 and
the RV32 in soft float), and the M4F's size and instruction budgets.

Skipped, with the install command, where a target's toolchain or QEMU is missing; CI installs
them (.ci/run).
"""

import json
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT, builds_in_firmware_tree, needs_arm, targets
from snakeneat import SHIPPED_MODEL

pytestmark = [pytest.mark.slow, builds_in_firmware_tree]  # over a few seconds: not in the fast tier (-m 'not slow')

FIRMWARE = ROOT / "firmware"


@pytest.mark.parametrize("target", targets())
def test_mcu_test_runs_the_parity_vectors_bit_exact(target):
    r = subprocess.run(["make", "-C", str(FIRMWARE), "mcu-test", f"TARGET={target}"], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "parity: 48 of 48 steps bit-exact" in r.stdout


def test_every_target_refuses_float_contraction_and_names_a_bad_target():
    for target in ("m3", "m0", "rv32", "rv32f"):
        r = subprocess.run(["make", "-C", str(FIRMWARE), "-n", "mcu", f"TARGET={target}",
                            "WARN=-std=gnu99 -ffp-contract=fast"], capture_output=True, text=True)
        assert r.returncode != 0 and "float contraction" in r.stderr, target
    r = subprocess.run(["make", "-C", str(FIRMWARE), "-n", "mcu", "TARGET=m7"], capture_output=True, text=True)
    assert r.returncode != 0 and "TARGET=m7 is not one of m4f m3 m0 rv32 rv32f" in r.stderr


@pytest.fixture(scope="module")
def measured():
    from snakeneat.bench import mcu
    return mcu.run(ROOT / SHIPPED_MODEL, log=lambda s: None)


@needs_arm
@pytest.mark.parametrize("mode", ["table", "fold_affine"])
def test_within_budget(measured, mode):
    budget = json.loads((FIRMWARE / "budgets.json").read_text())[mode]
    got = measured[mode]
    assert got["parity_exit_code"] == 0
    assert got["flash_bytes"] <= budget["flash_bytes"], got
    assert got["ram_bytes"] <= budget["ram_bytes"], got
    for key in ("network", "controller_step", "scan_through_core"):
        assert got["instructions"][key] <= budget[key], (key, got["instructions"])
    assert got["instructions"]["network"] > 0 and got["flash_bytes"] > 1000  # the measurement measured something
    if mode == "fold_affine":  # issue 14: at most 4 instructions a multiply-add (deterministic: a hard bound)
        assert got["instructions_per_connection"] <= 4.0, got


def test_committed_sources_equal_a_fresh_generation(tmp_path):
    """generated/ is what `make -C firmware generate` writes, byte for byte."""
    import sys

    from snakeneat.export.bus_codec import generate_codec
    for name, text in generate_codec().items():
        assert (FIRMWARE / "generated" / name).read_text() == text, name
    # the same command line as the make target, from a folder laid out like the repository
    makefile = (FIRMWARE / "Makefile").read_text()
    assert f"MODEL ?= ../{SHIPPED_MODEL}\n" in makefile  # make generate exports the shipped controller
    (tmp_path / "models").mkdir()
    model_dir = Path(SHIPPED_MODEL).parent.name
    (tmp_path / "models" / model_dir).symlink_to(ROOT / "models" / model_dir)
    fw = tmp_path / "firmware"
    fw.mkdir()
    assert "--fold-when-affine -o generated/controller.c" in makefile
    r = subprocess.run([sys.executable, "-m", "snakeneat.export.cli", f"../{SHIPPED_MODEL}", "--fold-when-affine",
                        "-o", "generated/controller.c"],
                       cwd=fw, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for name in ("controller.c", "controller.h", "controller_twin.py"):
        assert (fw / "generated" / name).read_bytes() == (FIRMWARE / "generated" / name).read_bytes(), name


@needs_arm
def test_peer_table_measures_emlearn_on_the_same_qemu():
    """snake-bench mcu --peers: emlearn's eml_net of the same folded network, side by side with
    ours in one image: it runs without error, nearly the same outputs, and more instructions."""
    from snakeneat.bench import mcu, peers
    emlearn, onnx2c = peers.run(mcu.folded_form_model(ROOT / SHIPPED_MODEL), log=lambda s: None)
    assert emlearn["name"].startswith("emlearn") and emlearn["instructions"] > 100
    assert emlearn["max_abs_output_deviation"] < 1e-4  # six printed digits of each weight, the bias added last
    assert emlearn["ours"]["instructions_per_connection"] <= 4.0
    assert emlearn["ratio_peer_over_ours_instructions"] > 1.0
    assert onnx2c["name"] == "onnx2c" and (onnx2c["available"] or "not in" in onnx2c["why"])


@needs_arm
def test_table_form_of_a_paper_size_network_is_bit_exact_at_4_per_connection(measured):
    """issue 14: models/paper in the table-driven form (1,216 connections over 27 nodes, each
    node's list padded to a multiple of four), as snake-bench mcu measures it beside the
    shipped controller, runs the assembly kernel on the target: the twin's bits on every
    parity vector, at most 4 instructions a connection (a hard bound: instruction counts are
    deterministic)."""
    got = measured["table_paper_size"]
    assert got["parity_exit_code"] == 0 and got["parity"] == "parity: 48 of 48 steps bit-exact", got["parity"]
    assert got["connections_evaluated"] == 1216
    assert got["instructions_per_connection"] <= 4.0, got["instructions"]


@pytest.mark.parametrize("target", targets())
def test_every_activation_and_aggregation_on_the_target(tmp_path, target):
    """A controller whose genome carries every activation and aggregation, table form, on each
    target: the kernel's padding next to the loops of max, min, product, median and the rest,
    and the float32 exp, tanh, sin and log of f32math in soft float."""
    from exporting import config_file, export, genomes, save
    from snakeneat.bench import mcu
    from snakeneat.export.plan import ACTIVATIONS, AGGREGATIONS, build_plan
    from snakeneat.neat_config import load_neat_config
    ini = config_file(tmp_path, everything=True)
    cfg = load_neat_config(ini, controller_shape=False)
    seen_acts, seen_aggs = set(), set()
    for k, g in enumerate(genomes(cfg, seed=5, count=3, every_function=True)):
        plan = build_plan(g, cfg)
        seen_acts |= {n.activation for n in plan.nodes}
        seen_aggs |= {n.aggregation for n in plan.nodes}
        code, c = export(tmp_path, save(tmp_path, g, ini, f"g{k}.pkl"), out_dir=f"o{k}")
        assert code == 0
        mcu.build(c.parent, tmp_path / f"b{k}", target)
        r = subprocess.run([*mcu.qemu_command(target), "-kernel", str(tmp_path / f"b{k}" / target / "snake_mcu.elf")],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0 and "parity: 48 of 48 steps bit-exact" in r.stdout, (k, r.stdout[-400:])
    assert seen_acts == set(ACTIVATIONS) and seen_aggs == set(AGGREGATIONS)


@pytest.mark.parametrize("target", targets())
def test_a_dense_mlp_runs_in_runs_bit_exact_on_the_target(tmp_path, target):
    """A dense MLP (a PPO policy's shape, train/mlp_genome.py) exports in the run form: no
    source table, a node names its first source, and on the M4F the kernel takes four
    values and four weights in two loads; counts that are not a multiple of four (27, 10)
    take the C remainder loop. The twin's bits on every parity vector; on the M4F 4 bytes a
    weight and the instruction count it had when the form came (hard bounds: both are
    deterministic)."""
    import numpy as np

    from snakeneat import genome_io
    from snakeneat import task as task_mod
    from snakeneat.bench import mcu
    from snakeneat.train.mlp_genome import MLP_CONFIG, mlp_config, mlp_genome
    rng = np.random.default_rng(8)
    widths = (27, 10, 16, 2)
    layers = [(rng.normal(0, 1.5 / np.sqrt(a), (b, a)), rng.normal(0, 0.3, b)) for a, b in zip(widths, widths[1:])]
    genome_io.save_controller(tmp_path, mlp_genome(layers, mlp_config(27)), MLP_CONFIG.read_text(),
                              task_mod.load_preset("nav-brisk").to_dict(), "paper")
    from exporting import export
    code, c = export(tmp_path, tmp_path / "best.pkl")
    assert code == 0
    text = c.read_text()
    assert "table-driven in runs" in text.split("*/", 1)[0] and "snake_source" not in text
    if target != "m4f":
        mcu.build(c.parent, tmp_path / "b", target)
        r = subprocess.run([*mcu.qemu_command(target), "-kernel", str(tmp_path / "b" / target / "snake_mcu.elf")],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0 and "parity: 48 of 48 steps bit-exact" in r.stdout, r.stdout[-400:]
        return
    got = mcu.measure(tmp_path / "best.pkl", fold=False, log=lambda s: None)
    assert got["parity_exit_code"] == 0 and got["parity"] == "parity: 48 of 48 steps bit-exact", got["parity"]
    assert got["connections_evaluated"] == 27 * 10 + 10 * 16 + 16 * 2
    nodes = widths[1] + widths[2] + widths[3]
    # 4 bytes a weight, 16 a node record, and the kernel's code (the pointer form's 8 bytes a
    # padded slot would be about 5,000 here)
    assert got["by_part"]["network"]["flash"] <= 4 * got["connections_evaluated"] + 16 * nodes + 600, got["by_part"]
    assert got["instructions"]["network"] <= 4100, got["instructions"]  # 3,978 at the run form's commit; deterministic
