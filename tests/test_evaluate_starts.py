"""The trainer's fitness over jittered starts: the extra starts run only after the nominal one reaches the goal."""


import pytest

from snakeneat import task as task_mod
from snakeneat.neat_config import load_neat_config
from snakeneat.train import evaluate as ev
from snakeneat.train.neat_setup import PAPER_CONFIG
from snakeneat.train.sim import arena as arena_mod


def _genome(cfg):
    from exporting import genomes
    return genomes(cfg, seed=3, count=1)[0]


def _result(task, starts):
    cfg = load_neat_config(PAPER_CONFIG)
    ev.init_worker(arena_mod.parse_arena_list("paper"), task, cfg, ev.TrainRule(starts))
    return ev.evaluate(_genome(cfg))


def test_non_reaching_genome_is_scored_on_the_nominal_start_only():
    task = task_mod.load_preset("steer").replace(episode={"max_steps": 40})
    one, three = _result(task, 1), _result(task, 3)
    assert one.reached == 0
    assert three == one


def test_reaching_genome_runs_every_start_and_is_scored_on_their_mean():
    # a goal radius larger than the arena: every episode reaches the goal on its first step
    task = task_mod.load_preset("steer").replace(episode={"max_steps": 40, "goal_radius_train_m": 30.0})
    one, three = _result(task, 1), _result(task, 3)
    assert one.reached == 1 and three.reached == 3
    assert three.steps == 3 * one.steps
    assert three.fitness != one.fitness  # the jittered starts score differently, and count
    assert abs(three.fitness - one.fitness) < 0.05 * abs(one.fitness)


def test_resampled_starts_change_with_the_generation_only():
    assert ev.start_offsets(3, 4) == ev.start_offsets(3, 4)
    assert ev.start_offsets(3, 4) != ev.start_offsets(3, 5) != ev.start_offsets(3)
    assert all(o[0] == (0.0, 0.0, 0.0) for o in (ev.start_offsets(3), ev.start_offsets(3, 5)))
    for dx, dy, dyaw in ev.start_offsets(6, 9)[1:]:
        assert abs(dx) <= 0.02 and abs(dy) <= 0.02 and abs(dyaw) <= 2.0
    every = ev.start_offsets(3, 9, nominal=False)  # --resample-starts all: the gate is jittered too
    assert len(every) == 3 and (0.0, 0.0, 0.0) not in every and every != ev.start_offsets(3, 10, nominal=False)
    assert all(abs(dx) <= 0.02 and abs(dy) <= 0.02 and abs(dyaw) <= 2.0 for dx, dy, dyaw in every)
    task = task_mod.load_preset("steer").replace(episode={"max_steps": 40, "goal_radius_train_m": 30.0})
    cfg = load_neat_config(PAPER_CONFIG)
    genome = _genome(cfg)
    ev.init_worker(arena_mod.parse_arena_list("paper"), task, cfg, ev.TrainRule(3, resample=True))
    g4, g4_again, g5 = ev.evaluate(genome, 4), ev.evaluate(genome, 4), ev.evaluate(genome, 5)
    assert g4 == g4_again and g4.fitness != g5.fitness
    ev.init_worker(arena_mod.parse_arena_list("paper"), task, cfg, ev.TrainRule(3, resample=False))
    assert ev.evaluate(genome, 4) == ev.evaluate(genome, 5)
    ev.init_worker(arena_mod.parse_arena_list("paper"), task, cfg, ev.TrainRule(3, resample=True, nominal=False))
    assert ev.evaluate(genome, 4) != g4 and ev.evaluate(genome, 4).reached == 3


def test_training_collision_limit_ends_episodes_earlier_than_the_tasks():
    from snakeneat.train.sim.baselines import Straight
    from snakeneat.train.sim.env import SnakeEnv
    from snakeneat.train.sim.episode import run_episode

    task = task_mod.load_preset("steer")
    stock = run_episode(SnakeEnv("paper", task), Straight())[0]
    strict = run_episode(SnakeEnv("paper", task, max_collisions=1), Straight())[0]
    assert stock["collisions"] == task.episode.max_collisions + 1 and strict["collisions"] == 2
    assert strict["steps"] < stock["steps"]
    cfg = load_neat_config(PAPER_CONFIG)
    ev.init_worker(arena_mod.parse_arena_list("paper"), task, cfg, ev.TrainRule(max_collisions=1))
    assert ev._WORKER["envs"][0].max_collisions == 1


def test_episode_offset_draws_another_generations_episodes():
    """--episode-offset N: generation g of a fine-tune runs generation g+N's episodes (starts,
    layouts, noise), none of those of the run it starts from."""
    task = task_mod.load_preset("steer").replace(episode={"max_steps": 25})
    cfg = load_neat_config(PAPER_CONFIG)
    g = _genome(cfg)
    arenas = arena_mod.parse_arena_list("paper")
    rule = dict(starts=2, resample=True, nominal=False, gate=False, layouts=1, range_noise_mm=10.0, score="goal")
    ev.init_worker(arenas, task, cfg, ev.TrainRule(**rule, episode_offset=1000))
    offset = ev.evaluate(g, 3)
    ev.init_worker(arenas, task, cfg, ev.TrainRule(**rule))
    assert ev.evaluate(g, 1003) == offset
    assert ev.evaluate(g, 3) != offset


def test_inflated_cylinders_are_seen_and_touched_wider_in_training_only():
    """snake-train --inflate-m: the training env's cylinders are wider to the physics and to
    the LiDAR (the first row's middle cylinder, straight ahead of the start, reads 30 mm
    nearer), and the layout the controller is evaluated in is left as it was."""
    task = task_mod.load_preset("nav-near")
    paper = arena_mod.load_layout("paper")
    plain = ev._env(paper, task, ev.TrainRule())
    wide = ev._env(paper, task, ev.TrainRule(inflate_m=0.03))
    for env in (plain, wide):
        env.reset(seed=0)
    assert wide.world.layout.cylinder_radius_m == plain.world.layout.cylinder_radius_m + 0.03 == 0.28
    assert int(plain.scan_used_mm()[0]) - int(wide.scan_used_mm()[0]) == 30
    assert paper.cylinder_radius_m == 0.25
    for env in (plain, wide):
        env.close()


def test_the_two_parts_of_a_race_add_up_to_the_whole_evaluation():
    """evaluate(part="first") and part="rest" split the layouts in two (the first half rounded
    up); their sum is the whole evaluation: the same episodes, the mean fitness over all."""
    task = task_mod.load_preset("steer").replace(episode={"max_steps": 30})
    cfg = load_neat_config(PAPER_CONFIG)
    g = _genome(cfg)
    ev.init_worker(arena_mod.parse_arena_list("paper"), task, cfg, ev.TrainRule(2, resample=True, gate=False, layouts=2))
    whole, first, rest = ev.evaluate(g, 3), ev.evaluate(g, 3, "first"), ev.evaluate(g, 3, "rest")
    assert (first.layouts, rest.layouts, whole.layouts) == (2, 1, 3)
    both = first + rest
    assert (both.steps, both.collisions, both.reached, both.layouts) == (whole.steps, whole.collisions, whole.reached, 3)
    assert both.fitness == pytest.approx(whole.fitness, rel=1e-12)
