"""A policy trained outside the project, as a dense-MLP file (.npz): it takes the export path
to the bit, runs in the simulator like best.json, and anything but such a file is refused on
one line (train/mlp_genome.py, docs/porting.md "Bring a policy")."""

import ctypes
import hashlib
import json

import numpy as np
import pytest

from conftest import run_cli
from exporting import bits, build_shared, c_net, export, load_twin
from snakeneat import genome_io, mlp_file
from snakeneat import task as task_mod
from snakeneat.train.mlp_genome import MLP_CONFIG, mlp_config, mlp_forward, mlp_genome


def layers_of(seed, widths=(27, 16, 16, 2)):
    rng = np.random.default_rng(seed)
    return [(rng.normal(0, 1.5 / np.sqrt(a), (b, a)).astype(np.float32), rng.normal(0, 0.3, b).astype(np.float32))
            for a, b in zip(widths, widths[1:])]


@pytest.mark.parametrize("hidden", ["tanh", "relu"])
def test_a_dense_mlp_file_exports_as_the_mlp_it_holds(tmp_path, hidden):
    layers = layers_of(4)
    npz = tmp_path / "policy.npz"
    mlp_file.write(npz, layers, hidden, task="nav-brisk")
    code, c = export(tmp_path, npz)
    assert code == 0
    twin = load_twin(c.with_name("controller_twin.py"))
    run = c_net(build_shared(c), 27, 2)
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(200):
        x = [float(v) for v in rng.uniform(-1.2, 1.2, 27).astype(np.float32)]
        assert bits(run(x)) == bits(twin.net_eval(x))
        worst = max(worst, float(np.max(np.abs(np.array(twin.net_eval(x)) - mlp_forward(layers, np.array(x), hidden)))))
    assert worst < 1e-5  # float32 rounding; a wrong weight, bias, activation or layer order is off by far more
    task_sha = hashlib.sha256(json.dumps(task_mod.load_preset("nav-brisk").to_dict(), sort_keys=True).encode()).hexdigest()
    assert f"task config sha256 {task_sha}" in c.read_text()  # the file's task, baked in
    code, again = export(tmp_path, npz, out_dir="again")
    assert again.read_bytes().split(b"command ")[0] == c.read_bytes().split(b"command ")[0]


@pytest.mark.parametrize("hidden", ["tanh", "relu"])
def test_a_dense_mlp_file_has_an_int8_form_equal_to_its_twin(tmp_path, hidden):
    """snake-export policy.npz --quantize int8, the form for a part without an FPU: the C's
    int8 network computes its twin's integers (a relu MLP in the run form, a tanh one through
    the table)."""
    npz = tmp_path / "policy.npz"
    mlp_file.write(npz, layers_of(6), hidden, task="nav-brisk")
    code, c = export(tmp_path, npz, "--quantize", "int8")
    assert code == 0 and "Evaluation is int8" in c.read_text() and "snake_qsource" not in c.read_text()
    fn = build_shared(c).snake_net_eval
    twin = load_twin(c.with_name("controller_twin.py"))
    rng = np.random.default_rng(7)
    for _ in range(300):
        q = [int(v) for v in rng.integers(-127, 128, 27)]
        out = (ctypes.c_float * 2)()
        fn((ctypes.c_int8 * 27)(*q), out)
        assert bits(list(out)) == bits(twin.net_eval(q))


def test_a_dense_mlp_file_runs_an_episode_as_its_best_json(tmp_path):
    """snake-eval on the .npz and on the same network stored as best.json: the same episode."""
    layers = layers_of(8)
    mlp_file.write(tmp_path / "policy.npz", layers, "tanh", task="nav-brisk")
    genome = mlp_genome([(w.astype(np.float64), b.astype(np.float64)) for w, b in layers], mlp_config(27))
    genome_io.save_controller(tmp_path, genome, MLP_CONFIG.read_text(), task_mod.load_preset("nav-brisk").to_dict(), "paper")
    runs = []
    for model in ("policy.npz", "best.json"):
        r = run_cli("snake-eval", str(tmp_path / model), "--json", "--plot", str(tmp_path / f"{model}.png"))
        assert r.returncode == 0, r.stderr
        m = json.loads(r.stdout)
        runs.append((m["steps"], m["collisions"], m["final_distance_m"]))
    assert runs[0] == runs[1] and runs[0][0] > 0


