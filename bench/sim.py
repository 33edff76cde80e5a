"""``snake-bench sim``: the paper-style simulation path against the training path, side by side.

(a) paper-style: PyBullet's defaults (240 Hz, 50 solver iterations), the paper's walls of 0.5 m cubes, PyBullet ``rayTestBatch``
    over all 360 rays, neat-python's ``FeedForwardNetwork.activate`` (float64);
(b) training: the shipped task preset (60 Hz, 25 solver iterations, analytic 2-D caster over the
    120 used rays) and the controller snake-train evaluates: the genome's exported C compiled
    for the host, with lidar.c (the float32 twin and numpy where there is no gcc; the same bits).
Both drive the same 120-40-2 full_direct genome of the paper config through the same
episode prefix. Then the C forms of the LiDAR and the controller (train/sim/native.py: lidar.c
and the genome's compiled controller.c) against their Python forms, on the shipped
controller's training episode (nominal start, 10 mm range noise): time per step of each and
whether the two episodes are the same. Then where that episode's time goes, split between
the physics (PyBullet's substeps, contacts, motors), the LiDAR, the controller and the rest
of the environment. Then the gait on open ground at
each physics rate: speed at omega 0.5, 1.5, 2.5 and turning rate for each offset placement.
"""

from __future__ import annotations

import dataclasses
import math
import time

import neat
import numpy as np

from snakeneat import SHIPPED_MODEL, contract, genome_io
from snakeneat import task as task_mod
from snakeneat.bench import ROOT
from snakeneat.neat_config import load_neat_config
from snakeneat.train.neat_controller import NeatController
from snakeneat.train.neat_setup import PAPER_CONFIG
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.sim import native
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode
from snakeneat.train.sim.gait import Serpenoid, head_angle_rule, map_outputs
from snakeneat.train.sim.lidar import ALL_RAYS, USED_RAYS, AnalyticLidar, PyBulletLidar
from snakeneat.train.sim.world import World

OMEGAS = (0.5, 1.5, 2.5)


def _paper_genome(seed: int):
    cfg = load_neat_config(PAPER_CONFIG)
    pop = neat.Population(cfg, seed=seed)
    return pop.population[min(pop.population)], cfg


def control_loop_rate(task, path: str, genome, neat_config, steps: int) -> dict:
    """Control steps per second of one path over ``steps`` steps of the paper arena."""
    layout = arena_mod.load_layout("paper")
    world = World(layout, task, wall_geometry="cubes" if path == "paper" else "boxes")
    max_mm = task.lidar.max_range_mm
    if path == "paper":
        lidar = PyBulletLidar(world.client, task.lidar.max_range_m, task.lidar.mount_height_m, world.snake)
        net = neat.nn.FeedForwardNetwork.create(genome, neat_config)
        gait = Serpenoid(task.gait, world.robot.num_joints, task.physics.control_period_s)
    else:
        lidar = AnalyticLidar(layout, task.lidar.max_range_m)
        controller = NeatController(genome, neat_config, task, compile_after=0)  # what snake-train evaluates
    state = world._state(frozenset())
    t0 = time.perf_counter()
    for _ in range(steps):
        heading = contract.heading_counts(state.heading_rad)
        if path == "paper":
            scan = contract.ranges_to_mm(lidar.scan(*state.head_xy, state.head_yaw_rad, ALL_RAYS), task.lidar.max_range_m)
            x = contract.scan_to_inputs(contract.used_rays(scan), max_mm)
            o1, o2 = net.activate(x.astype(np.float64).tolist())
            omega, phi0 = map_outputs(float(o1), float(o2), task.mapping)
            phi0 = head_angle_rule(phi0, heading * contract.HEADING_LSB_RAD, task.head_angle)
            counts = contract.servo_counts(gait.step(omega, phi0))
        else:
            scan = contract.ranges_to_mm(lidar.scan(*state.head_xy, state.head_yaw_rad, USED_RAYS), task.lidar.max_range_m)
            counts = controller.step_counts(scan, heading)
        state = world.apply_servo_counts(counts)
    dt = time.perf_counter() - t0
    world.close()
    return {"steps": steps, "seconds": dt, "steps_per_s": steps / dt, "ms_per_step": 1e3 * dt / steps}


def _timed(obj, name: str, totals: dict, key: str) -> None:
    """Wrap ``obj.name`` so that its wall time adds up in ``totals[key]``."""
    inner = getattr(obj, name)

    def call(*args):
        t0 = time.perf_counter()
        try:
            return inner(*args)
        finally:
            totals[key] += time.perf_counter() - t0
    setattr(obj, name, call)


