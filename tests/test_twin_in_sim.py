"""An exported twin in the simulator: it runs as a controller, and along one trajectory it
commands what the training controller commands, to one servo count (1e-4 rad)."""

import json

from conftest import run_cli
from exporting import config_file, export, genomes, save
from snakeneat import contract
from snakeneat.export.twin_loader import TwinController
from snakeneat.train import config as task_mod
from snakeneat.train.env import SnakeEnv
from snakeneat.train.gait import Serpenoid, head_angle_rule
from snakeneat.train.neat_controller import NeatController
from snakeneat.train.neat_setup import load_neat_config


def _export(tmp_path, task):
    ini = config_file(tmp_path)
    cfg = load_neat_config(ini)
    g = genomes(cfg, seed=5, count=1)[0]
    code, c = export(tmp_path, save(tmp_path, g, ini, task=task.to_dict()))
    assert code == 0
    return g, cfg, c.with_name("controller_twin.py")


def test_twin_matches_training_controller_to_one_count(tmp_path):
    task = task_mod.load_preset("steer")
    g, cfg, twin_path = _export(tmp_path, task)
    env = SnakeEnv("paper", task)
    fast, twin = NeatController(g, cfg, task), TwinController(twin_path)
    gait = Serpenoid(task.gait, 8, task.physics.control_period_s)
    obs, _ = env.reset()
    worst = 0
    for _ in range(200):
        omega, phi0 = fast.act(obs["scan_mm"], int(obs["heading"][0]))
        phi0 = head_angle_rule(phi0, int(obs["heading"][0]) * contract.HEADING_LSB_RAD, task.head_angle)
        ours = contract.servo_counts(gait.step(omega, phi0))
        theirs = twin.step_counts(obs["scan_mm"], int(obs["heading"][0]))
        worst = max(worst, max(abs(a - b) for a, b in zip(ours, theirs)))
        obs, _r, term, trunc, _info = env.step_servo_counts(ours, omega, phi0)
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
