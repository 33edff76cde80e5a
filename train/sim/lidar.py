"""The planar LiDAR of the deployment contract, in two implementations.

``AnalyticLidar`` intersects rays with the arena's circles and wall rectangles in 2-D:
exact for static, vertical obstacles, and about 20x cheaper than PyBullet's ray test. It
runs lidar.c, the same arithmetic compiled (``native``), where there is a C compiler, and
numpy otherwise; the two give the same bits.
``PyBulletLidar`` casts the same rays with ``rayTestBatch`` against the simulated world and
is the reference the tests hold the analytic caster to.

Both return ranges in metres (``inf`` for no return within max range) for the requested
ray indices (default: all 360); ``snakeneat.contract.ranges_to_mm`` quantises them.
"""

from __future__ import annotations

import ctypes
from functools import cache
from pathlib import Path

import numpy as np

from snakeneat import contract
from snakeneat.train.sim import native
from snakeneat.train.sim.arena import Layout
from snakeneat.train.sim.bullet import pybullet as p

ALL_RAYS = np.arange(contract.LIDAR_RAYS)
USED_RAYS = ALL_RAYS[:: contract.LIDAR_USED_STRIDE]


def ray_angles(yaw_rad: float, rays: np.ndarray) -> np.ndarray:
    """World angles of ``rays`` for a head pointing at ``yaw_rad`` (ray 0 forward, CCW)."""
    return yaw_rad + rays * contract.LIDAR_STEP_RAD


@cache
def _native_scan():
    """lidar.c's ``lidar_scan`` and ``lidar_scan_mm``, or None without a C compiler."""
    defines = "".join(f"#define {name} {value!r}\n" for name, value in (
        ("MM_PER_M", float(contract.MM_PER_M)), ("LIDAR_MAX_VALID_MM", float(contract.LIDAR_MAX_VALID_MM)),
        ("LIDAR_NO_RETURN", contract.LIDAR_NO_RETURN)))
    lib = native.load(defines + (Path(__file__).parent / "lidar.c").read_text(), "lidar")
    if lib is None:
        return None
    d, ptr, i = ctypes.c_double, ctypes.c_void_p, ctypes.c_int
    common = [i, ptr, ptr, d, d, d, d, i, ptr, i, ptr, ptr, d]
    lib.lidar_scan.argtypes = common + [ptr]
    lib.lidar_scan_mm.argtypes = common + [ptr, ptr]
    lib.lidar_scan.restype = lib.lidar_scan_mm.restype = None
    return lib


