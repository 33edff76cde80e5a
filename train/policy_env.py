"""The task as a gradient learner meets it: the deployed controller's inputs in, its network's outputs out.

``DeployedInputsEnv`` wraps ``SnakeEnv`` so that a policy learns exactly the function the
firmware's network computes, and nothing around it:

- the observation is the network's input vector as the deployed controller layer computes
  it from the bus's LIDAR_SEG and GOAL_VECTOR (float32; 27 numbers for the nav set: 24
  sector proximities, sin and cos of the goal bearing, the goal distance over its range);
- the action is the network's two raw outputs (o1, o2); the layer maps them as the C does
  (omega = a + b sigmoid(o1 / tau), phi0 = tanh(o2 / tau)), applies the head-angle rule and
  the slew limit, runs the serpenoid and quantises the servo counts;
- the reward is the per-step form of NEAT's episode score (``evaluate.episode_score``), so
  both learners are judged by one objective: the covered fraction of the start's distance
  step by step, ``-collision_penalty`` at each new collision (score ``goal``), and at the
  goal 2 (``goal``) or 1 + 1 / (1 + collisions) (``clean``) less 0.1 per 1,000 steps.
  Summed over an episode it is the episode score, but for the progress clamp at 0 and 1.

Any learner can train in it: ``gymnasium.make("snakeneat.train.policy_env:SnakeNeatDeployed-v1",
task="nav-brisk", ...)`` (``make_env``: snake-train ppo's episode options by their recipe
names), and a policy it learns comes back through snake-export as a dense-MLP file
(snakeneat/mlp_file.py; docs/porting.md, "Bring a policy").

Episodes are drawn as NEAT's evaluation draws a generation's (``evaluate``): episode k of
the run belongs to "generation" k // E, E = (arenas + train_layouts) x starts, and takes
that generation's layout, jittered start (every start drawn, as ``resample_starts = all``)
and noise seed, from the same seed functions (train/seeds.py). Training never touches the
selection or report seeds.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from snakeneat import task as task_mod
from snakeneat.export.runtime import layer_of
from snakeneat.task import TaskConfig
from snakeneat.train import options, seeds
from snakeneat.train.evaluate import TrainRule, start_offsets, training_env
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.sim.arena import generate_random
from snakeneat.train.sim.env import SnakeEnv

TIME_COST_PER_STEP = 0.1e-3  # episode_score's 0.1 per 1,000 steps of a success
OUTPUT_SATURATION = 20.0  # network outputs beyond +-20 tau map to the same omega and phi0 bits


class DeployedInputsEnv(gym.Env):
    """One worker's stream of training episodes; ``episode_ids(k)`` are the run-wide episode
    numbers it plays (worker w of n plays w, w + n, w + 2n, ...)."""

    metadata = {"render_modes": []}

    def __init__(self, arenas: list, task: TaskConfig, rule: TrainRule, worker: int = 0, workers: int = 1):
        self.check(task, rule)
        self.task, self.rule, self.arenas = task, rule, list(arenas)
        self._layer_module = layer_of(task)  # the deployed controller layer: the twin the export writes
        self.worker, self.workers = worker, workers
        self.episodes_started = 0  # this worker's; a checkpoint records it
        self._fixed = [training_env(a, task, rule) for a in self.arenas]
        self._random: dict[int, SnakeEnv] = {}  # this generation's random layouts, by seed
        self.env: SnakeEnv = self._fixed[0] if self._fixed else self.episode(0)[0]
        n = task.num_inputs
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (n,), np.float32)
        # SB3 clips actions to finite bounds; at +-20 tau the layer's float32 sigmoid and tanh are
        # already exactly 0 or 1 (exp(-17) is below half an ulp of 1), so the clip changes no bit of
        # what the C computes from the same outputs
        bound = OUTPUT_SATURATION * task.mapping.tau
        self.action_space = gym.spaces.Box(-bound, bound, (2,), np.float32)

    @staticmethod
    def check(task: TaskConfig, rule: TrainRule) -> None:
        """ValueError unless a policy can learn ``task`` under ``rule`` here."""
        if task.inputs.set != "nav":
            raise ValueError(f"a policy learns the nav input set; the task's is {task.inputs.set!r}")
        if rule.score not in ("goal", "clean"):
            raise ValueError(f"the reward is a per-step episode score: score 'goal' or 'clean', not {rule.score!r}")

    def set_episodes_started(self, n: int) -> None:
        """Where a resumed run's worker continues its episode stream."""
        self.episodes_started = n

    @property
    def per_generation(self) -> int:
        return (len(self.arenas) + self.rule.layouts) * self.rule.starts

    def episode(self, k: int) -> tuple[SnakeEnv, int, tuple[float, float, float]]:
        """Run-wide episode ``k``: its environment, noise seed and start offset."""
        g, within = divmod(k, self.per_generation)
        li, i = divmod(within, self.rule.starts)
        g += self.rule.episode_offset
        if li < len(self.arenas):
            env = self._fixed[li]
        else:
            layout_seed = seeds.train_layouts(g, self.rule.layouts)[li - len(self.arenas)]
            if layout_seed not in self._random:
                for old in self._random.values():
                    old.close()
                self._random = {layout_seed: training_env(generate_random(layout_seed), self.task, self.rule)}
            env = self._random[layout_seed]
        offset = start_offsets(self.rule.starts, g, nominal=False, jitter=self.rule.jitter)[i]
        return env, seeds.train_episode(g, li, i), offset

    def reset(self, *, seed=None, options=None):
        """The worker's next episode (``seed`` is ignored: episodes are keyed by their number)."""
        super().reset(seed=seed)
        k = self.worker + self.workers * self.episodes_started
        self.episodes_started += 1
        self.env, episode_seed, offset = self.episode(k)
        obs, _info = self.env.reset(seed=episode_seed, options={"start_offset": offset})
        self._layer = self._layer_module.Controller(net=self._outputs)
        self._action = (0.0, 0.0)
        (sx, sy), (gx, gy) = self.env.layout.start, self.env.layout.goal
        self._d0 = max(1e-6, float(np.hypot(gx - sx, gy - sy)))
        self._distance = self.env.goal_distance_m()
        return self._inputs(obs), {"episode": k}

    def _outputs(self, _inputs) -> tuple[float, float]:
        return self._action

    def _inputs(self, obs) -> np.ndarray:
        self._obs = obs
        goal = tuple(int(v) for v in obs["goal"])
        self._net_inputs = self._layer_module.inputs_from_sensors(obs["scan_mm"], goal)
        return np.asarray(self._net_inputs, dtype=np.float32)

    def step(self, action):
        a = np.asarray(action, dtype=np.float32)
        self._action = (float(a[0]), float(a[1]))
        obs = self._obs
        counts = self._layer.step(obs["scan_mm"], int(obs["heading"][0]), inputs=self._net_inputs)
        collisions_before = self.env.collisions.count
        obs, _paper_reward, terminated, truncated, info = self.env.step_servo_counts(
            counts, omega=self._layer.omega, phi0=self._layer.phi0)
        distance = self.env.goal_distance_m()
        reward = (self._distance - distance) / self._d0
        self._distance = distance
        new_collisions = self.env.collisions.count - collisions_before
        if self.rule.score == "goal":
            reward -= self.rule.collision_penalty * new_collisions
        if info["reached_goal"]:
            goal_value = 2.0 if self.rule.score == "goal" else 1.0 + 1.0 / (1 + self.env.collisions.count)
            reward += goal_value - TIME_COST_PER_STEP * self.env.steps
        return self._inputs(obs), float(reward), terminated, truncated, info

    def close(self):
        for env in [*self._fixed, *self._random.values()]:
            env.close()


