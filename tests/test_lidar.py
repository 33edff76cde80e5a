"""The analytic 2-D caster against PyBullet's rayTestBatch, and the sensor quantisation.

Tolerance: 10 mm on every ray, over random poses in several layouts, median under 1 mm.
Grazing rays (passing within 2 cm of a cylinder's tangent) may hit the cylinder in one and
miss it in the other (PyBullet's cylinder is a convex hull with a collision margin): at
most 1% of rays, and every such ray must be grazing.
"""

import math

import numpy as np
import pytest

from snakeneat import contract
from snakeneat.train.sim import arena
from snakeneat.train.sim.lidar import AnalyticLidar, PyBulletLidar
from snakeneat.train.sim.world import World

MAX_RANGE = 5.0


def free_poses(layout, n, seed):
    rng = np.random.default_rng(seed)
    circles = layout.circles()
    (x0, x1), (y0, y1) = layout.corridor_x, layout.corridor_y
    poses = []
    while len(poses) < n:
        x, y = rng.uniform(x0 + 0.1, x1 - 0.1), rng.uniform(y0 + 0.1, y1 - 0.1)
        if np.all(np.hypot(circles[:, 0] - x, circles[:, 1] - y) > circles[:, 2] + 0.05):
            poses.append((x, y, rng.uniform(-math.pi, math.pi)))
    return poses


def grazing(layout, x, y, angle, within_m=0.02):
    """Whether the ray passes within ``within_m`` of tangency to some cylinder ahead of it."""
    c = layout.circles()
    d = np.array([math.cos(angle), math.sin(angle)])
    w = c[:, :2] - (x, y)
    along = w @ d
    perp = np.abs(w[:, 0] * d[1] - w[:, 1] * d[0])
    return bool(np.any((along > 0) & (np.abs(perp - c[:, 2]) < within_m)))


@pytest.mark.parametrize("spec", ["paper", "random:7", "random:12"])
def test_analytic_matches_raytest(spec, task):
    layout = arena.load_layout(spec)
    world = World(layout, task)
    ref = PyBulletLidar(world.client, MAX_RANGE, task.lidar.mount_height_m, world.snake)
    fast = AnalyticLidar(layout, MAX_RANGE)
    agree, disagree, total = [], 0, 0
    for x, y, yaw in free_poses(layout, 60, seed=len(spec)):
        a = ref.scan(x, y, yaw)
        b = fast.scan(x, y, yaw)
        for ray in range(a.size):
            total += 1
            same_kind = np.isfinite(a[ray]) == np.isfinite(b[ray])
            if same_kind and (not np.isfinite(a[ray]) or abs(a[ray] - b[ray]) < 0.010):
                agree.append(abs(a[ray] - b[ray]) if np.isfinite(a[ray]) else 0.0)
                continue
            angle = yaw + ray * contract.LIDAR_STEP_RAD
            assert grazing(layout, x, y, angle), f"ray {ray} from {(x, y, yaw)}: {a[ray]} vs {b[ray]} and not grazing"
            disagree += 1
    world.close()
    assert disagree <= 0.01 * total, f"{disagree} of {total} rays disagree"
    assert np.median(agree) < 0.001


def test_quantisation_to_millimetres():
    mm = contract.ranges_to_mm(np.array([0.0, 0.0004, 0.0005, 1.2344, 4.9996, 5.0, 5.0004, np.inf]), 5.0)
    assert mm.dtype == np.uint16
    assert mm.tolist() == [0, 0, 0, 1234, 5000, 5000, contract.LIDAR_NO_RETURN, contract.LIDAR_NO_RETURN]


def test_a_range_pushed_below_zero_reads_zero():
    """Noise can push a range under the sensor: it reads 0 mm (an obstacle at the sensor),
    never a wrapped 65,529 mm that the network would take for "nothing there"."""
    mm = contract.ranges_to_mm(np.array([-0.007, -0.0004, -3.0, 0.002]), 5.0)
    assert mm.tolist() == [0, 0, 0, 2]


def test_used_rays_and_inputs():
    scan = np.arange(360, dtype=np.uint16) * 10
    used = contract.used_rays(scan)
    assert used.shape == (120,) and used[1] == 30
    x = contract.scan_to_inputs(np.array([0, 2500, 5000, 6000, contract.LIDAR_NO_RETURN]), 5000)
    assert x.dtype == np.float32
    assert x.tolist() == [1.0, 0.5, 0.0, 0.0, 0.0]


def test_ray_zero_points_forward(paper):
    fast = AnalyticLidar(paper, MAX_RANGE)
    # from the start, facing +y, the first cylinder row is 2 m ahead at x = 1.5
    r = fast.scan(1.5, 0.5, math.pi / 2, np.array([0, 90, 180]))
    assert r[0] == pytest.approx(2.5 - 0.5 - 0.25, abs=1e-9)   # cylinder (1.5, 2.5) ahead
    assert r[1] == pytest.approx(2.0, abs=1e-9)                # ray 90: to the left, wall x = -0.5
    assert r[2] == pytest.approx(1.5, abs=1e-9)                # behind: wall y = -1.0
