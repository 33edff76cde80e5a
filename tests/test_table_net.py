"""The trainer's network for genomes with nonlinear nodes (``export.runtime.TableNet``): the
table-driven twin's arithmetic, so equal to the exported twin bit for bit, and within float32
rounding of neat-python's float64 ``activate`` on random genomes of every activation and
aggregation the exporter knows.

Tolerance: |table - activate| <= 1e-4 relative, 1e-3 absolute: float32 rounding through a
few nodes of saturating activations (exp, sigmoid) on inputs in [0, 1).
"""

import neat
import numpy as np

from exporting import config_file, export, genomes, load_twin, save
from snakeneat.export.plan import build_plan
from snakeneat.export.runtime import TableNet
from snakeneat.neat_config import load_neat_config


def test_table_net_matches_activate_and_equals_the_exported_twin(tmp_path):
    ini = config_file(tmp_path, everything=True)
    config = load_neat_config(ini)
    rng = np.random.default_rng(1)
    for k, g in enumerate(genomes(config, seed=4, count=3, every_function=True)):
        plan = build_plan(g, config)
        assert not plan.affine
        table = TableNet(plan)
        code, c = export(tmp_path, save(tmp_path, g, ini, f"g{k}.pkl"), "--net-only", out_dir=f"g{k}")
        assert code == 0
        twin = load_twin(c.with_name("controller_twin.py"))
        net = neat.nn.FeedForwardNetwork.create(g, config)
        for _ in range(5):
            x = [float(v) for v in rng.random(120).astype(np.float32)]
            got = table(x)
            assert got == twin.net_eval(x)  # the same floats, so the same bits
            ref = net.activate(x)
            assert np.allclose(got, ref, rtol=1e-4, atol=1e-3), (k, got, ref)