def _training_episode(model: str, use_native: bool):
    """The shipped controller's env and controller as training runs them: 10 mm range noise,
    the C forms from the first step (``use_native``) or never."""
    genome, neat_config, _text, task_dict, _arena = genome_io.load_controller(ROOT / model)
    task = task_mod.from_dict(task_dict, model)
    env = SnakeEnv("paper", task, range_noise_mm=10)
    if not use_native:
        env.lidar = AnalyticLidar(env.layout, task.lidar.max_range_m, use_native=False)
    return env, NeatController(genome, neat_config, task, compile_after=0 if use_native else None)


def native_speedup(model: str = SHIPPED_MODEL, repeats: int = 5) -> dict:
    """Time per step of the training episode with the C forms against without, interleaved,
    the least disturbed of ``repeats`` each (half a second an episode: five, so that a burst
    of load from elsewhere does not decide it); and whether the episodes are the same."""
    best: dict[bool, float] = {}
    metrics: dict[bool, dict] = {}
    for _ in range(repeats):
        for use_native in (True, False):
            env, controller = _training_episode(model, use_native)
            t0 = time.perf_counter()
            m, _ = run_episode(env, controller, seed=0)
            per_step = (time.perf_counter() - t0) / m["steps"]
            env.close()
            best[use_native] = min(best.get(use_native, per_step), per_step)
            metrics[use_native] = {k: m[k] for k in ("steps", "collisions", "fitness", "final_head_pose")}
    return {"model": model, "repeats": repeats, "ms_per_step_native": 1e3 * best[True],
            "ms_per_step_python": 1e3 * best[False], "ratio": best[False] / best[True],
            "identical": metrics[True] == metrics[False], "steps": metrics[True]["steps"]}


def episode_split(model: str = SHIPPED_MODEL, repeats: int = 3) -> dict:
    """Where one training episode's wall time goes (the least disturbed of ``repeats``)."""
    env, controller = _training_episode(model, native.compiler() is not None)
    totals = dict.fromkeys(("physics", "lidar", "controller"), 0.0)
    _timed(env.world, "apply_servo_counts", totals, "physics")
    _timed(env, "scan_used_mm", totals, "lidar")
    _timed(controller, "step_counts", totals, "controller")
    best: dict = {}
    for _ in range(repeats):
        totals.update(dict.fromkeys(totals, 0.0))
        t0 = time.perf_counter()
        m, _ = run_episode(env, controller, seed=0)
        wall = time.perf_counter() - t0
        if not best or wall < best["seconds"]:
            best = {"seconds": wall, "steps": m["steps"], **{f"{k}_share": v / wall for k, v in totals.items()}}
    env.close()
    best["environment_share"] = 1.0 - sum(best[f"{k}_share"] for k in totals)
    best["ms_per_step"] = 1e3 * best["seconds"] / best["steps"]
    best["model"], best["repeats"], best["native"] = model, repeats, native.compiler() is not None
    return best


def _open_layout() -> arena_mod.Layout:
    base = arena_mod.load_layout("paper")
    return dataclasses.replace(base, name="open", cylinders=(), corridor_x=(-40.0, 40.0), corridor_y=(-40.0, 40.0),
                               start=(0.0, 0.0), goal=(0.0, 39.0))


def gait_measure(task, omega: float, phi0: float, periods: int = 3) -> tuple[float, float]:
    """Speed (m/s) of the centroid and turning rate (deg/s, anticlockwise +) on open ground,
    measured over whole gait periods after one period of settling."""
    world = World(_open_layout(), task)
    gait = Serpenoid(task.gait, world.robot.num_joints, task.physics.control_period_s)
    dt = task.physics.control_period_s
    n = max(1, round(2 * math.pi / omega / dt))
    for _ in range(n):
        state = world.apply_servo_counts(contract.servo_counts(gait.step(omega, phi0)))
    c0 = np.array(state.centroid_xy)
    headings = [state.heading_rad]
    for _ in range(periods * n):
        state = world.apply_servo_counts(contract.servo_counts(gait.step(omega, phi0)))
        headings.append(state.heading_rad)
    world.close()
    t = periods * n * dt
    turned = np.unwrap(headings)
    return float(np.linalg.norm(np.array(state.centroid_xy) - c0) / t), float(math.degrees(turned[-1] - turned[0]) / t)