ENV_ID = "SnakeNeatDeployed-v1"  # SnakeNeat-v1, the simulator, as the deployed controller's network meets it
EPISODE_OPTIONS = ("task", "arena", "starts", "train_layouts", "jitter", "range_noise_mm", "score",
                   "collision_penalty", "episode_offset", "randomise")


def train_rule(opts: dict) -> TrainRule:
    """The episode stream's rule: every start jittered and drawn anew, every start run."""
    return TrainRule(opts["starts"], resample=True, nominal=False, gate=False, jitter=opts["jitter"],
                     score=opts["score"], layouts=opts["train_layouts"], range_noise_mm=opts["range_noise_mm"],
                     collision_penalty=opts["collision_penalty"], episode_offset=opts["episode_offset"],
                     randomise=opts["randomise"])


def make_env(worker: int = 0, workers: int = 1, **given) -> DeployedInputsEnv:
    """The environment snake-train ppo trains in, from its episode options (EPISODE_OPTIONS,
    by their recipe names, with their defaults; docs/training-options.md), but ``score``
    'goal' unless given: the reward is a per-step score, and NEAT's 'fitness' has none.
    ``worker`` of ``workers`` plays every ``workers``-th episode of the stream, as one of
    snake-train ppo's vectorised environments does. ValueError naming the option."""
    unknown = sorted(set(given) - set(EPISODE_OPTIONS))
    if unknown:
        raise ValueError(f"{ENV_ID}: unknown option {unknown[0]!r}; it takes {', '.join(EPISODE_OPTIONS)}")
    if "task" not in given:
        raise ValueError(f"{ENV_ID}: give task=, a preset or task TOML of the nav input set (the shipped "
                         "controllers': 'nav-brisk')")
    opts = options.resolve({"score": "goal", **given}, options.PPO, where=ENV_ID)
    return DeployedInputsEnv(arena_mod.parse_arena_list(opts["arena"]), task_mod.load_task(opts["task"]),
                             train_rule(opts), worker=worker, workers=workers)


gym.register(id=ENV_ID, entry_point="snakeneat.train.policy_env:make_env")
