"""Helpers for the exporter tests: genomes of every kind, exports, gcc builds, ctypes."""

import ctypes
import importlib.util
import pickle
import random
import subprocess
from pathlib import Path

import neat
from neat.innovation import InnovationTracker

from snakeneat import contract, genome_io
from snakeneat.export.plan import ACTIVATIONS, AGGREGATIONS
from snakeneat.neat_config import load_neat_config
from snakeneat.train.neat_setup import PAPER_CONFIG

CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wdouble-promotion", "-Wconversion", "-Wshadow",
          "-ffp-contract=off"]


def config_file(tmp: Path, inputs=120, outputs=2, everything=False) -> Path:
    text = PAPER_CONFIG.read_text()
    text = text.replace("num_inputs              = 120", f"num_inputs              = {inputs}")
    text = text.replace("num_outputs             = 2", f"num_outputs             = {outputs}")
    if everything:
        text = text.replace("activation_options      = identity", "activation_options      = " + " ".join(ACTIVATIONS))
        text = text.replace("aggregation_options     = sum", "aggregation_options     = " + " ".join(AGGREGATIONS))
        text = text.replace("num_hidden              = 40", "num_hidden              = 30")
    path = tmp / f"neat-{inputs}-{outputs}-{int(everything)}.ini"
    path.write_text(text)
    return path


def genomes(config, seed: int, count: int, every_function=False, keep_connections=None):
    """Seeded genomes, mutated; with every_function, activations and aggregations assigned
    round-robin so every one of them is on some node; keep_connections thins the genome.
    Only ``count`` genomes are built (a Population would build pop_size of them, 100 of
    5,000 connections each for the paper's config)."""
    random.seed(seed)
    rng = random.Random(seed)
    gc = config.genome_config
    if gc.innovation_tracker is None:  # neat's reproduction sets it; mutation needs one
        gc.innovation_tracker = InnovationTracker()
    out = []
    for i in range(count):
        g = neat.DefaultGenome(i + 1)
        g.configure_new(gc)
        for _ in range(10):
            g.mutate(config.genome_config)
        if every_function:
            for j, node in enumerate(sorted(g.nodes.values(), key=lambda n: n.key)):
                node.activation = ACTIVATIONS[(i + j) % len(ACTIVATIONS)]
                node.aggregation = AGGREGATIONS[(i + 2 * j) % len(AGGREGATIONS)]
        if keep_connections is not None:
            keys = sorted(g.connections)
            rng.shuffle(keys)
            for k in keys[keep_connections:]:
                del g.connections[k]
        g.fitness = 1.0
        out.append(g)
    return out


def save(tmp: Path, genome, ini: Path, name="g.pkl", task=None) -> Path:
    rec = genome_io.controller_record(genome, ini.read_text(), task, "paper")
    path = tmp / name
    path.write_bytes(pickle.dumps(rec))
    return path


def export(tmp: Path, genome_file: Path, *extra: str, out_dir: str = "out"):
    from snakeneat.export.cli import main
    c = tmp / out_dir / "controller.c"
    code = main([str(genome_file), "-o", str(c), *extra])
    return code, c


def build_shared(c: Path, opt="-O2") -> ctypes.CDLL:
    lib = c.with_name(f"{c.stem}{opt}.so")
    subprocess.run(["gcc", *CFLAGS, opt, "-shared", "-fPIC", "-o", str(lib), str(c)], check=True,
                   capture_output=True, text=True)
    return ctypes.CDLL(str(lib))


def load_twin(path: Path):
    spec = importlib.util.spec_from_file_location(f"twin_{abs(hash(str(path)))}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class CtrlState(ctypes.Structure):
    """snake_ctrl_t; ``offset`` exists only with gait offset_joints = travel (room to spare otherwise)."""
    _fields_ = [("theta", ctypes.c_float), ("omega", ctypes.c_float), ("phi0", ctypes.c_float),
                ("offset", ctypes.c_float * contract.NUM_JOINTS)]


def c_net(lib, n_in, n_out):
    fn = lib.snake_net_eval

    def run(x):
        a = (ctypes.c_float * n_in)(*x)
        b = (ctypes.c_float * n_out)()
        fn(a, b)
        return list(b)
    return run


def bits(xs):
    import struct
    return [struct.pack("<f", x) for x in xs]


def load_paper_config():
    return load_neat_config(PAPER_CONFIG)