def run(steps: int = 200, seed: int = 1, repeats: int = 3, log=print) -> dict:
    training = task_mod.load_preset("paper")
    # the paper's simulation: PyBullet's defaults (240 Hz, 50 solver iterations)
    paper_physics = {"physics_hz": 240, "solver_iterations": 50}
    paper_style = training.replace(physics=paper_physics, lidar={"backend": "pybullet"})
    genome, neat_config = _paper_genome(seed)
    log(f"control loop: {steps} steps of the paper arena, each path in turn, best of {repeats}")
    # interleaved repeats, best of each: load from other processes on a shared machine only
    # ever slows a repeat down, so the fastest is the least disturbed
    runs_a, runs_b = [], []
    for _ in range(repeats):
        runs_a.append(control_loop_rate(paper_style, "paper", genome, neat_config, steps))
        runs_b.append(control_loop_rate(training, "training", genome, neat_config, steps))
    a = dict(min(runs_a, key=lambda r: r["seconds"]), repeats=repeats)
    b = dict(min(runs_b, key=lambda r: r["seconds"]), repeats=repeats)
    out = {
        "benchmark": "sim",
        "paper_style": dict(a, physics_hz=240, solver_iterations=50, lidar="pybullet rayTestBatch, 360 rays",
                            network="neat-python activate (float64)",
                            walls="0.5 m cubes"),
        "training": dict(b, physics_hz=training.physics.physics_hz, solver_iterations=training.physics.solver_iterations,
                         lidar="analytic 2-D caster, 120 rays",
                         network="the exported controller.c compiled for the host" if native.compiler()
                         else "folded float32 + the export's controller layer",
                         walls="one box per side"),
        "ratio": b["steps_per_s"] / a["steps_per_s"],
        "gait": {},
    }
    log(f"  paper-style {a['steps_per_s']:.0f} steps/s, training {b['steps_per_s']:.0f} steps/s, ratio {out['ratio']:.1f}x")
    if native.compiler() is not None:
        fast = native_speedup(repeats=max(repeats, 5))
        out["native"] = fast
        log(f"  the C forms of LiDAR and controller: {fast['ms_per_step_native']:.2f} ms/step against "
            f"{fast['ms_per_step_python']:.2f} ms/step in Python, {fast['ratio']:.2f}x; the same episode: {fast['identical']}")
    split = episode_split(repeats=repeats)
    out["episode_split"] = split
    log(f"  one training episode ({split['model']}, nominal start, {'C' if split['native'] else 'Python'} forms): {split['steps']} steps, "
        f"{split['ms_per_step']:.2f} ms/step; physics {100 * split['physics_share']:.0f}%, LiDAR "
        f"{100 * split['lidar_share']:.0f}%, controller {100 * split['controller_share']:.0f}%, "
        f"the rest {100 * split['environment_share']:.0f}%")
    log("gait on open ground, the paper-style physics (240 Hz, 50 iterations) against the training physics")
    ref240 = training.replace(physics=paper_physics)
    speeds = []
    for omega in OMEGAS:
        s240, _ = gait_measure(ref240, omega, 0.0)
        s, _ = gait_measure(training, omega, 0.0)
        dev = (s - s240) / s240
        speeds.append({"omega": omega, "speed_240hz_m_s": s240, "speed_training_m_s": s, "deviation": dev})
        log(f"  omega {omega}: {s240:.3f} m/s at 240 Hz, {s:.3f} m/s at {training.physics.physics_hz} Hz ({100 * dev:+.1f}%)")
    out["gait"]["speed"] = speeds
    out["gait"]["speed_within_10pct"] = all(abs(r["deviation"]) <= 0.10 for r in speeds)
    turning = []
    for placement, scale, phi0s in (("head", 1.0, (-1.0, 1.0)), ("all", 1.0, (-0.3, 0.3)), ("travel", 1.0, (-0.3, 0.3))):
        for phi0 in phi0s:
            row = {"offset_joints": placement, "phi0": phi0}
            for label, t in (("240hz", ref240), ("training", training)):
                t = t.replace(gait={"offset_joints": placement, "offset_scale": scale})
                row[f"turn_{label}_deg_s"] = gait_measure(t, 2.0, phi0)[1]
            turning.append(row)
            log(f"  phi0 {phi0:+.1f} on {placement}: {row['turn_240hz_deg_s']:+.1f} deg/s at 240 Hz, "
                f"{row['turn_training_deg_s']:+.1f} deg/s at {training.physics.physics_hz} Hz (omega 2.0)")
    out["gait"]["turning"] = turning
    return out
