"""The C forms of the hot loops (train/sim/native.py) give the Python forms' bits.

lidar.c against AnalyticLidar's numpy on random poses in and outside the corridor, with
and without range noise (negative noisy ranges included: numpy's uint16 cast wraps them);
a genome's compiled controller.c against the float32 controller the trainer runs in
Python, table-driven and folded, nav and paper; whole episodes and a training generation
with the C against the same without it.
"""

import os
import random
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT
from exporting import genomes
from snakeneat import contract
from snakeneat.neat_config import load_neat_config
from snakeneat.task import load_preset
from snakeneat.train.compiled_controller import CompiledController
from snakeneat.train.neat_controller import NeatController
from snakeneat.train.neat_setup import CONFIGS_DIR, PAPER_CONFIG
from snakeneat.train.sim import arena, native
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode
from snakeneat.train.sim.lidar import ALL_RAYS, USED_RAYS, AnalyticLidar

pytestmark = pytest.mark.skipif(native.compiler() is None, reason="needs a C compiler (gcc) for the native builds")


@pytest.mark.parametrize("spec", ["paper", "random:7", "random:60003"])
def test_lidar_c_equals_numpy(spec):
    layout = arena.load_layout(spec)
    fast, ref = AnalyticLidar(layout, 5.0), AnalyticLidar(layout, 5.0, use_native=False)
    assert fast.native and not ref.native
    rng = np.random.default_rng(len(spec))
    (x0, x1), (y0, y1) = layout.corridor_x, layout.corridor_y
    below_zero = 0
    for k in range(4000):
        # a margin of 1 m: poses outside the corridor take the slab test against each wall
        x, y, yaw = rng.uniform(x0 - 1, x1 + 1), rng.uniform(y0 - 1, y1 + 1), rng.uniform(-4, 4)
        rays = USED_RAYS if k % 2 else ALL_RAYS
        a, b = fast.scan(x, y, yaw, rays), ref.scan(x, y, yaw, rays)
        assert np.array_equal(a, b, equal_nan=True), (x, y, yaw)
        noise = rng.normal(0.0, 0.05, rays.shape) if k % 3 else None
        mm = fast.scan_mm(x, y, yaw, rays, noise)
        assert mm.dtype == np.uint16
        assert np.array_equal(mm, ref.scan_mm(x, y, yaw, rays, noise)), (x, y, yaw)
        if noise is not None:
            clipped = np.rint((b + noise) * contract.MM_PER_M) < 0
            below_zero += int(np.sum(clipped))
            assert np.all(mm[clipped] == 0), (x, y, yaw)
        assert not np.any((mm > contract.LIDAR_MAX_VALID_MM // 2) & (mm != contract.LIDAR_NO_RETURN))
    assert below_zero > 0  # some noisy ranges went below zero, and both read them as 0 mm


def _random_steps(rng, nav):
    scan = np.array([rng.choice([rng.randrange(0, 6000), contract.LIDAR_NO_RETURN]) for _ in range(120)], dtype=np.uint16)
    goal = (rng.randrange(-31416, 31417), rng.choice([rng.randrange(0, 9000), contract.GOAL_BEYOND]),
            rng.randrange(-31416, 31417)) if nav else None
    return scan, rng.randrange(-31416, 31417), goal


@pytest.mark.parametrize("ini, preset", [("nav.ini", "nav-brisk"), ("nav-relu.ini", "nav-brisk"), ("paper.ini", "paper")])
def test_compiled_controller_equals_python(ini, preset):
    task = load_preset(preset)
    cfg = load_neat_config(CONFIGS_DIR / ini if ini != "paper.ini" else PAPER_CONFIG, num_inputs=task.num_inputs)
    g = genomes(cfg, seed=5, count=1)[0]
    if ini == "nav-relu.ini":  # two hidden relu nodes: the table-driven form
        for _ in range(2):
            g.mutate_add_node(cfg.genome_config)
        for key in set(g.nodes) - set(cfg.genome_config.output_keys):
            g.nodes[key].activation = "relu"
    python = NeatController(g, cfg, task, compile_after=None)
    compiled = CompiledController.build(python.plan, task)
    assert python.plan.affine == (ini != "nav-relu.ini")
    rng = random.Random(3)
    for episode in range(3):
        python.reset()
        compiled.reset()
        for step in range(400):
            scan, heading, goal = _random_steps(rng, task.inputs.set == "nav")
            assert compiled.step(scan, heading, goal) == python.step_counts(scan, heading, goal), (episode, step)
            assert compiled.telemetry == python.telemetry


@pytest.mark.slow
def test_episodes_and_switch_to_c():
    """A genome's episodes give the same metrics whether its C takes over after the first
    episode, from the start, or never; the switch happens at an episode's start."""
    from snakeneat import genome_io

    genome, cfg, _text, _task, _arena = genome_io.load_controller(ROOT / "models/nav/best.json")
    task = load_preset("nav-brisk")
    env = SnakeEnv("random:60001", task, range_noise_mm=10)
    runs = {}
    for after in (None, 0, 100):
        ctl = NeatController(genome, cfg, task, compile_after=after)
        runs[after] = [run_episode(env, ctl, seed=s, start_offset=(0.05, -0.03, 4.0 * s))[0] for s in range(2)]
        assert (ctl.compiled is not None) == (after is not None)
    env.close()
    for key in ("steps", "collisions", "fitness", "final_head_pose", "reached_goal"):
        assert [m[key] for m in runs[0]] == [m[key] for m in runs[None]] == [m[key] for m in runs[100]], key


def test_native_off_and_build_errors(tmp_path):
    """SNAKE_NEAT_NATIVE=0 runs the Python forms; a source gcc rejects is one error naming it."""
    code = ("from snakeneat.train.sim import native; from snakeneat.train.sim.lidar import AnalyticLidar; "
            "from snakeneat.train.sim.arena import load_layout; "
            "print(native.compiler(), AnalyticLidar(load_layout('paper'), 5.0).native)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "SNAKE_NEAT_NATIVE": "0", "SNAKE_NEAT_CACHE": str(tmp_path)})
    assert out.stdout.split() == ["None", "False"]
    os.environ["SNAKE_NEAT_CACHE"] = str(tmp_path)
    try:
        with pytest.raises(native.NativeBuildError, match="could not build broken"):
            native.load("int f(void) { return }", "broken")
        lib = native.load("int twice(int x) { return 2 * x; }", "twice")
        assert lib.twice(21) == 42
        assert [p.name.startswith("twice-") for p in (tmp_path / "native").glob("*.so")] == [True]
    finally:
        del os.environ["SNAKE_NEAT_CACHE"]
