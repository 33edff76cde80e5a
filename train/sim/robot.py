"""The snake robot of the paper's Table I, and its URDF, generated from one set of constants.

Wheel model (``wheel_model``):

* ``"friction"`` (default): a passive wheel rolls freely along the link and grips across
  it. That is what anisotropic friction on the link's contact does, at a fraction of the
  cost of simulating wheel joints: the box touches the ground, its friction along the
  link axis is scaled by ``rolling_friction_ratio``. The wheels are drawn (visuals) and
  their mass is added to the link.
* ``"rolling"``: two free-spinning wheel links per body link, with real contact.

docs/ARCHITECTURE.md gives the measured speed and cost per step of both.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
from functools import lru_cache
from pathlib import Path

import jinja2

from snakeneat import __version__, contract


@dataclasses.dataclass(frozen=True)
class RobotSpec:
    """Physical constants of the snake (paper Table I plus the choices it leaves open)."""

    num_joints: int = contract.NUM_JOINTS
    link_length_m: float = 0.100
    link_width_m: float = 0.050
    link_height_m: float = 0.050
    link_mass_kg: float = 0.300
    wheel_radius_m: float = 0.030
    wheel_width_m: float = 0.010
    wheel_mass_kg: float = 0.010
    joint_limit_rad: float = contract.JOINT_LIMIT_RAD
    # A hobby-class smart servo (Dynamixel AX-12A class) stalls at about 1.5 N m.
    joint_torque_limit_nm: float = 1.5
    # no-load speed of the same class of servo (59 rpm)
    joint_speed_limit_rad_s: float = 6.0
    # The servo closes 1/time_constant of its position error per second. PyBullet's position
    # motor takes a per-physics-step gain (kp = dt / time_constant); fixing the time constant
    # instead of kp keeps the servo, and so the gait, the same at any physics rate.
    # 41.7 ms is PyBullet's default kp 0.1 at 240 Hz.
    servo_time_constant_s: float = 240.0 ** -1 / 0.1
    wheel_model: str = "friction"
    # friction coefficient across the link (the wheel's grip) and the along/across ratio
    lateral_friction: float = 1.0
    rolling_friction_ratio: float = 0.02

    def __post_init__(self) -> None:
        if self.wheel_model not in ("friction", "rolling"):
            raise ValueError(f"wheel_model must be 'friction' or 'rolling', not {self.wheel_model!r}")

    @property
    def num_links(self) -> int:
        return self.num_joints + 1

    @property
    def joint_limit_deg(self) -> float:
        return math.degrees(self.joint_limit_rad)

    @property
    def length_m(self) -> float:
        return self.num_links * self.link_length_m


def _box_inertia(m: float, a: float, b: float, c: float) -> dict[str, float]:
    return {"ixx": m * (b * b + c * c) / 12, "iyy": m * (a * a + c * c) / 12, "izz": m * (a * a + b * b) / 12}


def render_urdf(robot: RobotSpec) -> str:
    """The URDF text of ``robot`` (pure: the same spec gives the same bytes)."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )
    friction_wheels = robot.wheel_model == "friction"
    link_mass = robot.link_mass_kg + (2 * robot.wheel_mass_kg if friction_wheels else 0.0)
    L = robot.link_length_m
    r, w = robot.wheel_radius_m, robot.wheel_width_m
    return env.get_template("snake.urdf.j2").render(
        version=__version__,
        robot=robot,
        link_mass_kg=link_mass,
        inertia=_box_inertia(link_mass, L, robot.link_width_m, robot.link_height_m),
        wheel_inertia={"ixx": robot.wheel_mass_kg * (3 * r * r + w * w) / 12,
                       "iyy": robot.wheel_mass_kg * r * r / 2,
                       "izz": robot.wheel_mass_kg * (3 * r * r + w * w) / 12},
        wheel_y_m=robot.link_width_m / 2 + w / 2,
        # the link frames sit at axle height: the wheels carry the body, whose box
        # clears the ground by wheel radius - half the link height (5 mm)
        wheel_z_m=0.0,
        cx=lambda i: 0.0 if i == 0 else -L / 2,
        joint_x=lambda i: -L / 2 if i == 1 else -L,
        f=lambda x: "%.6g" % x,
        mm=lambda x: "%g" % (x * 1000),
    )


def spawn_height_m(robot: RobotSpec) -> float:
    """Height of the link centres when the snake rests on the ground."""
    return robot.wheel_radius_m


@lru_cache(maxsize=None)
def urdf_path(robot: RobotSpec) -> str:
    """Write the URDF once per process to a file of its own, and return its path.

    One file per process and spec: parallel workers sharing one temp file broke loading.
    """
    fd, path = tempfile.mkstemp(prefix=f"snake-{os.getpid()}-", suffix=".urdf")
    with os.fdopen(fd, "w") as fh:
        fh.write(render_urdf(robot))
    return path
