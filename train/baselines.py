"""Hand-written controllers to measure the learned one against.

A controller maps what the robot senses (the used LiDAR rays in millimetres and the body
heading in counts) to the gait's (omega, phi0). The head-angle rule is the task's, applied
by the environment after the controller.
"""

from __future__ import annotations

import numpy as np

from snakeneat import contract


class Straight:
    """Full speed ahead, no steering: omega 2.5, phi0 0."""

    name = "straight"

    def reset(self) -> None:
        pass

    def act(self, scan_mm: np.ndarray, heading_counts: int) -> tuple[float, float]:
        return 2.5, 0.0


class Reactive:
    """Steer away from the nearer side; slow down when something is close ahead.

    Sectors of the used rays (3 degrees apart, 0 = forward, anticlockwise): ahead +-30 deg,
    left 30-90 deg, right 270-330 deg. A positive phi0 turns the snake right.
    """

    name = "reactive"

    def __init__(self, near_m: float = 1.2, max_range_m: float = 5.0):
        deg = np.arange(contract.LIDAR_USED_RAYS) * contract.LIDAR_USED_STRIDE
        self._ahead = (deg <= 30) | (deg >= 330)
        self._left = (deg > 30) & (deg <= 90)
        self._right = (deg >= 270) & (deg < 330)
        self.near_mm = near_m * 1000
        self.max_mm = max_range_m * 1000

    def reset(self) -> None:
        pass

    def act(self, scan_mm: np.ndarray, heading_counts: int) -> tuple[float, float]:
        r = np.where(scan_mm == contract.LIDAR_NO_RETURN, self.max_mm, scan_mm).astype(np.float64)
        ahead, left, right = r[self._ahead].min(), r[self._left].min(), r[self._right].min()
        if ahead > self.near_mm and min(left, right) > self.near_mm / 3:
            return 2.5, 0.0
        closeness = 1.0 - min(ahead, self.near_mm) / self.near_mm
        phi0 = 1.0 if left < right else -1.0
        return 2.5 - 1.5 * closeness, phi0


BASELINES = {"straight": Straight, "reactive": Reactive}
