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

    def act(self, scan_mm: np.ndarray, heading_counts: int, goal=None) -> tuple[float, float]:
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
        self.near_mm = near_m * contract.MM_PER_M
        self.max_mm = max_range_m * contract.MM_PER_M

    def reset(self) -> None:
        pass

    def act(self, scan_mm: np.ndarray, heading_counts: int, goal=None) -> tuple[float, float]:
        r = np.where(scan_mm == contract.LIDAR_NO_RETURN, self.max_mm, scan_mm).astype(np.float64)
        ahead, left, right = r[self._ahead].min(), r[self._left].min(), r[self._right].min()
        if ahead > self.near_mm and min(left, right) > self.near_mm / 3:
            return 2.5, 0.0
        closeness = 1.0 - min(ahead, self.near_mm) / self.near_mm
        phi0 = 1.0 if left < right else -1.0
        return 2.5 - 1.5 * closeness, phi0


class GapFollower:
    """The classical anchor on the nav inputs: steer for the free direction nearest the goal.

    The used rays are turned into the body frame by the head's yaw (GOAL_VECTOR), as the
    nav network's inputs are. Each candidate heading from -90 to +90 degrees (3 degrees
    apart) gets a clearance, the smallest range within +-``window_deg`` of it; the candidate
    with clearance of at least ``clear_m`` nearest to the goal's bearing wins, or the most
    open one when none is clear. phi0 turns toward it in proportion (a positive phi0 turns
    right), omega is the base speed, lower when something is close ahead. Task preset
    ``nav`` (phi0 on all joints, no head-angle rule). The defaults are the best of a grid
    (clear 0.8/1.2 m, window 10/20 deg, gain 1/3, omega 1.2/2.0) on 8 episodes of the
    selection seeds (3,000,000..., paper, +-2 cm / +-2 deg): 8 of 8 reached the goal, 5
    collisions each; never tuned on the report's seeds.
    """

    name = "gap"
    TASK = "nav"

    def __init__(self, clear_m: float = 0.8, window_deg: float = 20.0, gain: float = 3.0, omega: float = 2.0,
                 slow_omega: float = 1.0, max_range_m: float = 5.0):
        self.clear_mm, self.gain, self.omega, self.slow_omega = clear_m * contract.MM_PER_M, gain, omega, slow_omega
        self.max_mm = max_range_m * contract.MM_PER_M
        step = contract.LIDAR_USED_STRIDE
        self.window = int(round(window_deg / step))
        self.candidates = np.arange(-90, 91, step)  # body-frame headings, degrees, anticlockwise

    def reset(self) -> None:
        pass

    def act(self, scan_mm: np.ndarray, heading_counts: int, goal=None) -> tuple[float, float]:
        if goal is None:
            raise ValueError("the gap follower needs the goal vector (input set nav)")
        bearing, _distance, yaw = goal
        step = contract.LIDAR_USED_STRIDE
        r = np.where(scan_mm == contract.LIDAR_NO_RETURN, self.max_mm, scan_mm).astype(np.float64)
        shift = int(round(yaw * contract.HEADING_LSB_RAD / np.radians(step)))
        body = np.roll(r, shift)  # body ray j = head ray j - shift
        n = len(body)
        idx = (self.candidates // step)[:, None] + np.arange(-self.window, self.window + 1)[None, :]
        clearance = body[idx % n].min(axis=1)
        goal_deg = np.degrees(bearing * contract.HEADING_LSB_RAD)
        clear = clearance >= self.clear_mm
        if clear.any():
            pick = self.candidates[clear][np.argmin(np.abs(self.candidates[clear] - goal_deg))]
        else:
            pick = self.candidates[np.argmax(clearance)]
        phi0 = float(np.clip(-self.gain * np.radians(pick), -1.0, 1.0))
        ahead = clearance[len(self.candidates) // 2]
        return (self.omega if ahead >= self.clear_mm else self.slow_omega), phi0


BASELINES = {"straight": Straight, "reactive": Reactive, "gap": GapFollower}
