"""Serpenoid gait with a phase accumulator, the network-output mapping and the head-angle rule.

Joint i (0 = at the head) follows ``alpha * sin(theta - i * delta)``: the phase lags down
the body, so the wave runs head to tail and the snake moves head first (with ``+ i * delta``
it goes tail first, as the paper's equation reads with joint 1 at the head). ``theta``
accumulates ``omega * dt`` and wraps at 2 pi, so a change of omega never makes a joint jump.

Steering: a positive offset phi0 turns the snake clockwise seen from above (to its right),
a negative one anticlockwise; ``snake-bench sim`` measures the turning rate of each
placement.
"""

from __future__ import annotations

import math

from snakeneat.task import Gait, HeadAngle, Mapping

TWO_PI = 2.0 * math.pi


def map_outputs(o1: float, o2: float, m: Mapping) -> tuple[float, float]:
    """The paper's equations (omega) and (phi): network outputs to (omega, phi0)."""
    z = o1 / m.tau
    # the logistic in a form that cannot overflow for large |z|
    sig = 1.0 / (1.0 + math.exp(-z)) if z >= 0 else math.exp(z) / (1.0 + math.exp(z))
    return m.a + m.b * sig, math.tanh(o2 / m.tau)


def head_angle_rule(phi0: float, heading_rad: float, rule: HeadAngle) -> float:
    """Override phi0 to steer back when the body heading leaves [-max, +max].

    ``heading_rad`` is the body's heading about the goal axis, positive anticlockwise. A
    body turned too far left (positive) gets ``+override`` (a right turn), and vice versa.
    """
    if heading_rad > rule.max_rad:
        return rule.override_phi0
    if heading_rad < -rule.max_rad:
        return -rule.override_phi0
    return phi0


class Serpenoid:
    def __init__(self, gait: Gait, num_joints: int, dt_s: float):
        self.gait = gait
        self.num_joints = num_joints
        self.dt_s = dt_s
        self.theta = 0.0
        self.offsets = [0.0] * num_joints

    def reset(self) -> None:
        self.theta = 0.0
        self.offsets = [0.0] * self.num_joints

    def step(self, omega: float, phi0: float) -> list[float]:
        """Advance the phase by one control period and return the joint targets in radians."""
        self.theta = (self.theta + omega * self.dt_s) % TWO_PI
        g = self.gait
        offset = phi0 * g.offset_scale
        targets = [g.alpha_rad * math.sin(self.theta - i * g.delta_rad) for i in range(self.num_joints)]
        if g.offset_joints == "head":
            targets[0] += offset
        elif g.offset_joints == "travel":  # carried down the body with the wave (the export's gait_step)
            k = min(1.0, omega * self.dt_s / g.delta_rad)
            for i in range(self.num_joints - 1, 0, -1):
                self.offsets[i] += k * (self.offsets[i - 1] - self.offsets[i])
            self.offsets[0] = offset
            targets = [t + o for t, o in zip(targets, self.offsets)]
        else:
            targets = [t + offset for t in targets]
        return targets
