"""The PPO learner: its environment computes what the deployed controller computes, its policy
takes the export path to the bit, and a short run is deterministic and resumable."""

import csv
import json
import shutil
import subprocess

import numpy as np
import pytest

from conftest import BIN, ROOT, run_cli, terminate_when
from exporting import bits, build_shared, c_net, export, load_twin
from snakeneat import genome_io
from snakeneat import task as task_mod
from snakeneat.export.plan import build_plan
from snakeneat.export.runtime import TableNet
from snakeneat.train.evaluate import TrainRule, episode_score
from snakeneat.train.mlp_genome import MLP_CONFIG, mlp_config, mlp_forward, mlp_genome
from snakeneat.train.neat_controller import NeatController
from snakeneat.train.policy_env import DeployedInputsEnv
from snakeneat.train.sim.episode import run_episode

SHORT_TASK = 'extends = "nav-brisk"\n\n[episode]\nmax_steps = 60\n'
RULE = TrainRule(starts=2, resample=True, nominal=False, gate=False, jitter=(0.1, 10.0), score="goal", layouts=1,
                 range_noise_mm=10.0)


def random_layers(seed, widths=(27, 16, 16, 2)):
    rng = np.random.default_rng(seed)
    return [(rng.normal(0, 1.5 / np.sqrt(a), (b, a)), rng.normal(0, 0.3, b)) for a, b in zip(widths, widths[1:])]


def policy_genome(seed, widths=(27, 16, 16, 2)):
    return mlp_genome(random_layers(seed, widths), mlp_config(27))


def test_mlp_genome_is_the_mlp_within_float32_rounding():
    layers = random_layers(3, (27, 64, 64, 2))
    genome = mlp_genome(layers, mlp_config(27))
    plan = build_plan(genome, mlp_config(27))
    assert len(plan.nodes) == 130 and plan.connections == 27 * 64 + 64 * 64 + 64 * 2
    net = TableNet(plan)
    rng = np.random.default_rng(4)
    worst = 0.0
    for _ in range(50):
        x = rng.uniform(-1, 1, 27).astype(np.float32)
        worst = max(worst, float(np.max(np.abs(np.array(net(list(x))) - mlp_forward(layers, x)))))
    assert worst < 1e-5  # float32 rounding over 64 terms; a wrong weight, bias or scale is off by far more


def test_exported_policy_c_equals_its_twin_to_the_bit(tmp_path):
    genome = policy_genome(5, (27, 32, 32, 2))
    path = tmp_path / "ppo.pkl"
    genome_io.save_controller(tmp_path, genome, MLP_CONFIG.read_text(), task_mod.load_preset("nav-brisk").to_dict(),
                              "paper")
    (tmp_path / "best.pkl").rename(path)
    code, c = export(tmp_path, path)
    assert code == 0
    twin = load_twin(c.with_name("controller_twin.py"))
    run = c_net(build_shared(c), 27, 2)
    rng = np.random.default_rng(6)
    for _ in range(200):
        x = [float(v) for v in rng.uniform(-1.2, 1.2, 27).astype(np.float32)]
        assert bits(run(x)) == bits(twin.net_eval(x))


def test_training_env_steps_the_deployed_controller():
    """The servo counts the learner's environment sends for the policy's outputs are the
    deployed controller's for the same genome, step for step, in the same episode."""
    task = task_mod.load_preset("nav-brisk")
    genome = policy_genome(7)
    plan = build_plan(genome, mlp_config(27))
    net = TableNet(plan)
    env = DeployedInputsEnv(["paper"], task, RULE)
    obs, info = env.reset()
    counts, total = [], 0.0
    for _ in range(150):
        obs, reward, terminated, truncated, step_info = env.step(np.array(net(list(obs)), dtype=np.float32))
        counts.append(step_info["servo_counts"])
        total += reward
        if terminated or truncated:
            break
    # the same episode (episode 0: the paper arena's first jittered start) with the deployed controller
    inner, seed, offset = env.episode(0)
    deployed = NeatController(genome, mlp_config(27), task, compile_after=None)
    recording = _Recording(deployed)
    m, _ = run_episode(inner, recording, seed=seed, start_offset=offset)
    assert recording.recorded[:len(counts)] == counts
    d0 = np.hypot(*np.subtract(inner.layout.goal, inner.layout.start))
    start_distance = np.hypot(*np.subtract(inner.layout.goal, (inner.layout.start[0] + offset[0],
                                                               inner.layout.start[1] + offset[1])))
    if len(counts) == m["steps"]:  # the whole episode: its rewards sum to the episode score (less the jitter's offset)
        expect = episode_score(inner, m, RULE.collision_penalty, "goal") - (d0 - start_distance) / d0
        assert total == pytest.approx(expect, abs=0.02)  # the head starts a few cm off the layout's start


