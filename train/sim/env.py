"""``SnakeEnv``: the paper's task as a ``gymnasium.Env`` (registered as ``SnakeNeat-v1``)."""

from __future__ import annotations

import collections
import math
from typing import Any

import gymnasium as gym
import numpy as np

from snakeneat import contract
from snakeneat import task as config_mod
from snakeneat.export.runtime import layer_of
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.sim.collisions import CollisionCounter
from snakeneat.train.sim.fitness import step_terms
from snakeneat.train.sim.lidar import USED_RAYS, AnalyticLidar, PyBulletLidar
from snakeneat.train.sim.perturb import Episode as PerturbedEpisode
from snakeneat.train.sim.perturb import Perturbations
from snakeneat.train.sim.world import BodyState, World


def draw_start(rng: np.random.Generator, jitter: tuple[float, float]) -> tuple[float, float, float]:
    """A start offset (dx m, dy m, dyaw deg), uniform within ``jitter`` (metres, degrees)."""
    m, deg = jitter
    return float(rng.uniform(-m, m)), float(rng.uniform(-m, m)), float(rng.uniform(-deg, deg))


class SnakeEnv(gym.Env):
    """A planar 8-joint wheeled snake steering a serpenoid gait through cylinders to a beacon.

    ## Description
    The paper's task (Sinha et al., NEAT for obstacle-avoiding snake control): the snake
    starts at the layout's start facing the goal axis (+y) and must reach the beacon
    through staggered rows of cylinders, inside a walled corridor.

    ## Action Space
    ``Box([a, -1], [a + b, 1], float64)`` (a = 0.5, b = 2 in both presets):

    | index | action | unit | range |
    | --- | --- | --- | --- |
    | 0 | gait frequency omega | rad/s | [a, a + b] |
    | 1 | steering offset phi0, before ``gait.offset_scale`` | rad | [-1, 1] |

    The step runs the deployed controller's own gait (the export's float32 controller layer,
    ``gait_step`` of the twin, computing what the C computes): the task's head-angle rule
    and slew limit may change phi0 (``info["phi0_applied"]``), then the serpenoid and the
    servo quantisation. Out-of-range or non-finite actions raise ``ValueError``.

    ## Observation Space
    ``Dict``, in the units the bus carries (the deployment contract, snakeneat/contract.py):

    | key | dtype, shape | entry | unit |
    | --- | --- | --- | --- |
    | ``scan_mm`` | uint16 (120,) | the used LiDAR rays, every third of 360, ray 0 forward, anticlockwise | mm, 0xFFFF = no return |
    | ``heading`` | int16 (1,) | the body heading about the goal axis (BODY_HEADING) | 1e-4 rad |
    | ``goal`` | int32 (3,) | [0] goal bearing relative to the body heading, anticlockwise | 1e-4 rad |
    | | | [1] goal distance from the head | mm, 0xFFFF = beyond |
    | | | [2] head yaw relative to the body heading (GOAL_VECTOR) | 1e-4 rad |

    ``range_noise_mm`` adds Gaussian noise of that standard deviation to every range before
    it is quantised (drawn from ``np_random``: seeded by ``reset(seed=...)``).

    ``perturbations`` (train/sim/perturb.py) draws each episode's perturbation of the robot
    from the reset's seed: robot constants, actuation latency, goal-vector bias and noise,
    dead rays; ``info["perturbation"]`` is what was drawn. ``reset(options={"perturbation":
    episode})`` sets one instead.

    ## Rewards
    The paper's per-step fitness (``info["terms"]``), weights from the task's ``[fitness]``:

    | term | per step | weight (paper) |
    | --- | --- | --- |
    | progress | beta_p * max(dy, -epsilon), dy the centroid's gain toward the goal (m) | beta_p 20, epsilon 0.005 m |
    | corridor | -beta_c * distance of the head outside [x_min, x_max] (m) | beta_c 3, [-0.5, 3.5] |
    | collision | -gamma on each new collision event | gamma 20 |
    | living | +lambda | lambda 0.05 |
    | goal | +goal_bonus on reaching the goal | 2000 |

    ## Starting State
    Head at the layout's start, body straight behind it; ``start_jitter=(metres, degrees)``
    draws a uniform offset of the start position and yaw from ``np_random`` at each reset;
    ``reset(options={"start_offset": (dx_m, dy_m, dyaw_deg)})`` sets one instead.

    ## Episode End
    Terminated: the head within the goal radius (``goal_radius="train"`` or ``"eval"``: the
    task's, 1.5 m / 0.5 m in ``paper``), or more than the task's ``episode.max_collisions``
    collision events.
    Truncated: the task's ``max_steps`` control steps (also given to ``gymnasium.make`` as
    ``max_episode_steps``), or the optional no-progress cutoff.

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns an off-screen RGB image (H, W, 3) of the
    snake from above and behind (PyBullet's TinyRenderer, no display needed).

    ## Arguments
    ``arena`` (a layout name, ``random:SEED``, a file path, or a ``Layout``), ``task`` (a
    ``TaskConfig`` or a preset name), ``goal_radius``, ``start_jitter``, ``range_noise_mm``,
    ``render_mode``.

    ## Version History
    * v1: a LiDAR range that the range noise pushes below zero reads 0 mm (an obstacle at the
      sensor); v0 wrapped it modulo 2^16 to about 65,529 mm, which the network reads as
      "nothing there" (snakeneat/contract.py ``ranges_to_mm``, train/sim/lidar.c).
    * v0: the first version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 12}

    def __init__(self, arena: str | arena_mod.Layout = "paper", task: str | config_mod.TaskConfig = "paper",
                 goal_radius: str | float = "train", start_jitter: tuple[float, float] = (0.0, 0.0),
                 visuals: bool = False, range_noise_mm: float = 0.0,
                 render_mode: str | None = None, perturbations: Perturbations | None = None):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, not {render_mode!r}")
        self.render_mode = render_mode
        visuals = visuals or render_mode is not None
        self.layout = arena if isinstance(arena, arena_mod.Layout) else arena_mod.load_layout(arena)
        self.task = task if isinstance(task, config_mod.TaskConfig) else config_mod.load_preset(task)
        ep = self.task.episode
        radii = {"train": ep.goal_radius_train_m, "eval": ep.goal_radius_eval_m}
        radius = radii.get(goal_radius) if isinstance(goal_radius, str) else goal_radius
        if not isinstance(radius, (int, float)):
            raise ValueError(f"goal_radius must be 'train', 'eval' or metres, not {goal_radius!r}")
        self.goal_radius_m = float(radius)
        self.max_collisions = ep.max_collisions
        self.start_jitter = start_jitter
        if range_noise_mm < 0:
            raise ValueError(f"range_noise_mm must be 0 or more, not {range_noise_mm}")
        self.range_noise_m = range_noise_mm / contract.MM_PER_M
        self.perturbations = perturbations if perturbations is not None and not perturbations.none else None
        self.perturbation: PerturbedEpisode | None = None
        self._pending: collections.deque = collections.deque()
        self.world = World(self.layout, self.task, visuals=visuals)
        # one step path, the deployed one: the export's own controller layer (float32, as the C)
        self._layer_module = layer_of(self.task)
        self.collisions = CollisionCounter(self.task.collision.separation_s)
        if self.task.lidar.backend == "analytic":
            self.lidar = AnalyticLidar(self.layout, self.task.lidar.max_range_m)
        else:
            self.lidar = None  # built on reset: it needs the snake's body id
        self.observation_space = gym.spaces.Dict({
            "scan_mm": gym.spaces.Box(0, contract.LIDAR_NO_RETURN, (contract.LIDAR_USED_RAYS,), np.uint16),
            "heading": gym.spaces.Box(-contract.HEADING_LIMIT_COUNTS, contract.HEADING_LIMIT_COUNTS, (1,), np.int16),
            "goal": gym.spaces.Box(np.array([-contract.HEADING_LIMIT_COUNTS, 0, -contract.HEADING_LIMIT_COUNTS]),
                                   np.array([contract.HEADING_LIMIT_COUNTS, contract.GOAL_BEYOND, contract.HEADING_LIMIT_COUNTS]),
                                   (3,), np.int32),
        })
        m = self.task.mapping
        self.action_space = gym.spaces.Box(np.array([m.a, -1.0]), np.array([m.a + m.b, 1.0]), dtype=np.float64)
        self.state: BodyState = None  # type: ignore[assignment]  # set by reset(), before any step

    # -- gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        offset = (0.0, 0.0, 0.0)
        if options and "start_offset" in options:
            dx, dy, dyaw_deg = (float(v) for v in options["start_offset"])
            offset = (dx, dy, math.radians(dyaw_deg))
        elif any(self.start_jitter):
            dx, dy, dyaw_deg = draw_start(self.np_random, self.start_jitter)
            offset = (dx, dy, math.radians(dyaw_deg))
        if options and "perturbation" in options:
            self.perturbation = options["perturbation"]
        elif self.perturbations is not None:
            draw_seed = seed if seed is not None else int(self.np_random.integers(2**31))
            self.perturbation = self.perturbations.draw(draw_seed, self.task.robot)
        else:
            self.perturbation = None
        pert = self.perturbation
        self.state = self.world.reset(offset, robot=pert.robot if pert else None)
        # actuation latency: the commands of the last k steps, oldest first; the servos start straight
        self._pending = collections.deque([[0] * contract.NUM_JOINTS] * (pert.latency_steps if pert else 0))
        if self.task.lidar.backend == "pybullet":
            self.lidar = PyBulletLidar(self.world.client, self.task.lidar.max_range_m,
                                       self.task.lidar.mount_height_m, self.world.snake)
        self._layer = self._layer_module.Controller(net=lambda x: (0.0, 0.0))  # its gait; the network is the caller's
        self.collisions.reset()
        self.collision_segments: list[int] = []  # per collision event, the segment that began it (0 = head)
        self.collision_obstacles: list[tuple[str, int]] = []  # per collision event, what was hit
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
        counts = self._layer.gait_step(float(a[0]), float(a[1]), contract.heading_counts(self.state.heading_rad))
        return self.step_servo_counts(counts, omega=self._layer.omega, phi0=self._layer.phi0)

    def step_servo_counts(self, counts: list[int], omega: float | None = None, phi0: float | None = None):
        """One control step from servo counts directly (an exported controller's own output)."""
        prev = self.state
        t_prev = self.world.t_s
        applied = counts
        if self._pending:
            self._pending.append(list(counts))
            applied = self._pending.popleft()
        self.state = self.world.apply_servo_counts(applied)
        self.steps += 1
        new = self.collisions.update(self.world.t_s, self.state.touched, t_prev)
        for key in new:
            self.collision_segments.append(self.state.touched_by[key])
            self.collision_obstacles.append(key)
        new_events = len(new)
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

    def render(self):
        """``render_mode="rgb_array"``: the snake from above and behind, an RGB uint8 image."""
        if self.render_mode == "rgb_array":
            return self.world.render()
        return None

    def close(self):
        self.world.close()

    # -- helpers ---------------------------------------------------------------------------
    def goal_distance_m(self) -> float:
        hx, hy = self.state.head_xy
        return math.hypot(self.layout.goal[0] - hx, self.layout.goal[1] - hy)

    def scan_used_mm(self) -> np.ndarray:
        """The 120 used rays from the head, quantised as the sensor reports them."""
        hx, hy = self.state.head_xy
        noise = self.np_random.normal(0.0, self.range_noise_m, USED_RAYS.shape) if self.range_noise_m else None
        scan = self.lidar.scan_mm(hx, hy, self.state.head_yaw_rad, USED_RAYS, noise)
        if self.perturbation is not None and self.perturbation.dead_rays:
            scan[list(self.perturbation.dead_rays)] = contract.LIDAR_NO_RETURN
        return scan

    def goal_vector(self) -> tuple[int, int, int]:
        """GOAL_VECTOR as the robot's localisation would give it, from ground truth: the goal's
        bearing from the head relative to the body heading, its distance from the head, and
        the head's yaw relative to the body heading (angles about +y, anticlockwise)."""
        s = self.state
        (hx, hy), (gx, gy) = s.head_xy, self.layout.goal
        goal_dir = math.atan2(-(gx - hx), gy - hy)
        bearing, distance = goal_dir - s.heading_rad, math.hypot(gx - hx, gy - hy)
        if self.perturbation is not None:
            bearing, distance = self.perturbation.goal(bearing, distance)
        return contract.goal_vector_counts(bearing, distance, s.head_yaw_rad - math.pi / 2 - s.heading_rad)

    def _observe(self) -> dict[str, np.ndarray]:
        return {"scan_mm": self.scan_used_mm(),
                "heading": np.array([contract.heading_counts(self.state.heading_rad)], dtype=np.int16),
                "goal": np.array(self.goal_vector(), dtype=np.int32)}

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
            "perturbation": self.perturbation,
        }


ENV_ID = "SnakeNeat-v1"  # run.json records it: the environment's version a run trained in

gym.register(id=ENV_ID, entry_point="snakeneat.train.sim.env:SnakeEnv",
             max_episode_steps=config_mod.load_preset("paper").episode.max_steps)
