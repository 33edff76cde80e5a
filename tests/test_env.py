"""SnakeEnv is a real gymnasium environment."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import snakeneat.train.sim.env  # noqa: F401  (registers SnakeNeat-v1)


def test_passes_gymnasium_checker(task):
    env = gym.make("SnakeNeat-v1", task=task).unwrapped
    check_env(env, skip_render_check=True)
    env.close()


def test_registration_and_rgb_array_rendering(task):
    env = gym.make("SnakeNeat-v1", task=task, render_mode="rgb_array")
    assert env.spec.max_episode_steps == task.episode.max_steps
    env.reset(seed=1)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 0
    env.close()
    from snakeneat.train.sim.env import SnakeEnv
    with pytest.raises(ValueError, match="render_mode"):
        SnakeEnv(task=task, render_mode="ansi")


def test_observation_and_info(task):
    env = gym.make("SnakeNeat-v1", task=task)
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
    env = gym.make("SnakeNeat-v1", task=task).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(action)
    env.close()


def test_head_angle_rule_overrides_offset(task):
    from snakeneat.train.sim.gait import head_angle_rule
    rule = task.head_angle
    assert head_angle_rule(-0.4, 0.0, rule) == -0.4
    assert head_angle_rule(-0.4, 0.9, rule) == rule.override_phi0    # turned too far left: steer right
    assert head_angle_rule(0.4, -0.9, rule) == -rule.override_phi0


def test_goal_vector_is_quantised_ground_truth(task):
    """GOAL_VECTOR from the simulator: bearing and head yaw relative to the body heading
    (anticlockwise), distance from the head, in the bus's units."""
    import math

    from snakeneat import contract
    env = gym.make("SnakeNeat-v1", task=task).unwrapped
    obs, _ = env.reset(options={"start_offset": (0.0, 0.0, 0.0)})
    bearing, distance, yaw = (int(v) for v in obs["goal"])
    assert (bearing, yaw) == (0, 0) and distance == 16000  # facing the beacon 16 m ahead, body straight
    obs, _ = env.reset(options={"start_offset": (-0.5, 0.0, 0.0)})  # beacon ahead and to the right
    bearing, distance, _ = (int(v) for v in obs["goal"])
    assert bearing == contract.heading_counts(-math.atan2(0.5, 16.0)) < 0
    assert distance == round(1000 * math.hypot(0.5, 16.0))
    obs, _ = env.reset(options={"start_offset": (0.0, 0.0, 20.0)})  # turned 20 degrees left: beacon to the right
    assert int(obs["goal"][0]) == pytest.approx(-contract.heading_counts(math.radians(20)), abs=30)
    assert contract.goal_vector_counts(3.5, 70.0, -3.5)[1] == contract.GOAL_BEYOND
    env.close()


def test_range_noise_is_seeded_and_changes_ranges(task):
    a = gym.make("SnakeNeat-v1", task=task, range_noise_mm=10.0).unwrapped
    b = gym.make("SnakeNeat-v1", task=task, range_noise_mm=10.0).unwrapped
    clean = gym.make("SnakeNeat-v1", task=task).unwrapped
    sa, sb, sc = a.reset(seed=4)[0]["scan_mm"], b.reset(seed=4)[0]["scan_mm"], clean.reset(seed=4)[0]["scan_mm"]
    assert np.array_equal(sa, sb) and not np.array_equal(sa, sc)
    hit = sc != 0xFFFF
    assert 3 < np.abs(sa[hit].astype(int) - sc[hit].astype(int)).mean() < 15  # about 8 mm for sigma 10
    with pytest.raises(ValueError):
        gym.make("SnakeNeat-v1", task=task, range_noise_mm=-1.0)
    for env in (a, b, clean):
        env.close()