class _Recording:
    name = "recording"

    def __init__(self, inner):
        self.inner, self.recorded = inner, []

    def reset(self):
        self.inner.reset()

    def step_counts(self, *a):
        out = self.inner.step_counts(*a)
        self.recorded.append(out)
        return out

    @property
    def telemetry(self):
        return self.inner.telemetry


def test_episode_stream_is_neats_generation_by_generation():
    task = task_mod.load_preset("nav-brisk")
    a = DeployedInputsEnv(["paper"], task, RULE, worker=0, workers=2)
    b = DeployedInputsEnv(["paper"], task, RULE, worker=1, workers=2)
    assert a.per_generation == 4  # (1 arena + 1 random layout) x 2 starts
    env0, seed0, off0 = a.episode(0)
    env5, seed5, off5 = b.episode(7)  # generation 1, the random layout's second start
    assert env0.layout.name == "paper" and env5.layout.name.startswith("random:100")
    assert seed0 != seed5 and off0 != off5
    a.reset()
    b.reset()
    assert (a.episodes_started, b.episodes_started) == (1, 1)


def ppo_cmd(tmp_path, out, steps=1536, seed=3):
    task = tmp_path / "short.toml"
    task.write_text(SHORT_TASK)
    return [str(BIN / "snake-train"), "ppo", "--task", str(task), "--score", "goal", "--starts", "2",
            "--train-layouts", "1", "--jitter", "0.1,10", "--control-steps", str(steps), "--checkpoint-steps", "512",
            "--n-envs", "2", "--n-steps", "128", "--batch-size", "64", "--n-epochs", "2", "--curve-starts", "1",
            "--net-arch", "16,16", "--seed", str(seed), "--out", str(out)]