class AnalyticLidar:
    def __init__(self, layout: Layout, max_range_m: float, use_native: bool = True):
        """``use_native``: run lidar.c where it builds (False: numpy, the reference)."""
        self.max_range_m = max_range_m
        self._circles = layout.circles()
        rects = np.array(layout.wall_rects(), dtype=np.float64)
        self._rects = rects
        self._rmin = rects[:, :2]
        self._rmax = rects[:, 2:]
        self._corridor = (*layout.corridor_x, *layout.corridor_y)
        self._corridor_array = np.array(self._corridor, dtype=np.float64)
        self._dirs: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self._lib = _native_scan() if use_native else None
        self._c_fixed: dict[bytes, tuple] = {}

    @property
    def native(self) -> bool:
        """Whether scans run lidar.c."""
        return self._lib is not None

    def _c_args(self, x: float, y: float, yaw_rad: float, rays: np.ndarray) -> tuple:
        """lidar.c's arguments; the arrays' addresses are taken once (each ``.ctypes`` costs
        a few microseconds)."""
        key = rays.tobytes()
        if key not in self._c_fixed:
            ca, sa = self._unit(rays)
            c = self._circles
            self._c_fixed[key] = ((ca.size, ca.ctypes.data, sa.ctypes.data),
                                  (len(c), c.ctypes.data, len(self._rects), self._rects.ctypes.data,
                                   self._corridor_array.ctypes.data, self.max_range_m))
        rays_part, world_part = self._c_fixed[key]
        return (*rays_part, x, y, np.cos(yaw_rad), np.sin(yaw_rad), *world_part)

    def scan_mm(self, x: float, y: float, yaw_rad: float, rays: np.ndarray, noise: np.ndarray | None = None) -> np.ndarray:
        """``contract.ranges_to_mm(scan(...) + noise)``: the ranges plus ``noise`` (metres, one
        per ray, or None) as the sensor reports them, in one native call where there is one."""
        if self._lib is None:
            return _to_mm(self.scan(x, y, yaw_rad, rays), noise, self.max_range_m)
        out = np.empty(len(rays), dtype=np.uint16)
        noise = None if noise is None else np.ascontiguousarray(noise, dtype=np.float64)
        self._lib.lidar_scan_mm(*self._c_args(x, y, yaw_rad, rays), None if noise is None else noise.ctypes.data,
                                out.ctypes.data)
        return out

    def _unit(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """cos and sin of the rays' angles relative to the head, cached per ray set."""
        key = rays.tobytes()
        if key not in self._dirs:
            a = rays * contract.LIDAR_STEP_RAD
            self._dirs[key] = (np.cos(a), np.sin(a))
        return self._dirs[key]

    def _walls(self, x: float, y: float, dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
        """Distance to the perimeter. From inside the corridor a ray leaves it through the
        inner face it meets first; from anywhere else, the slab test against each wall."""
        x0, x1, y0, y1 = self._corridor
        if x0 < x < x1 and y0 < y < y1:
            tx = np.full(dx.shape, np.inf)
            np.divide(x1 - x, dx, out=tx, where=dx > 0)
            np.divide(x0 - x, dx, out=tx, where=dx < 0)
            ty = np.full(dy.shape, np.inf)
            np.divide(y1 - y, dy, out=ty, where=dy > 0)
            np.divide(y0 - y, dy, out=ty, where=dy < 0)
            return np.minimum(tx, ty, out=tx)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_x = 1.0 / dx
            inv_y = 1.0 / dy
            tx0 = np.outer(inv_x, self._rmin[:, 0] - x)
            tx1 = np.outer(inv_x, self._rmax[:, 0] - x)
            ty0 = np.outer(inv_y, self._rmin[:, 1] - y)
            ty1 = np.outer(inv_y, self._rmax[:, 1] - y)
        tnear = np.maximum(np.minimum(tx0, tx1), np.minimum(ty0, ty1))
        tfar = np.minimum(np.maximum(tx0, tx1), np.maximum(ty0, ty1))
        tnear[(tnear > tfar) | (tnear < 0)] = np.inf
        return tnear.min(axis=1)

    def scan(self, x: float, y: float, yaw_rad: float, rays: np.ndarray = ALL_RAYS) -> np.ndarray:
        if self._lib is not None:
            out = np.empty(len(rays))
            self._lib.lidar_scan(*self._c_args(x, y, yaw_rad, rays), out.ctypes.data)
            return out
        ca, sa = self._unit(rays)
        cy, sy = np.cos(yaw_rad), np.sin(yaw_rad)
        dx = ca * cy - sa * sy  # rotate the head-relative directions by the head's yaw
        dy = sa * cy + ca * sy
        # circles within reach only: |centre - origin| - r < max range
        c = self._circles
        ox, oy = c[:, 0] - x, c[:, 1] - y
        near = np.hypot(ox, oy) - c[:, 2] < self.max_range_m
        best = self._walls(x, y, dx, dy)
        if near.any():
            ox, oy, rr = ox[near], oy[near], c[near, 2]
            # ray o + t d hits circle |p - c| = r where t^2 - 2 t (d.w) + |w|^2 - r^2 = 0, w = c - o
            b = np.multiply.outer(dx, ox)
            b += np.multiply.outer(dy, oy)
            disc = b * b
            disc -= ox * ox + oy * oy - rr * rr
            root = np.maximum(disc, 0.0)
            t = np.subtract(b, np.sqrt(root, out=root), out=b)
            t[(disc < 0) | (t < 0)] = np.inf
            np.minimum(best, t.min(axis=1), out=best)
        best[best > self.max_range_m] = np.inf
        return best


def _to_mm(ranges: np.ndarray, noise: np.ndarray | None, max_range_m: float) -> np.ndarray:
    return contract.ranges_to_mm(ranges if noise is None else ranges + noise, max_range_m)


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

    def scan_mm(self, x: float, y: float, yaw_rad: float, rays: np.ndarray, noise: np.ndarray | None = None) -> np.ndarray:
        """As ``AnalyticLidar.scan_mm``."""
        return _to_mm(self.scan(x, y, yaw_rad, rays), noise, self.max_range_m)
