"""Same seed, same trajectory, bit for bit: across env instances, resets and evaluation orders."""

import pytest

from snakeneat.train.sim.baselines import Reactive, Straight
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode

pytestmark = pytest.mark.slow  # over a few seconds: not in the fast tier (-m 'not slow')


def test_two_envs_roll_out_identically(task):
    a = SnakeEnv("paper", task, start_jitter=(0.02, 2.0))
    b = SnakeEnv("paper", task, start_jitter=(0.02, 2.0))
    oa, _ = a.reset(seed=5)
    ob, _ = b.reset(seed=5)
    assert (oa["scan_mm"] == ob["scan_mm"]).all()
    for k in range(120):
        action = (1.0 + (k % 7) * 0.2, ((k % 5) - 2) * 0.4)
        ra = a.step(action)
        rb = b.step(action)
        assert ra[4]["head_pose"] == rb[4]["head_pose"]
        assert ra[1] == rb[1]
    a.close()
    b.close()


def test_reset_leaves_nothing_behind_in_any_order(task):
    env = SnakeEnv("paper", task)
    first, _ = run_episode(env, Reactive())
    run_episode(env, Straight())  # contacts and motor state of another episode in between
    again, _ = run_episode(env, Reactive())
    env.close()
    fresh_env = SnakeEnv("paper", task)
    fresh, _ = run_episode(fresh_env, Reactive())
    fresh_env.close()
    assert first == again == fresh
    assert first["collisions"] > 0  # the episode had contacts to leak


def test_jitter_is_seeded(task):
    env = SnakeEnv("paper", task, start_jitter=(0.02, 2.0))
    p1 = env.reset(seed=1)[1]["head_pose"]
    p2 = env.reset(seed=2)[1]["head_pose"]
    p1b = env.reset(seed=1)[1]["head_pose"]
    env.close()
    assert p1 == p1b and p1 != p2
