"""SnakeEnv is a real gymnasium environment."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import snakeneat.train.env  # noqa: F401  (registers SnakeNeat-v0)


def test_passes_gymnasium_checker(task):
    env = gym.make("SnakeNeat-v0", task=task).unwrapped
    check_env(env, skip_render_check=True)
    env.close()


def test_observation_and_info(task):
    env = gym.make("SnakeNeat-v0", task=task)
    obs, info = env.reset(seed=3)
    assert obs["scan_mm"].dtype == np.uint16 and obs["scan_mm"].shape == (120,)
    assert obs["heading"].dtype == np.int16
    obs, reward, terminated, truncated, info = env.step(np.array([2.0, 0.0]))
    assert set(info["terms"]) == {"progress", "corridor", "collision", "living"}
    assert len(info["head_pose"]) == 3 and info["collisions"] == 0
    assert all(abs(c) <= 7853 for c in info["servo_counts"])
    env.close()


@pytest.mark.parametrize("action", [(np.nan, 0.0), (3.0, 0.0), (1.0, -1.5), (1.0,)])
def test_bad_actions_raise(task, action):
    env = gym.make("SnakeNeat-v0", task=task).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(action)
    env.close()


def test_head_angle_rule_overrides_offset(task):
    from snakeneat.train.gait import head_angle_rule
    rule = task.head_angle
    assert head_angle_rule(-0.4, 0.0, rule) == -0.4
    assert head_angle_rule(-0.4, 0.9, rule) == rule.override_phi0    # turned too far left: steer right
    assert head_angle_rule(0.4, -0.9, rule) == -rule.override_phi0
