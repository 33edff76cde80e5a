"""The robot a controller will really meet: perturbations of the simulator, drawn per episode.

``Perturbations`` states ranges; ``draw(seed)`` gives one episode's ``Episode``, from the
episode's seed alone (its own random stream, apart from the range noise's), so an episode is
reproducible and the same for every controller run on it. SnakeEnv applies it where the
robot would meet it:

| kind | what it does | where |
| --- | --- | --- |
| robot constants | grip, rolling drag, link mass, servo time constant and torque, times a factor | World.reset |
| actuation latency | step t's servo commands applied at step t + k (the first k hold the body straight) | the actuators |
| goal bearing bias | a localisation error drawn once an episode (a magnitude in the range, either sign) | GOAL_VECTOR |
| goal bearing / distance noise | Gaussian, every step | GOAL_VECTOR |
| dead rays | a set of the used rays that return nothing (0xFFFF) all episode | LIDAR_SEG |

The sensor effects are in the observation SnakeEnv returns, which is what snake-sil packs
into the GOAL_VECTOR and LIDAR_SEG frames, and latency delays the commands the firmware
sends, so a SIL episode meets the same perturbation as the simulator's, to the bit.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from snakeneat import contract
from snakeneat.task import Robot

PERTURB_STREAM = 0x5EED  # the perturbation's random stream of an episode seed, apart from the range noise's

Range = tuple[float, float]


@dataclasses.dataclass(frozen=True)
class Perturbations:
    """Ranges, uniform: factors on the task's robot constants (1 = as stated), the latency in
    whole control steps, the bearing bias's magnitude (degrees, either sign), the noises'
    standard deviations and the share of the used rays that are dead."""

    grip: Range = (1.0, 1.0)  # x lateral_friction
    drag: Range = (1.0, 1.0)  # x rolling_friction_ratio
    mass: Range = (1.0, 1.0)  # x link_mass_kg
    servo_time_constant: Range = (1.0, 1.0)
    servo_torque: Range = (1.0, 1.0)
    latency_steps: tuple[int, int] = (0, 0)
    bearing_bias_deg: Range = (0.0, 0.0)
    bearing_noise_deg: float = 0.0
    distance_noise_m: float = 0.0
    dead_rays: Range = (0.0, 0.0)  # share of the 120 used rays

    def __post_init__(self) -> None:
        for name in ("grip", "drag", "mass", "servo_time_constant", "servo_torque", "bearing_bias_deg", "dead_rays",
                     "latency_steps"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi:
                raise ValueError(f"perturbation {name} = {(lo, hi)} must be a range [lo, hi] with 0 <= lo <= hi")
        if self.servo_time_constant[0] <= 0 or self.servo_torque[0] <= 0 or self.mass[0] <= 0:
            raise ValueError("perturbation factors of the servo and the mass must be positive")
        if self.dead_rays[1] > 1 or self.bearing_noise_deg < 0 or self.distance_noise_m < 0:
            raise ValueError("perturbation dead_rays must be a share in [0, 1], the noises 0 or more")

    @property
    def none(self) -> bool:
        return self == Perturbations()

    def draw(self, seed: int, robot: Robot) -> "Episode":
        """Episode ``seed``'s perturbation of ``robot`` (the task's)."""
        rng = np.random.default_rng([seed, PERTURB_STREAM])

        def u(r: Range) -> float:
            return float(rng.uniform(r[0], r[1])) if r[1] > r[0] else float(r[0])
        episode_robot = dataclasses.replace(
            robot, lateral_friction=robot.lateral_friction * u(self.grip),
            rolling_friction_ratio=robot.rolling_friction_ratio * u(self.drag),
            link_mass_kg=robot.link_mass_kg * u(self.mass),
            servo_time_constant_s=robot.servo_time_constant_s * u(self.servo_time_constant),
            joint_torque_limit_nm=robot.joint_torque_limit_nm * u(self.servo_torque))
        lo, hi = self.latency_steps
        latency = int(rng.integers(lo, hi + 1))
        bias = u(self.bearing_bias_deg) * (1.0 if rng.random() < 0.5 else -1.0)
        n_dead = round(u(self.dead_rays) * contract.LIDAR_USED_RAYS)
        dead = tuple(sorted(int(k) for k in rng.choice(contract.LIDAR_USED_RAYS, size=n_dead, replace=False)))
        return Episode(episode_robot, latency, math.radians(bias),
                       math.radians(self.bearing_noise_deg), self.distance_noise_m, dead,
                       np.random.default_rng([seed, PERTURB_STREAM, 1]))


@dataclasses.dataclass
class Episode:
    """One episode's perturbation, as drawn; ``rng`` draws its per-step goal noise."""

    robot: Robot
    latency_steps: int = 0
    bearing_bias_rad: float = 0.0
    bearing_noise_rad: float = 0.0
    distance_noise_m: float = 0.0
    dead_rays: tuple[int, ...] = ()
    rng: np.random.Generator = dataclasses.field(default_factory=lambda: np.random.default_rng(0))

    def goal(self, bearing_rad: float, distance_m: float) -> tuple[float, float]:
        """The goal's bearing and distance as the robot's localisation gives them."""
        b = bearing_rad + self.bearing_bias_rad
        if self.bearing_noise_rad:
            b += float(self.rng.normal(0.0, self.bearing_noise_rad))
        if self.distance_noise_m:
            distance_m = max(0.0, distance_m + float(self.rng.normal(0.0, self.distance_noise_m)))
        return b, distance_m


# The stress protocol's perturbations (snake-eval protocol --set stress, snake-sil --perturb),
# by name: each kind alone at a level a real robot brings, then all of them drawn per episode.
COMBINED = Perturbations(grip=(0.5, 1.5), mass=(0.7, 1.3), servo_time_constant=(1.0, 3.0), latency_steps=(0, 2),
                         bearing_bias_deg=(0.0, 10.0), dead_rays=(0.0, 0.1))
NAMED: dict[str, tuple[str, Perturbations]] = {
    "servo-x2": ("servo time constant x2 (83 ms)", Perturbations(servo_time_constant=(2.0, 2.0))),
    "servo-x3": ("servo time constant x3 (125 ms)", Perturbations(servo_time_constant=(3.0, 3.0))),
    "latency-1": ("commands applied 1 control step late", Perturbations(latency_steps=(1, 1))),
    "latency-2": ("commands applied 2 control steps late", Perturbations(latency_steps=(2, 2))),
    "grip-x0.5": ("lateral grip x0.5", Perturbations(grip=(0.5, 0.5))),
    "grip-x1.5": ("lateral grip x1.5", Perturbations(grip=(1.5, 1.5))),
    "drag-x2.5": ("rolling drag x2.5", Perturbations(drag=(2.5, 2.5))),
    "mass-x1.5": ("link mass x1.5", Perturbations(mass=(1.5, 1.5))),
    "torque-x0.6": ("servo torque x0.6", Perturbations(servo_torque=(0.6, 0.6))),
    "bias-10": ("goal bearing bias 10 deg (either sign, once an episode)", Perturbations(bearing_bias_deg=(10.0, 10.0))),
    "bearing-noise-5": ("goal bearing noise 5 deg", Perturbations(bearing_noise_deg=5.0)),
    "dead-rays-10%": ("10% of the used rays dead", Perturbations(dead_rays=(0.1, 0.1))),
    "combined": ("grip x0.5-1.5, mass x0.7-1.3, servo x1-3, latency 0-2, bias 0-10 deg, 0-10% dead rays", COMBINED),
}
