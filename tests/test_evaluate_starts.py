"""The trainer's fitness over jittered starts: the extra starts run only after the nominal one reaches the goal."""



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
