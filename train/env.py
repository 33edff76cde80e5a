"""``SnakeEnv``: the paper's task as a ``gymnasium.Env`` (registered as ``SnakeNeat-v0``)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from snakeneat import contract
from snakeneat.train import arena as arena_mod
from snakeneat.train import config as config_mod
from snakeneat.train.collisions import CollisionCounter
from snakeneat.train.fitness import step_terms
from snakeneat.train.gait import Serpenoid, head_angle_rule
from snakeneat.train.lidar import USED_RAYS, AnalyticLidar, PyBulletLidar
from snakeneat.train.world import BodyState, World


class SnakeEnv(gym.Env):
    """A planar 8-joint wheeled snake steering a serpenoid gait through cylinders to a beacon.

    ## Description
    The paper's task (Sinha et al., NEAT for obstacle-avoiding snake control): the snake
    starts at the layout's start facing the goal axis (+y) and must reach the beacon
    through staggered rows of cylinders, inside a walled corridor.

    ## Action Space
    ``Box([0.5, -1], [2.5, 1], float64)``: the gait's frequency omega (rad/s) and offset
    phi0 (rad), the outputs of the paper's equations (omega) and (phi). The head-angle rule
    of the task config may override phi0 (``info["phi0_applied"]``). Out-of-range or
    non-finite actions raise ``ValueError``.

    ## Observation Space
    ``Dict``: ``scan_mm`` uint16 (120,), the used rays (every third of 360, ray 0 forward,
    anticlockwise) in millimetres, 0xFFFF for no return; ``heading`` int16 (1,), the body
    heading about the goal axis in 1e-4 rad (what BODY_HEADING carries on the bus).

    ## Rewards
    The paper's per-step fitness: progress + corridor + collision + living terms (each in
    ``info["terms"]``), plus ``goal_bonus`` on reaching the goal.

    ## Starting State
    Head at the layout's start, body straight behind it; ``start_jitter=(metres, degrees)``
    draws a uniform offset of the start position and yaw from ``np_random`` at each reset;
    ``reset(options={"start_offset": (dx_m, dy_m, dyaw_deg)})`` sets one instead.

    ## Episode End
    Terminated: the head within the goal radius (``goal_radius="train"``: 1.5 m, ``"eval"``:
    0.5 m), or more than ``max_collisions`` collision events. Truncated: ``max_steps``
    control steps, or the optional no-progress cutoff.

    ## Arguments
    ``arena`` (a layout name, ``random:SEED``, a file path, or a ``Layout``), ``task`` (a
    ``TaskConfig`` or a preset name), ``goal_radius``, ``start_jitter``, ``max_collisions``
    (training's stricter limit; None: the task's).
    """

    metadata = {"render_modes": [], "render_fps": 12}

    def __init__(self, arena: str | arena_mod.Layout = "paper", task: str | config_mod.TaskConfig = "paper",
                 goal_radius: str | float = "train", start_jitter: tuple[float, float] = (0.0, 0.0),
                 visuals: bool = False, max_collisions: int | None = None):
        self.layout = arena if isinstance(arena, arena_mod.Layout) else arena_mod.load_layout(arena)
        self.task = task if isinstance(task, config_mod.TaskConfig) else config_mod.load_preset(task)
        ep = self.task.episode
        self.goal_radius_m = {"train": ep.goal_radius_train_m, "eval": ep.goal_radius_eval_m}.get(goal_radius, goal_radius)
        if not isinstance(self.goal_radius_m, (int, float)):
            raise ValueError(f"goal_radius must be 'train', 'eval' or metres, not {goal_radius!r}")
        self.max_collisions = ep.max_collisions if max_collisions is None else max_collisions
        self.start_jitter = start_jitter
        self.world = World(self.layout, self.task, visuals=visuals)
        self.gait = Serpenoid(self.task.gait, self.world.robot.num_joints, self.task.physics.control_period_s)
        self.collisions = CollisionCounter(self.task.collision.separation_s)
        if self.task.lidar.backend == "analytic":
            self.lidar = AnalyticLidar(self.layout, self.task.lidar.max_range_m)
        else:
            self.lidar = None  # built on reset: it needs the snake's body id
        self.observation_space = gym.spaces.Dict({
            "scan_mm": gym.spaces.Box(0, contract.LIDAR_NO_RETURN, (contract.LIDAR_USED_RAYS,), np.uint16),
            "heading": gym.spaces.Box(-contract.HEADING_LIMIT_COUNTS, contract.HEADING_LIMIT_COUNTS, (1,), np.int16),
        })
        m = self.task.mapping
        self.action_space = gym.spaces.Box(np.array([m.a, -1.0]), np.array([m.a + m.b, 1.0]), dtype=np.float64)
        self.state: BodyState | None = None

    # -- gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        jp, jy = self.start_jitter
        offset = (0.0, 0.0, 0.0)
        if options and "start_offset" in options:
            dx, dy, dyaw_deg = (float(v) for v in options["start_offset"])
            offset = (dx, dy, math.radians(dyaw_deg))
        elif jp or jy:
            offset = (float(self.np_random.uniform(-jp, jp)), float(self.np_random.uniform(-jp, jp)),
                      math.radians(float(self.np_random.uniform(-jy, jy))))
        self.state = self.world.reset(offset)
        if self.task.lidar.backend == "pybullet":
            self.lidar = PyBulletLidar(self.world.client, self.task.lidar.max_range_m,
                                       self.task.lidar.mount_height_m, self.world.snake)
        self.gait.reset()
        self.collisions.reset()
        self.steps = 0
        self.fitness = 0.0
        self._y_history: list[float] = [self.state.centroid_xy[1]]
        return self._observe(), self._info(None, None, None, None)

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action must be two finite numbers (omega, phi0), not {action!r}")
        if not self.action_space.contains(a):
            raise ValueError(f"action {a.tolist()} is outside {self.action_space}")
        omega, phi0 = float(a[0]), float(a[1])
        heading = contract.heading_counts(self.state.heading_rad) * contract.HEADING_LSB_RAD
        phi0_applied = head_angle_rule(phi0, heading, self.task.head_angle)
        counts = contract.servo_counts(self.gait.step(omega, phi0_applied))
        return self.step_servo_counts(counts, omega=omega, phi0=phi0_applied)

    def step_servo_counts(self, counts: list[int], omega: float | None = None, phi0: float | None = None):
        """One control step from servo counts directly (an exported controller's own output)."""
        prev = self.state
        t_prev = self.world.t_s
        self.state = self.world.apply_servo_counts(counts)
        self.steps += 1
        new_events = self.collisions.update(self.world.t_s, self.state.touched, t_prev)
        gy = self.layout.goal[1]
        terms = step_terms(self.task.fitness, gy - prev.centroid_xy[1], gy - self.state.centroid_xy[1],
                           self.state.head_xy[0], new_events > 0)
        reward = terms.total
        reached = self.goal_distance_m() <= self.goal_radius_m
        if reached:
            reward += self.task.fitness.goal_bonus
        self.fitness += reward
        ep = self.task.episode
        terminated = reached or self.collisions.count > self.max_collisions
        self._y_history.append(self.state.centroid_xy[1])
        truncated = self.steps >= ep.max_steps
        w = ep.no_progress_window_steps
        if w and self.steps >= w and self._y_history[-1] - self._y_history[-1 - w] < ep.no_progress_min_m:
            truncated = True
        return self._observe(), reward, terminated, truncated and not terminated, self._info(terms, counts, omega, phi0, reached)

    def close(self):
        self.world.close()

    # -- helpers ---------------------------------------------------------------------------
    def goal_distance_m(self) -> float:
        hx, hy = self.state.head_xy
        return math.hypot(self.layout.goal[0] - hx, self.layout.goal[1] - hy)

    def scan_used_mm(self) -> np.ndarray:
        """The 120 used rays from the head, quantised as the sensor reports them."""
        hx, hy = self.state.head_xy
        ranges = self.lidar.scan(hx, hy, self.state.head_yaw_rad, USED_RAYS)
        return contract.ranges_to_mm(ranges, self.task.lidar.max_range_m)

    def _observe(self) -> dict[str, np.ndarray]:
        return {"scan_mm": self.scan_used_mm(),
                "heading": np.array([contract.heading_counts(self.state.heading_rad)], dtype=np.int16)}

    def _info(self, terms, counts, omega, phi0, reached=False) -> dict[str, Any]:
        s = self.state
        return {
            "head_pose": (s.head_xy[0], s.head_xy[1], s.head_yaw_rad),
            "centroid_xy": s.centroid_xy,
            "heading_rad": s.heading_rad,
            "collisions": self.collisions.count,
            "touched": sorted(s.touched),
            "terms": None if terms is None else {"progress": terms.progress, "corridor": terms.corridor,
                                                 "collision": terms.collision, "living": terms.living},
            "fitness": self.fitness,
            "reached_goal": reached,
            "omega": omega,
            "phi0_applied": phi0,
            "servo_counts": counts,
            "steps": self.steps,
        }


gym.register(id="SnakeNeat-v0", entry_point="snakeneat.train.env:SnakeEnv")