def _npz(path, **arrays):
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize("what, arrays, message", [
    ("a wrong chain", {"W0": np.zeros((16, 27)), "b0": np.zeros(16), "W1": np.zeros((2, 15)), "b1": np.zeros(2)},
     "layer 1 takes 15 inputs; layer 0 gives 16"),
    ("too few inputs", {"W0": np.zeros((2, 26)), "b0": np.zeros(2)},
     "an MLP of 26 inputs and 2 outputs; a controller's takes the nav input set's 27 and gives 2 (o1, o2)"),
    ("a NaN", {"W0": np.full((2, 27), np.nan), "b0": np.zeros(2)}, "layer 0 has a non-finite weight or bias"),
    ("another activation", {"W0": np.zeros((2, 27)), "b0": np.zeros(2), "hidden_activation": np.array("elu")},
     "hidden_activation 'elu': one of tanh, relu"),
    ("an unknown key", {"W0": np.zeros((2, 27)), "b0": np.zeros(2), "obs_mean": np.zeros(27)},
     "a dense-MLP file holds W0, b0, W1, b1, ... (and hidden_activation, task), not ['obs_mean']"),
    ("a task of the paper's inputs", {"W0": np.zeros((2, 27)), "b0": np.zeros(2), "task": np.array("paper")},
     "task 'paper' is not a preset of the nav input set; for a task file, give --task"),
    ("an object array", {"W0": np.array([object()] * 2, dtype=object), "b0": np.zeros(2)},
     "not a readable .npz of arrays"),
])
def test_anything_but_a_dense_mlp_is_refused_on_one_line(tmp_path, what, arrays, message):
    bad = _npz(tmp_path / "bad.npz", **arrays)
    r = run_cli("snake-export", str(bad), "-o", str(tmp_path / "out" / "controller.c"))
    last = r.stderr.strip().splitlines()[-1]
    assert r.returncode == 2 and last.startswith(f"snake-export: error: {bad}: ") and message in last, (what, last)
    assert not (tmp_path / "out").exists()


def test_any_learner_trains_in_the_registered_env_snake_train_ppo_trains_in():
    """gymnasium.make of SnakeNeatDeployed-v1 with snake-train ppo's episode options is the
    environment the PPO learner builds: the same episode stream, observation for observation."""
    import gymnasium as gym

    from snakeneat.train.evaluate import TrainRule
    from snakeneat.train.policy_env import DeployedInputsEnv

    made = gym.make("snakeneat.train.policy_env:SnakeNeatDeployed-v1", task="nav-brisk", starts=2, train_layouts=1,
                    jitter=(0.1, 10), range_noise_mm=10)
    rule = TrainRule(starts=2, resample=True, nominal=False, gate=False, jitter=(0.1, 10.0), score="goal", layouts=1,
                     range_noise_mm=10.0)
    direct = DeployedInputsEnv(["paper"], task_mod.load_preset("nav-brisk"), rule)
    a, _ = made.reset(seed=0)
    b, _ = direct.reset()
    assert made.observation_space.contains(a) and a.shape == (27,)
    rng = np.random.default_rng(2)
    for _ in range(40):
        action = rng.uniform(-3, 3, 2).astype(np.float32)
        a, ra, *_ = made.step(action)
        b, rb, *_ = direct.step(action)
        assert bits(a) == bits(b) and ra == rb
    with pytest.raises(ValueError, match="unknown option 'learning_rate'"):
        gym.make("snakeneat.train.policy_env:SnakeNeatDeployed-v1", task="nav-brisk", learning_rate=1e-3)
    with pytest.raises(ValueError, match="give task="):
        gym.make("snakeneat.train.policy_env:SnakeNeatDeployed-v1")
