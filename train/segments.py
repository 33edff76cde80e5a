"""Course segments: short training episodes from clear points all along the course.

A full-course episode spends most of its steps on rows of cylinders a genome has already
shown it can pass. ``snake-train --segment-m M`` runs each training episode instead from a
random point of the course, the snake's whole body clear of every cylinder and wall, to a
finish line M metres further up the goal axis (``SnakeEnv``'s ``finish_y``): the same number
of episodes a genome covers every part of the course, at a fraction of the steps. Selection
and the report still run the whole course from the layout's start.
"""

from __future__ import annotations

import math

import numpy as np

from snakeneat.train.sim.arena import Layout
from snakeneat.train.sim.robot import RobotSpec

CLEARANCE_M = 0.1  # free space around the body at the start, beyond contact
MAX_TRIES = 1000


def segment(layout: Layout, rng: np.random.Generator, length_m: float, jitter_deg: float,
            robot: RobotSpec = RobotSpec()) -> tuple[tuple[float, float, float], float]:
    """One segment: the start as an offset from the layout's start (dx m, dy m, dyaw deg, as
    ``SnakeEnv.reset`` takes it) and the finish line's y. The head is drawn uniformly over
    the corridor's width (less the clearance) and from the layout's start to ``length_m``
    short of the goal, the heading within ``jitter_deg`` of the layout's start heading; a
    draw that puts any joint of the straight body within ``CLEARANCE_M`` of an obstacle is
    drawn again."""
    if length_m <= 0:
        raise ValueError(f"a segment's length must be positive, not {length_m}")
    (sx, sy), gy = layout.start, layout.goal[1]
    (cx0, cx1), (cy0, _) = layout.corridor_x, layout.corridor_y
    half_width = robot.link_width_m / 2 + CLEARANCE_M
    circles = layout.circles()
    reach = circles[:, 2] + half_width
    k = np.arange(robot.num_joints + 1) * robot.link_length_m  # each joint's distance behind the head
    for _ in range(MAX_TRIES):
        x = float(rng.uniform(cx0 + half_width, cx1 - half_width))
        y = float(rng.uniform(sy, max(sy, gy - length_m)))
        dyaw = float(rng.uniform(-jitter_deg, jitter_deg))
        yaw = math.radians(layout.start_yaw_deg + dyaw)
        px, py = x - k * math.cos(yaw), y - k * math.sin(yaw)
        inside = (px.min() > cx0 + half_width) and (px.max() < cx1 - half_width) and (py.min() > cy0 + half_width)
        gaps = np.hypot(px[:, None] - circles[None, :, 0], py[:, None] - circles[None, :, 1]) - reach[None, :]
        if inside and gaps.min() > 0:
            return (x - sx, y - sy, dyaw), y + length_m
    raise RuntimeError(f"{layout.name}: no start clear of the obstacles in {MAX_TRIES} draws")