def outcome(out):
    """Every checkpoint's exported policy and the learning curve, less its wall times."""
    curve = [{k: v for k, v in row.items() if k != "train_s"} for row in json.loads((out / "run.json").read_text())["curve"]]
    return [(out / "generations" / f"{k:04d}.json").read_bytes() for k in range(3)] + [curve]


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory):
    """One short PPO run (3 checkpoints) the tests below compare with and draw from."""
    pytest.importorskip("stable_baselines3", reason="needs the rl extra: pip install -e '.[rl]'")
    tmp = tmp_path_factory.mktemp("ppo")
    r = subprocess.run(ppo_cmd(tmp, tmp / "a"), cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return tmp / "a"


@pytest.mark.slow
def test_short_training_is_deterministic_resumable_and_refuses_bad_options(tmp_path, ppo_run):
    a, b, cut = ppo_run, tmp_path / "b", tmp_path / "cut"
    r = subprocess.run(ppo_cmd(tmp_path, b), cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert outcome(a) == outcome(b)
    run = json.loads((a / "run.json").read_text())
    assert run["control_steps"] == 1536 and run["generations_run"] == 3 and run["learner"] == "ppo"
    assert run["versions"]["torch"].startswith("2.13.0")
    code, err = terminate_when(ppo_cmd(tmp_path, cut), (cut / "ppo-checkpoint.pkl").exists)
    assert code == 130, err
    r = subprocess.run(ppo_cmd(tmp_path, cut) + ["--resume"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "resumed from" in r.stderr
    assert outcome(cut) == outcome(a)
    # the stored policy is a controller like any other: snake-eval runs it
    ev = run_cli("snake-eval", str(a / "best.pkl"), "--json", "--plot", str(tmp_path / "t.png"))
    assert ev.returncode == 0, ev.stderr
    bad = run_cli("snake-train", "ppo", "--task", "nav-brisk", "--out", str(tmp_path / "x"))
    assert bad.returncode == 2 and "score 'goal' or 'clean', not 'fitness'" in bad.stderr.strip().splitlines()[-1]
    bad = run_cli("snake-train", "ppo", "--task", "paper", "--score", "goal", "--out", str(tmp_path / "x"))
    assert bad.returncode == 2 and "nav input set" in bad.stderr.strip().splitlines()[-1]


@pytest.mark.slow
def test_learning_curves_of_a_ppo_run_and_a_neat_pipeline_in_one_figure(tmp_path, ppo_run):
    """snake-train curve: PPO's own curve beside a NEAT pipeline's generation bests, scored on
    the same nominal selection starts at the control steps spent; a second call reuses the scores."""
    from snakeneat.train.neat_setup import CONFIGS_DIR
    ppo = ppo_run
    (tmp_path / "short.toml").write_text(SHORT_TASK)
    neat_run = tmp_path / "neat"
    r = run_cli("snake-train", "--task", str(tmp_path / "short.toml"), "--config", str(CONFIGS_DIR / "nav.ini"),
                "--pop-size", "4", "--generations", "2", "--score", "goal", "--workers", "1", "--out", str(neat_run))
    assert r.returncode == 0, r.stderr
    fig = tmp_path / "fig" / "curves.png"
    args = ["curve", "--ppo", f"ppo={ppo}", "--pipeline", f"neat={neat_run}", "--starts", "1", "--out", str(fig)]
    r = run_cli("snake-train", *args)
    assert r.returncode == 0, r.stderr
    assert fig.read_bytes()[:4] == b"\x89PNG"
    rows = list(csv.DictReader(open(fig.parent / "curve-neat.csv")))
    assert len(rows) == 2 and 0 < int(rows[0]["control_steps"]) < int(rows[1]["control_steps"])
    again = run_cli("snake-train", *args)
    assert again.returncode == 0 and "1/2" not in again.stderr  # scored once
    shutil.rmtree(neat_run)  # a scored curve is drawn again without its stage folders
    redrawn = tmp_path / "redrawn.png"
    r = run_cli("snake-train", "curve", "--ppo", f"ppo={ppo}", "--scored", f"neat={fig.parent / 'curve-neat.csv'}",
                "--out", str(redrawn))
    assert r.returncode == 0 and redrawn.read_bytes()[:4] == b"\x89PNG", r.stderr
    bad = run_cli("snake-train", "curve", "--scored", f"x={ppo / 'run.json'}", "--out", str(redrawn))
    assert bad.returncode == 2 and "not a scored curve" in bad.stderr.strip().splitlines()[-1]
    bad = run_cli("snake-train", "curve", "--pipeline", f"x={tmp_path / 'none'}", "--out", str(fig))
    assert bad.returncode == 2 and "statistics.csv" in bad.stderr.strip().splitlines()[-1]


@pytest.mark.slow
def test_ppo_policy_runs_in_sil_as_it_ran_in_training(tmp_path, ppo_run):
    """The stored policy, exported and built for the host, steers the snake over the bus in the
    episode the trainer's own controller (the same genome, in the deployed arithmetic) runs."""
    from snakeneat.hil_sim.chain import export_and_build
    ctrl, binary = export_and_build(ppo_run / "best.pkl", tmp_path, log=lambda s: None)
    sil = run_cli("snake-sil", "--can", "socketpair", "--firmware", str(binary), "--controller", str(ctrl),
                  "--json", "--log", str(tmp_path / "b.log"), "--plot", str(tmp_path / "b.png"))
    assert sil.returncode == 0, sil.stderr
    ev = run_cli("snake-eval", str(ppo_run / "best.pkl"), "--json", "--plot", str(tmp_path / "e.png"))
    assert ev.returncode == 0, ev.stderr
    a, b = json.loads(sil.stdout), json.loads(ev.stdout)
    assert (a["steps"], a["collisions"], a["final_head_pose"]) == (b["steps"], b["collisions"], b["final_head_pose"])


@pytest.mark.slow
def test_a_ppo_row_counts_the_steps_that_scored_its_checkpoints(tmp_path, ppo_run):
    """snake-eval compare: a PPO run's cost is its training and the episodes that chose its
    checkpoint (NEAT's selections are steps of their recipe), read from its run.json."""
    r = run_cli("snake-eval", "protocol", str(ppo_run / "best.pkl"), "--starts", "1", "--layouts", "1",
                "--conditions", "nominal,layouts,loss-5%", "--out", str(tmp_path / "p"))
    assert r.returncode == 0, r.stderr[-400:]
    (tmp_path / "l.toml").write_text(f'[[learner]]\nname = "PPO"\ncontroller = "{ppo_run / "best.pkl"}"\n'
                                     f'protocol = "{tmp_path / "p" / "protocol.json"}"\nrun = "{ppo_run / "run.json"}"\n')
    r = run_cli("snake-eval", "compare", str(tmp_path / "l.toml"), "--out", str(tmp_path / "t.md"))
    assert r.returncode == 0, r.stderr
    run = json.loads((ppo_run / "run.json").read_text())
    scoring = sum(row["episodes"] * row["steps_mean"] for row in run["curve"])
    assert scoring > 0
    row = json.loads((tmp_path / "t.json").read_text())["learners"][0]
    assert row["control_steps"] == run["control_steps"] + round(scoring)
    assert row["parameters"] == build_plan(*genome_io.load_controller(ppo_run / "best.pkl")[:2]).parameters


@pytest.mark.slow
def test_a_recipe_counts_a_ppo_stages_checkpoint_scoring(tmp_path, ppo_run):
    """A recipe's PPO stage costs its training and the episodes that scored its checkpoints
    (its selection of the best one), as snake-eval compare counts a bare PPO run. The stage
    is the fixture's run (the same options), resumed where it finished: nothing trains."""
    import shutil
    (tmp_path / "short.toml").write_text(SHORT_TASK)
    (tmp_path / "r.toml").write_text(
        f'[[stage]]\nname = "p"\nlearner = "ppo"\ntask = "{tmp_path / "short.toml"}"\nscore = "goal"\nstarts = 2\n'
        'train_layouts = 1\njitter = [0.1, 10]\ncontrol_steps = 1536\ncheckpoint_steps = 512\nn_envs = 2\n'
        'n_steps = 128\nbatch_size = 64\nn_epochs = 2\ncurve_starts = 1\nnet_arch = "16,16"\nseed = 3\n'
        '[store]\nfrom = "p"\n')
    shutil.copytree(ppo_run, tmp_path / "run" / "p")
    r = run_cli("snake-train", "run", str(tmp_path / "r.toml"), "--out", str(tmp_path / "run"), "--workers", "1")
    assert r.returncode == 0, r.stderr[-400:]
    assert "resumed from" in r.stderr
    stage_run = json.loads((tmp_path / "run" / "p" / "run.json").read_text())
    scoring = round(sum(row["episodes"] * row["steps_mean"] for row in stage_run["curve"]))
    assert scoring > 0 and stage_run["control_steps"] == 1536
    record = json.loads((tmp_path / "run" / "run.json").read_text())
    stage = record["steps"]["p"]
    assert (stage["training_control_steps"], stage["scoring_control_steps"]) == (1536, scoring)
    assert record["control_steps"] == stage["control_steps"] == 1536 + scoring
    # reused by another run, the stage costs the same, also from a record that predates the
    # scoring's count (its entry then said 1536)
    old = tmp_path / "run" / "run.json"
    record["steps"]["p"] = {k: v for k, v in stage.items() if "_control_steps" not in k} | {"control_steps": 1536}
    old.write_text(json.dumps(record))
    r = run_cli("snake-train", "run", str(tmp_path / "r.toml"), "--reuse", str(tmp_path / "run"),
                "--out", str(tmp_path / "again"), "--workers", "1")
    assert r.returncode == 0, r.stderr[-400:]
    again = json.loads((tmp_path / "again" / "run.json").read_text())
    assert again["steps"]["p"]["reused_from"] and again["control_steps"] == 1536 + scoring


def test_progress_between_checkpoints_is_logged_without_touching_the_run():
    """The callback logs how far a checkpoint has come; the policy it leaves is the one
    learned without it (SB3 on CartPole: fast, and the callback is the same)."""
    pytest.importorskip("stable_baselines3", reason="needs the rl extra: pip install -e '.[rl]'")
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO

    from snakeneat.train.ppo_learner import _progress_callback

    def learn(callback):
        model = PPO("MlpPolicy", gym.make("CartPole-v1"), n_steps=64, batch_size=32, n_epochs=1, seed=3, device="cpu")
        model.learn(total_timesteps=128, callback=callback)
        return torch.cat([p.detach().flatten() for p in model.policy.parameters()])

    lines = []
    with_log = learn(_progress_callback(lines.append, 0, 2, 256, every_s=0.0))
    assert lines and all(s.startswith("ppo checkpoint 1 of 2: ") for s in lines)
    assert "128 of 256 control steps" in lines[-1] and "a second" in lines[-1]
    assert torch.equal(with_log, learn(None))


@pytest.mark.slow
def test_an_sb3_policy_file_becomes_the_genome_the_learner_stores(tmp_path, ppo_run):
    """python -m snakeneat.train.mlp_genome POLICY.zip OUT.npz: the run's last SB3 model, as a
    dense-MLP file, is the genome of its last checkpoint (generations/0002.json), weight for weight."""
    out = tmp_path / "policy.npz"
    r = run_cli("python", "-m", "snakeneat.train.mlp_genome", str(ppo_run / "ppo-checkpoint.zip"), str(out))
    assert r.returncode == 0, r.stderr
    assert "27 -> 16 -> 16 -> 2, tanh hidden layers" in r.stderr
    got = genome_io.genome_to_dict(genome_io.load_controller(out)[0])
    want = json.loads((ppo_run / "generations" / "0002.json").read_text())["genome"]
    assert {k: v for k, v in got.items() if k not in ("key", "fitness")} == \
        {k: v for k, v in want.items() if k not in ("key", "fitness")}
    bad = run_cli("python", "-m", "snakeneat.train.mlp_genome", str(ppo_run / "run.json"), str(tmp_path / "x.npz"))
    assert bad.returncode == 2 and bad.stderr.strip().splitlines()[-1].startswith("python -m snakeneat.train.mlp_genome: error: ")
    assert not (tmp_path / "x.npz").exists()


@pytest.mark.slow
def test_docs_bring_a_policy_block_trains_saves_and_exports_the_policy(tmp_path, monkeypatch):
    """docs/porting.md's "Bring a policy" block, run as it stands: SB3 in the registered env,
    its layers to policy.npz, then snake-export. The exported twin computes SB3's deterministic
    action within float32 rounding."""
    pytest.importorskip("stable_baselines3", reason="needs the rl extra: pip install -e '.[rl]'")
    import re
    doc = (ROOT / "docs" / "porting.md").read_text()
    block = re.search(r"## Bring a policy\n.*?```python\n(.*?)```", doc, re.S).group(1)
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    exec(compile(block, "docs/porting.md", "exec"), ns)
    code, c = export(tmp_path, tmp_path / "policy.npz")
    assert code == 0
    twin = load_twin(c.with_name("controller_twin.py"))
    obs, _ = ns["env"].reset()
    for _ in range(30):
        want, _ = ns["model"].predict(obs, deterministic=True)
        assert np.allclose(twin.net_eval([float(v) for v in obs]), want, rtol=0, atol=1e-5)
        obs, *_ = ns["env"].step(want)
