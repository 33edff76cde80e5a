"""Each fitness term against hand-computed values, and the episode sum on a scripted run."""

import pytest

from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.fitness import step_terms


def test_terms_by_hand(task):
    f = task.fitness  # beta_p 20, epsilon 0.005, beta_c 3, corridor [-0.5, 3.5], gamma 20, lambda 0.05
    t = step_terms(f, d_prev_m=10.0, d_now_m=9.97, head_x_m=1.5, collided=False)
    assert t.progress == pytest.approx(20 * 0.03)
    assert (t.corridor, t.collision, t.living) == (0.0, 0.0, 0.05)
    back = step_terms(f, 10.0, 10.2, head_x_m=3.9, collided=True)
    assert back.progress == pytest.approx(20 * -0.005)  # floored at -epsilon
    assert back.corridor == pytest.approx(-3 * 0.4)
    assert back.collision == -20.0
    left = step_terms(f, 10.0, 10.0, head_x_m=-0.75, collided=False)
    assert left.corridor == pytest.approx(-3 * 0.25)
    assert back.total == pytest.approx(back.progress + back.corridor + back.collision + back.living)


def test_episode_fitness_is_the_sum_of_its_terms(task):
    env = SnakeEnv("paper", task, goal_radius="eval")
    env.reset(seed=0)
    total, y_prev = 0.0, env.state.centroid_xy[1]
    for _ in range(150):
        _, reward, terminated, truncated, info = env.step((2.0, 0.2))
        terms = info["terms"]
        y = info["centroid_xy"][1]
        assert terms["progress"] == pytest.approx(20 * max(y - y_prev, -0.005), abs=1e-12)
        assert terms["living"] == 0.05
        y_prev = y
        total += reward
        if terminated or truncated:
            break
    assert total == pytest.approx(info["fitness"], abs=1e-9)
    env.close()
