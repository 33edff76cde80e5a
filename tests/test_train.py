"""snake-train: deterministic serial or parallel, resumable, and the crossover fix changes nothing."""

import gzip
import json
import os
import re
import shutil
import signal
import subprocess
import time

import neat
import pytest

from conftest import BIN, ROOT, run_cli, terminate_when
from snakeneat.neat_config import load_neat_config
from snakeneat.train import protocol
from snakeneat.train.neat_setup import PAPER_CONFIG, fast_crossover
from snakeneat.train.trainer import SignalsAsInterrupt

pytestmark = pytest.mark.slow  # over a few seconds: not in the fast tier (-m 'not slow')

SMALL_TASK = """
[episode]
max_steps = 36
"""


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    d = tmp_path_factory.mktemp("small")
    ini = PAPER_CONFIG.read_text().replace("pop_size              = 100", "pop_size              = 12")
    (d / "neat.ini").write_text(ini)
    (d / "task.toml").write_text(SMALL_TASK)
    return d


def train(small, out, *extra, generations=4):
    return run_cli("snake-train", "--config", str(small / "neat.ini"), "--task", str(small / "task.toml"),
                   "--generations", str(generations), "--seed", "7", "--out", str(out), "--checkpoint-every", "1",
                   "--keep-going", *extra)


def outcome(out):
    stats = [line.split(",")[:10] for line in (out / "statistics.csv").read_text().splitlines()]  # with steps, without timings
    best = json.loads((out / "best.json").read_text())["genome"]
    return stats, best


@pytest.fixture(scope="module")
def serial(small, tmp_path_factory):
    """The small run, uninterrupted and in one process: what the tests below must give back."""
    out = tmp_path_factory.mktemp("serial") / "run"
    r = train(small, out, "--workers", "1")
    assert r.returncode == 0, r.stderr
    return out, r.stderr


def test_same_seed_same_run_serial_or_parallel(small, serial, tmp_path):
    out, log = serial
    b = train(small, tmp_path / "parallel", "--workers", "2")
    assert b.returncode == 0, b.stderr
    assert outcome(out) == outcome(tmp_path / "parallel")
    run = json.loads((out / "run.json").read_text())
    assert run["seed"] == 7 and run["generations_run"] == 4 and "neat-python" in run["versions"]
    from snakeneat.train.sim import native
    assert (run["native"] or {}).get("compiler") == native.compiler()  # which forms ran: the C or the Python
    stats = outcome(out)[0]
    assert stats[0][9] == "generation_steps" and run["control_steps"] == sum(int(row[9]) for row in stats[1:]) > 0
    assert (out / "fitness.png").stat().st_size > 1000
    assert "gen    3" in log and "ETA" in log


