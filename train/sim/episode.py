"""Run one episode of a controller in a ``SnakeEnv`` and report the paper's metrics."""

from __future__ import annotations

import dataclasses
import math
import statistics
from typing import Protocol, cast

import numpy as np

from snakeneat.train.sim.env import SnakeEnv, draw_start


class Controller(Protocol):
    """A controller whose (omega, phi0) the simulator's own gait turns into servo commands."""

    name: str

    def reset(self) -> None: ...

    def act(self, scan_mm: np.ndarray, heading_counts: int, goal: tuple[int, int, int]) -> tuple[float, float]: ...


class CountsController(Protocol):
    """An exported controller: servo counts out, the gait its own (run_episode bypasses the
    simulator's); ``telemetry`` is its (omega, phi0)."""

    name: str

    def reset(self) -> None: ...

    def step_counts(self, scan_mm: np.ndarray, heading_counts: int, goal: tuple[int, int, int]) -> list[int]: ...

    @property
    def telemetry(self) -> tuple[float, float]: ...

@dataclasses.dataclass
class Trace:
    """Per-step record of an episode, for the figures."""

    t_s: list[float] = dataclasses.field(default_factory=list)
    head_xy: list[tuple[float, float]] = dataclasses.field(default_factory=list)
    centroid_xy: list[tuple[float, float]] = dataclasses.field(default_factory=list)
    head_yaw_rad: list[float] = dataclasses.field(default_factory=list)
    omega: list[float] = dataclasses.field(default_factory=list)
    phi0: list[float] = dataclasses.field(default_factory=list)
    goal_distance_m: list[float] = dataclasses.field(default_factory=list)
    torques_nm: list[list[float]] = dataclasses.field(default_factory=list)
    link_xy: list[np.ndarray] = dataclasses.field(default_factory=list)
    frames: list[tuple[float, np.ndarray]] = dataclasses.field(default_factory=list)


def run_episode(env: SnakeEnv, controller: Controller | CountsController, seed: int | None = None, record: bool = False,
                start_offset: tuple[float, float, float] | None = None, render_every: int = 0):
    """Returns (metrics dict, Trace or None). ``start_offset``: (dx m, dy m, dyaw deg);
    ``render_every``: with ``record``, an off-screen frame every that many steps."""
    obs, info = env.reset(seed=seed, options={"start_offset": start_offset} if start_offset is not None else None)
    controller.reset()
    trace = Trace() if record else None
    path_m = 0.0
    prev = env.state.centroid_xy
    # an exported controller: servo counts out
    counts_ctrl = cast(CountsController, controller) if hasattr(controller, "step_counts") else None
    act_ctrl = cast(Controller, controller)
    while True:
        if counts_ctrl is not None:
            counts = counts_ctrl.step_counts(obs["scan_mm"], int(obs["heading"][0]), _goal(obs))
            obs, _reward, terminated, truncated, info = env.step_servo_counts(counts, *counts_ctrl.telemetry)
        else:
            omega, phi0 = act_ctrl.act(obs["scan_mm"], int(obs["heading"][0]), _goal(obs))
            obs, _reward, terminated, truncated, info = env.step((omega, phi0))
        c = env.state.centroid_xy
        path_m += math.hypot(c[0] - prev[0], c[1] - prev[1])
        prev = c
        if trace is not None:
            _record(trace, env, info)
            if render_every and env.steps % render_every == 0:
                trace.frames.append((env.world.t_s, env.world.render()))
        if terminated or truncated:
            break
    return episode_metrics(env, controller.name, info, path_m), trace


def _goal(obs) -> tuple[int, int, int]:
    b, d, y = obs["goal"]
    return int(b), int(d), int(y)


def episode_metrics(env: SnakeEnv, name: str, info: dict | None, path_m: float) -> dict:
    """The paper's metrics of the episode ``env`` has run so far (``info`` of its last step)."""
    hx, hy, yaw = info["head_pose"] if info else (*env.state.head_xy, env.state.head_yaw_rad)
    ph = env.task.physics
    return {
        "controller": name,
        "arena": env.layout.name,
        "reached_goal": bool(info and info["reached_goal"]),
        "steps": env.steps,
        "sim_time_s": env.steps * ph.control_period_s,
        "routing_time_10ms_s": env.steps * ph.routing_step_s,
        "collisions": env.collisions.count,
        "collision_segments": list(env.collision_segments),
        "collision_obstacles": [list(key) for key in env.collision_obstacles],
        "fitness": env.fitness,
        "final_distance_m": env.goal_distance_m(),
        "path_length_m": path_m,
        "final_head_pose": [hx, hy, yaw],
    }


def outcome(runs: list[dict]) -> dict:
    """Goals reached over episodes of one controller, with their mean steps and collisions."""
    return {"reached": sum(r["reached_goal"] for r in runs), "runs": len(runs),
            "steps_mean": statistics.fmean(r["steps"] for r in runs),
            "collisions_mean": statistics.fmean(r["collisions"] for r in runs)}


def _record(trace: Trace, env: SnakeEnv, info: dict) -> None:
    s = env.state
    trace.t_s.append(env.world.t_s)
    trace.head_xy.append(s.head_xy)
    trace.centroid_xy.append(s.centroid_xy)
    trace.head_yaw_rad.append(s.head_yaw_rad)
    trace.omega.append(info["omega"])
    trace.phi0.append(info["phi0_applied"])
    trace.goal_distance_m.append(env.goal_distance_m())
    trace.torques_nm.append(env.world.joint_states()[1])
    trace.link_xy.append(s.link_xy.copy())


def jittered_start(seed: int, jitter: tuple[float, float]) -> tuple[float, float, float]:
    """The start offset (dx m, dy m, dyaw deg) of episode ``seed``: uniform within ``jitter``
    (metres, degrees), the same for every controller run on that seed."""
    return draw_start(np.random.default_rng(seed), jitter)


def failure(m: dict, max_collisions: int) -> str | None:
    """How an episode failed: "collisions" (ended on the collision limit), "timeout" (the step
    limit or the no-progress cutoff), or None when it reached the goal."""
    if m["reached_goal"]:
        return None
    return "collisions" if m["collisions"] > max_collisions else "timeout"


def representative(runs: list[dict]) -> dict[str, int]:
    """Which runs a figure should show, by index: the successful run of median steps, and a
    typical failure (of the most common kind, median steps among those). ``runs`` carry
    ``reached_goal``, ``steps`` and ``failure``."""
    out = {}
    ok = sorted((k for k, r in enumerate(runs) if r["reached_goal"]), key=lambda k: runs[k]["steps"])
    if ok:
        out["median success"] = ok[(len(ok) - 1) // 2]
    bad = [k for k, r in enumerate(runs) if not r["reached_goal"]]
    if bad:
        kind = statistics.mode(runs[k]["failure"] for k in bad)
        same = sorted((k for k in bad if runs[k]["failure"] == kind), key=lambda k: runs[k]["steps"])
        out[f"typical failure ({kind})"] = same[(len(same) - 1) // 2]
    return out
