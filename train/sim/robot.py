"""The snake's URDF, generated from the task's ``[robot]`` constants (snakeneat/task.py ``Robot``).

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

import os
import tempfile
from functools import lru_cache
from pathlib import Path

import jinja2

from snakeneat import __version__
from snakeneat.task import Robot


def box_inertia(m: float, a: float, b: float, c: float) -> dict[str, float]:
    return {"ixx": m * (b * b + c * c) / 12, "iyy": m * (a * a + c * c) / 12, "izz": m * (a * a + b * b) / 12}


def render_urdf(robot: Robot) -> str:
    """The URDF text of ``robot`` (pure: the same spec gives the same bytes)."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )
    link_mass = robot.link_mass_total_kg
    L = robot.link_length_m
    r, w = robot.wheel_radius_m, robot.wheel_width_m
    return env.get_template("snake.urdf.j2").render(
        version=__version__,
        robot=robot,
        link_mass_kg=link_mass,
        inertia=box_inertia(link_mass, L, robot.link_width_m, robot.link_height_m),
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


def spawn_height_m(robot: Robot) -> float:
    """Height of the link centres when the snake rests on the ground."""
    return robot.wheel_radius_m


@lru_cache(maxsize=None)
def urdf_path(robot: Robot) -> str:
    """Write the URDF once per process to a file of its own, and return its path.

    One file per process and spec: parallel workers sharing one temp file broke loading.
    """
    fd, path = tempfile.mkstemp(prefix=f"snake-{os.getpid()}-", suffix=".urdf")
    with os.fdopen(fd, "w") as fh:
        fh.write(render_urdf(robot))
    return path
