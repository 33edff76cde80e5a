"""The robot a controller will really meet: the task's [robot], and perturbations drawn per
episode that do what they say, the same from the same seed, in the simulator and over the bus."""

import json

import numpy as np
import pybullet as p
import pytest

from conftest import ROOT, builds_in_firmware_tree, run_cli
from firmware_harness import build
from snakeneat import contract
from snakeneat import task as task_mod
from snakeneat.export.twin_loader import TwinController, load_twin_module, twin_task
from snakeneat.train import protocol
from snakeneat.train.sim import perturb
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode

TWIN = ROOT / "firmware" / "generated" / "controller_twin.py"
SEED = 1_000_321


def nav_task(steps=200):
    return task_mod.from_dict(twin_task(load_twin_module(TWIN)), str(TWIN)).replace(episode={"max_steps": steps})


def test_robot_section_is_the_task_and_its_errors_are_one_line(tmp_path):
    paper = task_mod.load_preset("paper")
    assert paper.robot == task_mod.Robot()  # the preset states the defaults every stored task ran with
    stored = paper.to_dict()
    assert "robot" not in stored  # the default robot is not stored: every controller stored before keeps its bytes
    assert task_mod.from_dict(stored, "old best.pkl").robot == paper.robot
    mine = tmp_path / "mine.toml"
    mine.write_text('extends = "nav-brisk"\n\n[robot]\nlink_mass_kg = 0.45\nservo_time_constant_s = 0.08\n')
    t = task_mod.load_task(str(mine))
    assert (t.robot.link_mass_kg, t.robot.servo_time_constant_s, t.robot.num_joints) == (0.45, 0.08, 8)
    assert task_mod.from_dict(t.to_dict(), "stored").robot == t.robot  # a robot of one's own is stored
    for bad, message in (("num_joints = 6", "unknown key 'num_joints' in [robot]"),
                         ("wheel_model = \"tracks\"", "robot wheel_model must be one of friction, rolling"),
                         ("link_mass_kg = -1.0", "link_mass_kg must be positive"),
                         ("servo_time_constant_s = 0.0", "servo_time_constant_s must be positive")):
        mine.write_text(f"[robot]\n{bad}\n")
        with pytest.raises(task_mod.ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
            task_mod.load_task(str(mine))
    r = run_cli("snake-export", str(ROOT / "models" / "nav" / "best.pkl"), "--task", str(tmp_path / "mine.toml"),
                "-o", str(tmp_path / "x" / "controller.c"))
    assert r.returncode == 2 and "servo_time_constant_s must be positive" in r.stderr.strip().splitlines()[-1]


def test_a_robot_of_its_own_runs_with_its_mass_and_is_recorded_in_the_export(tmp_path):
    mine = tmp_path / "heavy.toml"
    mine.write_text('extends = "nav-brisk"\n\n[robot]\nlink_mass_kg = 0.45\n')
    env = SnakeEnv("paper", task_mod.load_task(str(mine)))
    env.reset(seed=1)
    mass = p.getDynamicsInfo(env.world.snake, -1, physicsClientId=env.world.client)[0]
    assert mass == pytest.approx(0.45 + 2 * 0.010)  # the friction model carries its two wheels' mass
    env.close()
    r = run_cli("snake-export", str(ROOT / "models" / "nav" / "best.pkl"), "--task", str(mine),
                "-o", str(tmp_path / "out" / "controller.c"))
    assert r.returncode == 0, r.stderr
    twin_json = json.loads(load_twin_module(tmp_path / "out" / "controller_twin.py").TASK_JSON)
    assert twin_json["robot"]["link_mass_kg"] == 0.45


def _episode(perturbations, seed=SEED, steps=120, commands=None, options=None):
    """Head poses and observations of an episode, driven open-loop by ``commands`` (servo counts a step)."""
    env = SnakeEnv("paper", nav_task(steps), perturbations=perturbations)
    obs, info = env.reset(seed=seed, options=options)
    poses, observations = [], [obs]
    for t in range(steps):
        obs, _, term, trunc, info = env.step_servo_counts(commands[t])
        poses.append(info["head_pose"])
        observations.append(obs)
    pert = env.perturbation
    env.close()
    return poses, observations, pert


def test_the_same_seed_gives_the_same_perturbed_episode():
    ctrl = TwinController(TWIN)
    runs = []
    for _ in range(2):
        env = SnakeEnv("paper", nav_task(), perturbations=perturb.COMBINED)
        m, _ = run_episode(env, ctrl, seed=SEED)
        runs.append((m["steps"], m["collisions"], m["final_head_pose"], env.perturbation.robot, env.perturbation.dead_rays))
        env.close()
    assert runs[0] == runs[1]
    other = perturb.COMBINED.draw(SEED + 1, nav_task().robot)
    assert (other.robot, other.dead_rays) != runs[0][3:]


def test_latency_shifts_the_applied_commands_by_k_steps():
    rng = np.random.default_rng(3)
    commands = [[int(v) for v in rng.integers(-4000, 4000, 8)] for _ in range(120)]
    k = 2
    late, _, pert = _episode(perturb.Perturbations(latency_steps=(k, k)), commands=commands)
    assert pert.latency_steps == k
    shifted, _, _ = _episode(None, commands=[[0] * 8] * k + commands[:-k])
    assert late == shifted  # the body moves as if every command came k steps later, to the bit


def test_dead_rays_read_no_return_and_the_bias_shifts_the_bearing():
    still = [[0] * 8] * 3
    _, plain, _ = _episode(None, steps=3, commands=still)
    _, dead, pert = _episode(perturb.Perturbations(dead_rays=(0.1, 0.1)), steps=3, commands=still)
    assert len(pert.dead_rays) == 12
    for a, b in zip(plain, dead):
        scan = b["scan_mm"]
        assert all(scan[k] == contract.LIDAR_NO_RETURN for k in pert.dead_rays)
        alive = [k for k in range(contract.LIDAR_USED_RAYS) if k not in pert.dead_rays]
        assert (scan[alive] == a["scan_mm"][alive]).all()
        assert (a["scan_mm"][list(pert.dead_rays)] != contract.LIDAR_NO_RETURN).any()  # they would have seen something
    _, biased, pert = _episode(perturb.Perturbations(bearing_bias_deg=(10.0, 10.0)), steps=3, commands=still)
    want = round(pert.bearing_bias_rad / contract.HEADING_LSB_RAD)
    assert abs(want) == round(np.radians(10.0) / contract.HEADING_LSB_RAD)
    for a, b in zip(plain, biased):
        assert abs(int(b["goal"][0]) - int(a["goal"][0]) - want) <= 1  # one count of rounding
        assert b["goal"][1] == a["goal"][1] and b["goal"][2] == a["goal"][2]


def test_robot_constants_change_the_simulator():
    env = SnakeEnv("paper", nav_task(), perturbations=perturb.Perturbations(mass=(1.5, 1.5), grip=(0.5, 0.5)))
    env.reset(seed=SEED)
    info = p.getDynamicsInfo(env.world.snake, -1, physicsClientId=env.world.client)
    robot = env.task.robot
    assert info[0] == pytest.approx(1.5 * robot.link_mass_kg + 2 * robot.wheel_mass_kg)
    assert info[1] == pytest.approx(0.5 * robot.lateral_friction)  # lateral friction
    assert env.perturbation.robot.servo_time_constant_s == robot.servo_time_constant_s
    env.close()


def test_stress_set_has_its_own_seeds_in_the_report_range():
    episodes = protocol.plan(1, 200, 50, "report", condition_set="stress")
    assert {protocol.ALL_CONDITIONS[e.condition].name for e in episodes} == set(perturb.NAMED)
    seeds = [e.seed for e in episodes]
    robust = [e.seed for e in protocol.plan(1, 200, 50, "report")]
    assert len(set(seeds)) == len(seeds) and not set(seeds) & set(robust)
    assert all(s in range(1_000_000, 2_000_000) for s in seeds)
    with pytest.raises(ValueError, match="no condition 'nominal' in the stress set"):
        protocol.plan(1, 10, 0, "report", conditions=("nominal",), condition_set="stress")


@pytest.mark.slow
@builds_in_firmware_tree
@pytest.mark.parametrize("name", ["latency-2", "bias-10", "dead-rays-10%", "mass-x1.5", "combined"])
def test_sil_meets_the_same_perturbation_to_the_bit(tmp_path, name):
    """snake-sil --perturb: the firmware over the bus, in the episode the twin meets in the simulator."""
    sil = run_cli("snake-sil", "--can", "socketpair", "--firmware", build("host"), "--perturb", name, "--seed", str(SEED),
                  "--max-steps", "150", "--json", "--log", str(tmp_path / "b.log"), "--plot", str(tmp_path / "b.png"))
    assert sil.returncode == 0, sil.stderr
    m = json.loads(sil.stdout)
    env = SnakeEnv("paper", nav_task(150), goal_radius="eval", perturbations=perturb.NAMED[name][1])
    twin, _ = run_episode(env, TwinController(TWIN), seed=SEED)
    env.close()
    assert (m["steps"], m["collisions"], m["final_head_pose"], m["path_length_m"]) == \
        (twin["steps"], twin["collisions"], twin["final_head_pose"], twin["path_length_m"])


def test_training_randomises_the_robot_per_episode():
    """randomise = "combined": every training episode (NEAT's and PPO's) meets a perturbation
    drawn from its own seed."""
    from snakeneat.train import options
    from snakeneat.train.evaluate import TrainRule, training_env
    opts = options.resolve({"randomise": "combined", "task": "nav-brisk"}, options.NEAT, "test")
    assert options.rule(opts).randomise == "combined"
    env = training_env("paper", nav_task(), TrainRule(randomise="combined"))
    assert env.perturbations == perturb.COMBINED
    drawn = []
    for seed in (2_000_000_001, 2_000_000_002):
        env.reset(seed=seed)
        drawn.append((env.perturbation.robot, env.perturbation.latency_steps, env.perturbation.dead_rays))
    env.close()
    assert drawn[0] != drawn[1]
    with pytest.raises(ValueError, match="randomise = 'windy' is not one of none, servo-x2"):
        options.resolve({"randomise": "windy"}, options.NEAT, "test")