def test_killed_and_resumed_equals_uninterrupted(small, serial, tmp_path):
    cut = tmp_path / "cut"
    cmd = [str(BIN / "snake-train"), "--config", str(small / "neat.ini"), "--task", str(small / "task.toml"),
           "--generations", "4", "--seed", "7", "--out", str(cut), "--checkpoint-every", "1", "--keep-going",
           "--workers", "1"]
    stats = cut / "statistics.csv"  # stopped once two generations are done
    code, err = terminate_when(cmd, lambda: stats.exists() and len(stats.read_text().splitlines()) >= 3)
    assert code == 130, err
    assert "interrupted" in err
    r = subprocess.run(cmd + ["--resume"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "resumed" in r.stderr
    assert outcome(cut) == outcome(serial[0])


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_stop_signal_leaves_a_run_as_an_interrupt_whatever_it_interrupted(signum):
    """A signal that lands inside matplotlib's pybind11 argument conversion comes out as a
    TypeError (seen once in this test's killed run above, while fitness.png was drawn); the
    run was asked to stop, so it must still leave as KeyboardInterrupt, to be checkpointed."""
    before = signal.getsignal(signum)
    with pytest.raises(KeyboardInterrupt):
        with SignalsAsInterrupt():
            try:
                os.kill(os.getpid(), signum)
                time.sleep(5)  # the handler raises here, at once
            except KeyboardInterrupt:
                raise TypeError("incompatible function arguments") from None  # what pybind11 makes of it
    assert signal.getsignal(signum) is before
    with pytest.raises(TypeError):  # no signal: an error stays what it is
        with SignalsAsInterrupt():
            raise TypeError("a real bug")
    done = []
    with pytest.raises(KeyboardInterrupt):
        with SignalsAsInterrupt() as signals:
            with signals.held():  # a checkpoint of two files: the signal waits for the second
                os.kill(os.getpid(), signum)
                time.sleep(0.2)
                done.append("second file")
            done.append("after the checkpoint")
    assert done == ["second file"]
    assert signal.getsignal(signum) is before


def test_crossover_fix_breeds_the_same_genomes():
    def run(fixed):
        config = load_neat_config(PAPER_CONFIG)
        config.pop_size = 12
        pop = neat.Population(config, seed=11)

        def fitness(genomes, _cfg):
            for gid, g in genomes:
                g.fitness = sum(c.weight for c in g.connections.values() if c.enabled) + gid % 7

        if fixed:
            with fast_crossover(config):
                for _ in range(2):
                    pop.run(fitness, 1)
        else:
            for _ in range(2):
                pop.run(fitness, 1)
        return {gid: (sorted((k, c.weight, c.enabled) for k, c in g.connections.items()),
                      sorted((k, n.bias) for k, n in g.nodes.items())) for gid, g in pop.population.items()}

    assert run(True) == run(False)
    assert neat.DefaultGenome.configure_crossover.__qualname__ == "DefaultGenome.configure_crossover"


@pytest.mark.parametrize("args,message", [
    (["--generations", "0"], "at least 1"),
    (["--arena", "nowhere"], "no such layout"),
    (["--config", "nowhere.ini"], "no such NEAT config"),
    (["--accumulate"], "accumulate needs resample_starts"),
    (["--pop-size", "1"], "pop_size = 1 must be at least 2"),
    (["--range-noise-mm", "-1"], "range_noise_mm = -1.0 must be at least 0"),
    (["--jitter", "0.1"], "--jitter takes metres,degrees"),
])
def test_bad_arguments(tmp_path, args, message):
    r = run_cli("snake-train", "--out", str(tmp_path / "o"), *args)
    assert r.returncode == 2 and message in r.stderr


def test_ray_executor(small, tmp_path):
    pytest.importorskip("ray", reason="Ray is an optional extra: pip install 'snake-neat[ray]'")
    r = train(small, tmp_path / "ray", "--executor", "ray", "--workers", "2", generations=2)
    assert r.returncode == 0, r.stderr
    local = train(small, tmp_path / "local", "--workers", "1", generations=2)
    assert local.returncode == 0, local.stderr
    assert outcome(tmp_path / "ray") == outcome(tmp_path / "local")


def test_ablation_runs_the_recipe_at_each_angle_and_replicate_and_judges_by_the_protocol(small, tmp_path):
    r_toml = tmp_path / "r.toml"
    r_toml.write_text(f"""description = "tiny"
[[stage]]
name = "one"
task = "{small / 'task.toml'}"
config = "{small / 'neat.ini'}"
generations = 1
seed = 7
keep_going = true
[store]
from = "one"
""")
    cmd = ["ablate", str(r_toml), "--head-angles", "30,90", "--seeds", "2", "--starts", "2", "--layouts", "1",
           "--workers", "1", "--out", "abl"]
    (tmp_path / "checkout").mkdir()
    partial = tmp_path / "checkout" / "abl" / "ablation.md"
    code, err = terminate_when([str(BIN / "snake-train"), *cmd], partial.exists, cwd=tmp_path / "checkout")
    assert code == 130 and "interrupted; run it again" in err, err
    # the table of what is in so far: each pipeline is judged and reported as soon as it is trained
    so_far = partial.read_text()
    assert re.search(r"So far: [123] of the 4 pipelines", so_far) and "| 30 | 1 |" in so_far, so_far
    assert "| 90 | 2 |" not in so_far
    r = run_cli("snake-train", *cmd, cwd=tmp_path / "checkout")
    assert r.returncode == 0, r.stderr
    # how long the rest will take, at the pace of the pipelines done (training and protocol)
    assert re.search(r"3 of 4 pipelines judged; about \d+m\d\ds left at \d+m\d\ds a pipeline "
                     r"\(the training and protocol time", r.stderr), r.stderr
    assert "4 of 4 pipelines judged" not in r.stderr
    (tmp_path / "checkout").rename(tmp_path / "moved")  # the run moves with its checkout
    abl = tmp_path / "moved" / "abl"
    table = (abl / "ablation.md").read_text()
    assert "So far" not in table
    assert "| 30 | 1 |" in table and "| 90 | 2 |" in table and "4 / 1523 / 2145.6" in table
    assert "Pooled" in table and "replicates, nominal" in table
    for angle in (30, 90):
        for rep, seed in ((1, 7), (2, 107)):
            run = json.loads((abl / f"head-{angle}" / f"seed-{rep}" / "run" / "run.json").read_text())
            assert run["steps"]["one"]["options"]["seed"] == seed
            stored = json.loads((abl / f"head-{angle}" / f"seed-{rep}" / "run" / "model" / "best.json").read_text())
            assert stored["task"]["head_angle"]["max_deg"] == angle
    doc = json.loads((abl / "ablation.json").read_text())
    assert {(row["condition"], row["episodes"]) for row in doc["rows"]} == {("nominal", 2), ("layouts", 1)}
    assert all(len(r["trained_at"]["commit"]) == len(r["judged_at"]["commit"]) == 40 for r in doc["runs"])
    assert (abl / "ablation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    kept = abl / "head-90" / "seed-2" / "protocol.json.gz"
    assert len(json.loads(gzip.decompress(kept.read_bytes()))["episodes"]) == 3
    kept.unlink()  # as if interrupted while this controller was judged: only it is judged again
    again = run_cli("snake-train", *cmd, cwd=tmp_path / "moved")
    assert again.returncode == 0 and "done already" in again.stderr, again.stderr
    judged = [line for line in again.stderr.splitlines() if "protocol, head angle" in line]
    assert judged and all("head angle 90 deg, replicate 2" in line for line in judged), again.stderr
    assert json.loads((abl / "ablation.json").read_text())["rows"] == doc["rows"]
    assert (abl / "ablation.md").read_text() == table
    # copied to another --out inside the checkout: said at once, and nothing of the copy written
    shutil.copytree(abl, tmp_path / "moved" / "elsewhere")
    before = {p: p.read_bytes() for p in (tmp_path / "moved" / "elsewhere").rglob("*") if p.is_file()}
    moved = run_cli("snake-train", *cmd[:-1], "elsewhere", cwd=tmp_path / "moved")
    assert moved.returncode == 2
    assert moved.stderr.splitlines()[-1] == (
        "snake-train ablate: error: elsewhere/head-30/seed-1 was run as abl/head-30/seed-1, and its recipe names "
        "its task files by that path: copy it to abl and give --out abl"), moved.stderr
    assert {p: p.read_bytes() for p in (tmp_path / "moved" / "elsewhere").rglob("*") if p.is_file()} == before
    bad = run_cli("snake-train", "ablate", str(r_toml), "--head-angles", "0", "--out", str(tmp_path / "x"))
    assert bad.returncode == 2 and "--head-angles must be in (0, 180]" in bad.stderr


def test_init_from_seeds_generation_zero_with_the_genome(small, tmp_path):
    first = tmp_path / "first"
    assert train(small, first, "--workers", "1", generations=2).returncode == 0
    seed_fitness = json.loads((first / "run.json").read_text())["best"]["fitness"]
    tuned = tmp_path / "tuned"
    r = train(small, tuned, "--workers", "1", "--init-from", str(first / "best.pkl"), generations=1)
    assert r.returncode == 0, r.stderr
    run = json.loads((tuned / "run.json").read_text())
    assert run["init_from"]["path"] == str(first / "best.pkl") and len(run["init_from"]["sha256"]) == 64
    assert run["init_from"]["trained_by"][0] == "snake-train"
    assert run["best"]["fitness"] >= seed_fitness  # the seed genome itself is in generation 0, unchanged
    sigmoid = tmp_path / "sigmoid.ini"  # a config whose networks cannot hold the genome's identity nodes
    sigmoid.write_text((small / "neat.ini").read_text().replace("activation_default      = identity", "activation_default      = sigmoid")
                       .replace("activation_options      = identity", "activation_options      = sigmoid"))
    other = run_cli("snake-train", "--config", str(sigmoid), "--task", str(small / "task.toml"), "--generations", "1",
                    "--out", str(tmp_path / "x"), "--init-from", str(first / "best.pkl"))
    assert other.returncode == 2 and "does not allow" in other.stderr and not (tmp_path / "x").exists()


def test_pick_ranks_candidates_on_the_same_held_out_starts(small, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert train(small, a, "--workers", "1", generations=1).returncode == 0
    assert train(small, b, "--workers", "1", "--seed", "8", generations=1).returncode == 0
    r = run_cli("snake-train", "pick", str(a / "best.pkl"), str(b / "best.json"), "--starts", "1", "--layouts", "1",
                "--workers", "1", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert {row["candidate"] for row in out["ranking"]} == {str(a / "best.pkl"), str(b / "best.json")}
    assert "selection seeds: episodes 3,000,000 and up, layouts random:60000-60000" in out["seeds"]
    assert out["command"].startswith("snake-train pick") and all(row["episodes"] == 6 for row in out["ranking"])
    keys = [(-row["reached"], row["collisions_mean"], row["steps_mean"]) for row in out["ranking"]]
    assert keys == sorted(keys)
    for row in out["ranking"]:
        assert row["wilson95"] == list(protocol.wilson(row["reached"], 6)) and 0 <= row["collision_free"] <= row["reached"]
    again = run_cli("snake-train", "pick", str(a / "best.pkl"), "--starts", "1", "--layouts", "1", "--skip", "1",
                    "--workers", "1")
    assert again.returncode == 0, again.stderr
    assert "(each condition's from index 1 on), layouts random:60001-60001" in again.stdout
    assert "| goal reached (95% interval) | collision-free |" in again.stdout
    bad = run_cli("snake-train", "pick", str(tmp_path / "none.pkl"))
    assert bad.returncode == 2 and "no such file" in bad.stderr


def test_accumulate_scores_a_survivor_on_the_mean_of_its_generations(small, tmp_path):
    """An elite's fitness is the mean of its evaluations on each generation's resampled starts."""
    from snakeneat import task as task_mod
    from snakeneat.train import evaluate as ev
    from snakeneat.train.evaluate import TrainRule
    from snakeneat.train.executors import SerialExecutor
    from snakeneat.train.sim import arena as arena_mod
    from snakeneat.train.trainer import train as run_training

    cfg = load_neat_config(small / "neat.ini")
    cfg.no_fitness_termination = True
    # a goal radius larger than the arena: every start reaches the goal, so every start runs and scores differently
    task = task_mod.load_preset("steer").replace(episode={"max_steps": 36, "goal_radius_train_m": 30.0})
    arenas = arena_mod.parse_arena_list("paper")
    executor = SerialExecutor(arenas, task, cfg, TrainRule(3, resample=True))
    try:
        state = run_training(neat_config=cfg, neat_config_text=(small / "neat.ini").read_text(), task=task,
                             arena_spec="paper", executor=executor, generations=4, seed=7, out_dir=tmp_path,
                             resume=False, checkpoint_every=1, command=["test"], accumulate=True, log=lambda s: None)
        champion = state.champion
        n, mean = state.history[champion.key]
        assert n >= 2, "the champion is a genome that survived, evaluated in more than one generation"
        per_generation = [ev.evaluate(champion, g).fitness for g in range(4 - n, 4)]
        assert len(set(per_generation)) == n  # new starts each generation
        assert mean == pytest.approx(sum(per_generation) / n, rel=1e-12)
        assert champion.fitness == mean
    finally:
        executor.close()
    best = json.loads((tmp_path / "best.json").read_text())["genome"]
    assert best["key"] == champion.key
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["best"]["generations_evaluated"] == state.history[champion.key][0]


def test_pop_size_and_every_start(small, tmp_path):
    """--pop-size overrides the config; --every-start runs all starts for a genome that never reaches the goal."""
    import gzip
    import pickle

    gated, every = tmp_path / "gated", tmp_path / "every"
    assert train(small, gated, "--workers", "1", "--starts", "3", "--pop-size", "5", generations=1).returncode == 0
    assert train(small, every, "--workers", "1", "--starts", "3", "--pop-size", "5", "--every-start",
                 generations=1).returncode == 0
    with gzip.open(every / "checkpoint.pkl.gz", "rb") as fh:
        assert len(pickle.load(fh).population.population) == 5
    steps = [int(line.split(",")[5]) for out in (gated, every) for line in (out / "statistics.csv").read_text().splitlines()[1:]]
    assert steps == [36, 3 * 36]  # no genome reaches the goal in 36 steps: the gate stops at one episode


NAV_SMALL = """
[episode]
max_steps = 30
"""


def test_nav_training_is_deterministic_and_keeps_each_generations_best(tmp_path):
    """The nav input set with the robustness levers: every start for every genome, starts and
    layouts drawn anew each generation, range noise, the goal score; serial equals parallel."""
    from snakeneat.train.neat_setup import CONFIGS_DIR
    task = tmp_path / "nav.toml"
    task.write_text(NAV_SMALL)
    runs = []
    for workers, out in (("1", tmp_path / "serial"), ("2", tmp_path / "parallel")):
        r = run_cli("snake-train", "--task", "nav", "--config", str(CONFIGS_DIR / "nav.ini"), "--pop-size", "4",
                    "--generations", "2", "--score", "goal", "--every-start", "--resample-starts", "all", "--starts", "2",
                    "--train-layouts", "1", "--jitter", "0.1,10", "--range-noise-mm", "10", "--workers", workers,
                    "--out", str(out))
        assert r.returncode == 0, r.stderr
        runs.append(out)
    assert outcome(runs[0]) == outcome(runs[1])
    assert sorted(p.name for p in (runs[0] / "generations").iterdir()) == ["0000.json", "0001.json"]
    run = json.loads((runs[0] / "run.json").read_text())
    assert run["git"]["commit"] and any(p.startswith("neat-python==") for p in run["packages"])
    bad = run_cli("snake-train", "--task", "nav", "--out", str(tmp_path / "x"))  # the paper config has 120 inputs
    assert bad.returncode == 2 and "27 inputs" in bad.stderr


def test_cma_learner_resumes_exactly(tmp_path):
    args = ["--pop-size", "4", "--starts", "1", "--resample-starts", "all", "--every-start",
            "--config", str(ROOT / "train" / "configs" / "nav.ini"), "--workers", "1", "--score", "clean",
            "--task", str(_nav_small(tmp_path))]
    whole = run_cli("snake-train", "cma", "--out", str(tmp_path / "whole"), "--generations", "2", *args)
    assert whole.returncode == 0, whole.stderr
    part = run_cli("snake-train", "cma", "--out", str(tmp_path / "part"), "--generations", "1", *args)
    assert part.returncode == 0, part.stderr
    rest = run_cli("snake-train", "cma", "--out", str(tmp_path / "part"), "--generations", "2", "--resume", *args)
    assert rest.returncode == 0 and "resumed" in rest.stderr
    for name in ("0000.json", "0001.json"):
        a = json.loads((tmp_path / "whole" / "generations" / name).read_text())["genome"]
        b = json.loads((tmp_path / "part" / "generations" / name).read_text())["genome"]
        assert a == b
    genome = json.loads((tmp_path / "whole" / "best.json").read_text())["genome"]
    assert len([c for c in genome["connections"] if c["enabled"]]) == 2 * 27  # the fixed full linear topology


def _nav_small(tmp_path):
    path = tmp_path / "nav-small.toml"
    path.write_text(NAV_SMALL + '\n[inputs]\nset = "nav"\n')
    return path


def test_cma_starts_from_the_folded_weights_of_a_neat_genome(tmp_path):
    """--init-from: the distribution mean is the NEAT genome's folded form, whose linear
    genome computes exactly what the NEAT genome does (hidden nodes folded away)."""
    import numpy as np

    from exporting import genomes, save
    from snakeneat.export.plan import build_plan, fold_affine
    from snakeneat.genome_io import load_controller
    from snakeneat.neat_config import load_neat_config
    from snakeneat.task import load_preset
    from snakeneat.train.cma_learner import initial_mean, linear_genome
    cfg = load_neat_config(ROOT / "train" / "configs" / "nav.ini", num_inputs=27)
    g = genomes(cfg, seed=3, count=1)[0]
    for _ in range(2):
        g.mutate_add_node(cfg.genome_config)  # nav.ini's added nodes are identity/sum: still affine
    model = save(tmp_path, g, ROOT / "train" / "configs" / "nav.ini", task=load_preset("nav").to_dict())
    x0, info = initial_mean(model, cfg)
    assert x0.shape == (56,) and info["init_from"]["sha256"]
    neat_genome = load_controller(model)[0]
    assert any(k not in cfg.genome_config.output_keys for k in neat_genome.nodes)  # it has hidden nodes
    a, b = (fold_affine(build_plan(g, cfg)) for g in (linear_genome(cfg, x0), neat_genome))
    assert np.array_equal(a.A, b.A) and np.array_equal(a.c, b.c)
    bad = run_cli("snake-train", "cma", "--out", str(tmp_path / "x"), "--task", "nav", "--config",
                  str(ROOT / "train" / "configs" / "nav.ini"), "--init-from", str(ROOT / "models" / "paper" / "best.pkl"))
    assert bad.returncode == 2 and bad.stderr.strip().splitlines()[-1].startswith("snake-train cma: error: --init-from")


def test_clean_score_pays_for_clean_runs_and_never_for_standing_still():
    """--score clean: a clean success outranks one with a collision, which outranks three,
    and every success outranks every failure; no run scores below a snake that never moved,
    which --score goal with a collision penalty of 1 does allow."""
    from types import SimpleNamespace

    from snakeneat.train.evaluate import episode_score
    from snakeneat.train.sim.arena import load_layout

    env = SimpleNamespace(layout=load_layout("paper"))
    (sx, sy), (gx, gy) = env.layout.start, env.layout.goal
    d0 = ((gx - sx) ** 2 + (gy - sy) ** 2) ** 0.5

    def run(reached, collisions, left_m, steps=900):
        return {"reached_goal": reached, "collisions": collisions, "final_distance_m": left_m, "steps": steps}

    def clean(m):
        return episode_score(env, m, score="clean")

    successes = [clean(run(True, c, 0.3)) for c in (0, 1, 3)]
    assert successes == sorted(successes, reverse=True) and successes[0] - successes[1] > 0.4
    failures = [clean(run(False, 7, 0.05 * d0)), clean(run(False, 0, 0.5 * d0))]
    still = clean(run(False, 0, d0))
    assert min(successes) > max(failures) > still == 0.0 <= min(failures)
    assert episode_score(env, run(False, 7, 0.5 * d0), collision_penalty=1.0) < episode_score(env, run(False, 0, d0), 1.0)


