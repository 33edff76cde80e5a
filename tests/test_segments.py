"""snake-train --segment-m: training episodes on course segments from clear starts along the course."""

import math

import numpy as np
import pybullet as p
import pytest

from snakeneat import task as task_mod
from snakeneat.train import evaluate as ev
from snakeneat.train import segments
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.sim.baselines import Straight
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode
from snakeneat.train.sim.robot import RobotSpec


@pytest.mark.parametrize("arena", ["paper", "random:100007"])
def test_segment_starts_are_spread_along_the_course_and_clear_of_every_obstacle(arena):
    """Every joint of the straight body clear of the cylinders by the clearance, inside the
    walls; heads spread over the course; the same generator gives the same segments. And in
    PyBullet: no contact with an obstacle at the start."""
    layout = arena_mod.load_layout(arena)
    env = SnakeEnv(layout, "nav-brisk")
    rng = np.random.default_rng(11)
    draws = [segments.segment(layout, rng, 4.0, 10.0) for _ in range(40)]
    again = np.random.default_rng(11)
    assert [segments.segment(layout, again, 4.0, 10.0) for _ in range(5)] == draws[:5]
    (sx, sy), robot = layout.start, RobotSpec()
    heads_y = []
    for (dx, dy, dyaw), finish_y in draws:
        x, y, yaw = sx + dx, sy + dy, math.radians(layout.start_yaw_deg + dyaw)
        assert abs(dyaw) <= 10.0 and math.isclose(finish_y, y + 4.0)
        assert sy <= y <= layout.goal[1] - 4.0
        for k in range(robot.num_joints + 1):
            px, py = x - k * robot.link_length_m * math.cos(yaw), y - k * robot.link_length_m * math.sin(yaw)
            assert layout.corridor_x[0] < px < layout.corridor_x[1]
            for cx, cy in layout.cylinders:
                assert math.hypot(px - cx, py - cy) > layout.cylinder_radius_m + segments.CLEARANCE_M
        heads_y.append(y)
        env.reset(options={"start_offset": (dx, dy, dyaw), "finish_y": finish_y})
        w = env.world
        assert not [c for c in p.getContactPoints(bodyA=w.snake, physicsClientId=w.client) if c[2] in w.obstacle_keys]
    assert max(heads_y) - min(heads_y) > 0.6 * (layout.goal[1] - 4.0 - sy)
    env.close()


def test_a_segment_ends_at_its_finish_line_as_at_the_goal():
    """finish_y counts as the goal: a straight run from the open start stops the step its head
    crosses a line 1 m ahead, reached, where the full course runs on."""
    task = task_mod.load_preset("nav-brisk")
    env = SnakeEnv("paper", task)
    full = run_episode(env, Straight())[0]
    line = env.layout.start[1] + 1.0
    seg = run_episode(env, Straight(), finish_y=line)[0]
    assert seg["reached_goal"] and seg["final_head_pose"][1] >= line
    assert seg["steps"] < full["steps"] and not full["reached_goal"]
    again = run_episode(env, Straight())[0]
    assert again == full  # the finish line is the episode's own, not left behind in the env
    env.close()


def test_segment_rule_scores_progress_along_each_segment_and_is_deterministic():
    from exporting import genomes
    from snakeneat.neat_config import load_neat_config
    from snakeneat.train.neat_setup import CONFIGS_DIR

    task = task_mod.load_preset("nav-brisk").replace(episode={"max_steps": 60})
    cfg = load_neat_config(CONFIGS_DIR / "nav.ini", num_inputs=27)
    g = genomes(cfg, seed=3, count=1)[0]
    arenas = arena_mod.parse_arena_list("paper")
    rule = dict(starts=2, resample=True, nominal=False, gate=False, score="clean", jitter=(0.1, 10.0))
    ev.init_worker(arenas, task, cfg, ev.TrainRule(**rule, segment_m=3.0))
    a, a_again, b = ev.evaluate(g, 4), ev.evaluate(g, 4), ev.evaluate(g, 5)
    assert a == a_again and a != b
    episodes = ev._episodes(ev._WORKER["envs"][0], 0, [None, None], 4, ev.TrainRule(**rule, segment_m=3.0))
    assert len(episodes) == 2 and all(f is not None for _, f in episodes)
    # the score's progress is along the segment: a head that ends halfway up it scores 0.5
    env = ev._WORKER["envs"][0]
    m = {"final_head_pose": [1.0, 6.5, 0.0], "reached_goal": False, "steps": 60, "collisions": 0}
    assert ev.episode_score(env, m, score="clean", segment=(5.0, 8.0)) == pytest.approx(0.5)
