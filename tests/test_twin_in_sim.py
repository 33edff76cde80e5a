"""An exported twin in the simulator: the training controller is the export bit for bit (an
affine genome folded, one with nonlinear nodes table-driven); an affine genome's table-driven
export commands the same as its folded one to within one servo count (1e-4 rad)."""

import json

import pytest

from conftest import run_cli
from exporting import config_file, export, genomes, save
from snakeneat import task as task_mod
from snakeneat.export.twin_loader import TwinController
from snakeneat.neat_config import load_neat_config
from snakeneat.train.neat_controller import NeatController
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode

pytestmark = pytest.mark.slow  # over a few seconds: not in the fast tier (-m 'not slow')


def _export(tmp_path, task):
    ini = config_file(tmp_path)
    cfg = load_neat_config(ini)
    g = genomes(cfg, seed=5, count=1)[0]
    code, c = export(tmp_path, save(tmp_path, g, ini, task=task.to_dict()))
    assert code == 0
    return g, cfg, c.with_name("controller_twin.py")


@pytest.mark.parametrize("nonlinear", [False, True], ids=["affine-folded", "nonlinear-table"])
def test_training_controller_is_the_export_bit_for_bit(tmp_path, nonlinear):
    """What snake-train evaluates is what the export puts on the chip: an affine genome as
    snake-export --fold-affine writes it, one with every activation and aggregation as the
    table-driven C computes it."""
    task = task_mod.load_preset("steer")
    ini = config_file(tmp_path, everything=nonlinear)
    cfg = load_neat_config(ini)
    g = genomes(cfg, seed=6 if nonlinear else 5, count=1, every_function=nonlinear)[0]
    code, c = export(tmp_path, save(tmp_path, g, ini, task=task.to_dict()), *(() if nonlinear else ("--fold-affine",)))
    assert code == 0
    env = SnakeEnv("paper", task)
    trained = run_episode(env, NeatController(g, cfg, task))[0]
    twin = run_episode(env, TwinController(c.with_name("controller_twin.py")))[0]
    env.close()
    assert {k: v for k, v in trained.items() if k != "controller"} == {k: v for k, v in twin.items() if k != "controller"}
    assert trained["steps"] > 20


def test_unfolded_twin_within_one_count_along_a_trajectory(tmp_path):
    """The table-driven export sums in neat-python's order, the folded one in input order:
    along one trajectory their commands differ by at most one servo count (1e-4 rad)."""
    task = task_mod.load_preset("steer")
    g, cfg, twin_path = _export(tmp_path, task)
    env = SnakeEnv("paper", task)
    trained, table = NeatController(g, cfg, task), TwinController(twin_path)
    obs, _ = env.reset()
    worst = 0
    for _ in range(200):
        ours = trained.step_counts(obs["scan_mm"], int(obs["heading"][0]))
        theirs = table.step_counts(obs["scan_mm"], int(obs["heading"][0]))
        worst = max(worst, max(abs(a - b) for a, b in zip(ours, theirs)))
        obs, _r, term, trunc, _info = env.step_servo_counts(ours)
        if term or trunc:
            break
    env.close()
    assert worst <= 1


def test_snake_eval_runs_a_twin(tmp_path):
    _g, _cfg, twin_path = _export(tmp_path, task_mod.load_preset("paper"))
    r = run_cli("snake-eval", "--controller", f"twin:{twin_path}", "--json", "--plot", str(tmp_path / "t.png"))
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    assert m["controller"] == "twin" and m["steps"] > 0
    bad = run_cli("snake-eval", "--controller", f"twin:{tmp_path}/none.py")
    assert bad.returncode == 2 and "no such twin" in bad.stderr
