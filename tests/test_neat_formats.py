"""Genomes from plain neat-python 2.0, outside this project's trainer: its own Population.run
on XOR, the winner pickled with a numpy fitness, and its network JSON
(neat.export.export_network_json). Both export; the C equals the twin to the bit and
neat-python's activate within float32 rounding."""

import json
import pickle
import random
import shutil

import neat
import numpy as np
import pytest
from neat.export import export_network_json

from conftest import ROOT
from exporting import bits, build_shared, c_net, export, load_twin
from snakeneat import genome_io

XOR_CONFIG = ROOT / "tests" / "data" / "xor-config.ini"
XOR = [((0.0, 0.0), 0.0), ((0.0, 1.0), 1.0), ((1.0, 0.0), 1.0), ((1.0, 1.0), 0.0)]


@pytest.fixture(scope="module")
def xor_winner(tmp_path_factory):
    """neat-python's XOR example, as a user runs it: fitness a numpy float64."""
    d = tmp_path_factory.mktemp("xor")
    config = neat.Config(neat.DefaultGenome, neat.DefaultReproduction, neat.DefaultSpeciesSet,
                         neat.DefaultStagnation, str(XOR_CONFIG))

    def eval_genomes(genomes, cfg):
        for _gid, g in genomes:
            net = neat.nn.FeedForwardNetwork.create(g, cfg)
            g.fitness = np.float64(4.0) - sum((net.activate(x)[0] - y) ** 2 for x, y in XOR)

    winner = neat.Population(config, seed=1).run(eval_genomes, 30)
    assert isinstance(winner.fitness, np.floating)
    (d / "winner.pkl").write_bytes(pickle.dumps(winner))
    net = neat.nn.FeedForwardNetwork.create(winner, config)
    export_network_json(net, filepath=str(d / "winner.json"), metadata={"fitness": float(winner.fitness)})
    return d, winner, config


def test_a_pickled_winner_with_a_numpy_fitness_loads(xor_winner):
    d, winner, _ = xor_winner
    genome = genome_io.load_controller(d / "winner.pkl", XOR_CONFIG)[0]
    assert type(genome.fitness) is float and genome.fitness == float(winner.fitness)
    assert genome_io.genome_to_dict(genome)["connections"] == genome_io.genome_to_dict(winner)["connections"]


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize("source", ["winner.pkl", "winner.json"])
def test_neat_python_files_export_bit_exact(xor_winner, tmp_path, source):
    d, winner, config = xor_winner
    extra = ["--config", str(XOR_CONFIG)] if source.endswith(".pkl") else []
    code, c = export(tmp_path, d / source, "--net-only", *extra)
    assert code == 0
    run_c = c_net(build_shared(c), 2, 1)
    twin = load_twin(c.with_name("controller_twin.py"))
    net = neat.nn.FeedForwardNetwork.create(winner, config)
    rng = random.Random(5)
    worst = 0.0
    for _ in range(2000):
        x = [rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0)]
        x32 = [float(np.float32(v)) for v in x]
        got = run_c(x32)
        assert bits(got) == bits(twin.net_eval(x32))
        want = net.activate(x32)[0]
        worst = max(worst, abs(got[0] - want) / max(1.0, abs(want)))
    assert worst < 1e-5  # float32 against neat-python's float64


def test_the_json_and_the_pickle_give_the_same_controller(xor_winner, tmp_path):
    d, *_ = xor_winner
    _, a = export(tmp_path, d / "winner.json", "--net-only", out_dir="a")
    _, b = export(tmp_path, d / "winner.pkl", "--net-only", "--config", str(XOR_CONFIG), out_dir="b")
    body = [line for line in a.read_text().splitlines() if "sha256" not in line and "command" not in line]
    assert body == [line for line in b.read_text().splitlines() if "sha256" not in line and "command" not in line]


@pytest.mark.parametrize("change, message", [
    (lambda doc: doc.update(network_type="recurrent"), "reads feed-forward networks (neat.nn.FeedForwardNetwork) only"),
    (lambda doc: doc.update(format_version="2.0"), "reads format 1.0"),
    (lambda doc: doc["nodes"][0]["activation"].update(name="swish", custom=True), "custom activation 'swish'"),
])
def test_other_network_json_is_refused_in_one_line(xor_winner, tmp_path, capsys, change, message):
    d, *_ = xor_winner
    doc = json.loads((d / "winner.json").read_text())
    change(doc)
    path = tmp_path / "net.json"
    path.write_text(json.dumps(doc))
    code, c = export(tmp_path, path, "--net-only")
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0] and not c.exists()


class _ObjectScalar:
    """Pickles as numpy's scalar constructor with an object dtype, as a crafted file could."""

    def __reduce__(self):
        from numpy._core.multiarray import scalar
        return scalar, (np.dtype("O"), b"\0" * 8)


def test_a_numpy_value_that_is_not_a_number_is_refused(tmp_path):
    """Numeric numpy scalars are data; an object-dtype one could carry anything."""
    g = neat.DefaultGenome(1)
    g.fitness = _ObjectScalar()
    path = tmp_path / "g.pkl"
    path.write_bytes(pickle.dumps(g))
    with pytest.raises(genome_io.GenomeFileError, match="refusing to unpickle a numpy object value"):
        genome_io.load_controller(path, XOR_CONFIG)


def test_an_atomic_write_leaves_the_mode_a_plain_write_gives(tmp_path):
    """mkstemp's temp file is 0600: renamed over as it is, every result would be its owner's only."""
    plain = tmp_path / "plain"
    plain.write_text("x")
    genome_io.write_atomic(tmp_path / "atomic", "x")
    assert (tmp_path / "atomic").stat().st_mode == plain.stat().st_mode
    assert sorted(p.name for p in tmp_path.iterdir()) == ["atomic", "plain"]  # no temp file left
