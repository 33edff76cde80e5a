"""The planar LiDAR of the deployment contract, in two implementations.

``AnalyticLidar`` intersects rays with the arena's circles and wall rectangles in 2-D with
numpy: exact for static, vertical obstacles, and about 20x cheaper than PyBullet's ray test.
``PyBulletLidar`` casts the same rays with ``rayTestBatch`` against the simulated world and
is the reference the tests hold the analytic caster to.

Both return ranges in metres (``inf`` for no return within max range) for the requested
ray indices (default: all 360); ``snakeneat.contract.ranges_to_mm`` quantises them.
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from snakeneat import contract
from snakeneat.train.arena import Layout

ALL_RAYS = np.arange(contract.LIDAR_RAYS)
USED_RAYS = ALL_RAYS[:: contract.LIDAR_USED_STRIDE]


def ray_angles(yaw_rad: float, rays: np.ndarray) -> np.ndarray:
    """World angles of ``rays`` for a head pointing at ``yaw_rad`` (ray 0 forward, CCW)."""
    return yaw_rad + rays * contract.LIDAR_STEP_RAD


class AnalyticLidar:
    def __init__(self, layout: Layout, max_range_m: float):
        self.max_range_m = max_range_m
        self._circles = layout.circles()
        rects = np.array(layout.wall_rects(), dtype=np.float64)
        self._rmin = rects[:, :2]
        self._rmax = rects[:, 2:]

    def scan(self, x: float, y: float, yaw_rad: float, rays: np.ndarray = ALL_RAYS) -> np.ndarray:
        ang = ray_angles(yaw_rad, rays)
        dx, dy = np.cos(ang), np.sin(ang)
        best = np.full(ang.shape, np.inf)
        # circles within reach only: |centre - origin| - r < max range
        c = self._circles
        ox, oy = c[:, 0] - x, c[:, 1] - y
        near = np.hypot(ox, oy) - c[:, 2] < self.max_range_m
        if near.any():
            ox, oy, rr = ox[near], oy[near], c[near, 2]
            # ray o + t d hits circle |p - c| = r: t^2 - 2 t (d.w) + |w|^2 - r^2 = 0, w = c - o
            b = dx[:, None] * ox[None, :] + dy[:, None] * oy[None, :]
            cc = (ox * ox + oy * oy - rr * rr)[None, :]
            disc = b * b - cc
            with np.errstate(invalid="ignore"):
                sq = np.sqrt(disc)
            t = b - sq
            t = np.where((disc >= 0) & (t >= 0), t, np.inf)
            best = np.minimum(best, t.min(axis=1))
        # axis-aligned wall rectangles: slab method, entry distance
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_x = 1.0 / dx
            inv_y = 1.0 / dy
            tx0 = (self._rmin[None, :, 0] - x) * inv_x[:, None]
            tx1 = (self._rmax[None, :, 0] - x) * inv_x[:, None]
            ty0 = (self._rmin[None, :, 1] - y) * inv_y[:, None]
            ty1 = (self._rmax[None, :, 1] - y) * inv_y[:, None]
        tnear = np.maximum(np.minimum(tx0, tx1), np.minimum(ty0, ty1))
        tfar = np.minimum(np.maximum(tx0, tx1), np.maximum(ty0, ty1))
        hit = (tnear <= tfar) & (tnear >= 0)
        best = np.minimum(best, np.where(hit, tnear, np.inf).min(axis=1))
        best[best > self.max_range_m] = np.inf
        return best


class PyBulletLidar:
    """rayTestBatch from the mount point; the snake itself is excluded from the hits."""

    def __init__(self, client: int, max_range_m: float, mount_height_m: float, snake_id: int):
        self.client = client
        self.max_range_m = max_range_m
        self.mount_height_m = mount_height_m
        self.snake_id = snake_id

    def scan(self, x: float, y: float, yaw_rad: float, rays: np.ndarray = ALL_RAYS) -> np.ndarray:
        ang = ray_angles(yaw_rad, rays)
        z = self.mount_height_m
        starts = [(x, y, z)] * len(ang)
        ends = np.stack([x + self.max_range_m * np.cos(ang), y + self.max_range_m * np.sin(ang), np.full(ang.shape, z)], axis=1)
        results = p.rayTestBatch(starts, ends.tolist(), physicsClientId=self.client)
        out = np.full(ang.shape, np.inf)
        for k, (obj, _link, frac, _pos, _n) in enumerate(results):
            if obj >= 0 and obj != self.snake_id:
                out[k] = frac * self.max_range_m
        return out
