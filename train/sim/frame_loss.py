"""LiDAR frame loss as the bus loses frames and the firmware fills them, in the simulator.

``FrameLoss`` wraps a controller that outputs servo counts (a trained genome, a twin) and
drops each of a scan's LIDAR_SEG frames with probability ``drop_rate``, drawn from
``random.Random(seed)`` in the order the harness sends them (40 draws a scan), so an
episode here is the episode ``snake-sil --drop-rate P --seed S`` runs over the bus. The scan
the controller then sees follows firmware/core/snake_app.c: a lost segment keeps its newest
ranges when it came in one of the two scans before; otherwise the tick holds the last
command once, then stops the body straight until a scan can be computed again (the
controller is not stepped meanwhile, so its gait phase waits). The first scan of an episode
has no scans before it. tests/test_frame_loss.py holds it to the firmware over the bus.
"""

from __future__ import annotations

import random

import numpy as np

from snakeneat import bus, contract

MAX_SEGMENT_AGE = 2  # SNAKE_APP_MAX_SEGMENT_AGE
HOLD_TICKS = 1  # SNAKE_APP_HOLD_TICKS


class SegmentFill:
    """The firmware's scan assembly under loss: which scans are computed, held or stopped."""

    def __init__(self, drop_rate: float, seed: int):
        if not 0.0 <= drop_rate <= 1.0:
            raise ValueError(f"drop_rate must be in [0, 1], not {drop_rate}")
        self.drop_rate, self.seed = drop_rate, seed
        self.reset()

    def reset(self) -> None:
        self.rng = random.Random(self.seed)
        self.ranges = np.zeros(contract.LIDAR_USED_RAYS, dtype=np.uint16)
        self.had = [0] * MAX_SEGMENT_AGE
        self.bad_ticks = 0
        self.safe_stop = False
        self.scans_with_drops = self.holds = self.safe_stops = 0

    def receive(self, scan_mm) -> tuple[str, np.ndarray | None]:
        """One scan through the bus: ("compute", the ranges the firmware holds), ("hold", None)
        or ("stop", None)."""
        n = bus.RANGES_PER_SEGMENT
        have = 0
        for k in range(bus.SEGMENTS):
            if self.drop_rate and self.rng.random() < self.drop_rate:
                continue
            self.ranges[n * k: n * k + n] = scan_mm[n * k: n * k + n]
            have |= 1 << k
        full = (1 << bus.SEGMENTS) - 1
        seen = have
        for h in self.had:
            seen |= h
        self.had = [have] + self.had[:-1]
        self.scans_with_drops += have != full
        if seen != full:
            self.bad_ticks += 1
            if self.bad_ticks <= HOLD_TICKS and not self.safe_stop:
                self.holds += 1
                return "hold", None
            self.safe_stops += not self.safe_stop
            self.safe_stop = True
            return "stop", None
        self.bad_ticks = 0
        self.safe_stop = False
        return "compute", self.ranges.copy()


class _BehindTheBus:
    """A controller whose scans go through ``SegmentFill``; ``stopped`` is what a safe stop
    commands, and what is held before the first computed scan."""

    stopped: object

    def __init__(self, controller, drop_rate: float, seed: int):
        self.inner = controller
        self.fill = SegmentFill(drop_rate, seed)
        self.name = getattr(controller, "name", "controller")
        self.reset()

    def reset(self) -> None:
        self.inner.reset()
        self.fill.reset()
        self.last = self.stopped

    def _through_the_bus(self, scan_mm, compute):
        what, ranges = self.fill.receive(scan_mm)
        if what == "compute":
            self.last = compute(ranges)
        return self.stopped if what == "stop" else self.last


class FrameLoss(_BehindTheBus):
    """A controller with servo counts out (a genome, a twin) behind the lossy bus; a safe stop
    is a straight body."""

    stopped = [0] * contract.NUM_JOINTS

    def __init__(self, controller, drop_rate: float, seed: int):
        if not hasattr(controller, "step_counts"):
            raise TypeError("FrameLoss wraps a controller that outputs servo counts (step_counts)")
        super().__init__(controller, drop_rate, seed)

    @property
    def telemetry(self):
        return self.inner.telemetry

    def step_counts(self, scan_mm, heading_counts: int, goal=None) -> list[int]:
        return list(self._through_the_bus(scan_mm, lambda r: self.inner.step_counts(r, heading_counts, goal)))


class CommandLoss(_BehindTheBus):
    """A controller with (omega, phi0) out (a baseline) behind the lossy bus: it holds its last
    command where the firmware would hold, and crawls straight at the lowest omega (0.5) where
    the firmware would stop the body."""

    stopped = (0.5, 0.0)

    def act(self, scan_mm, heading_counts: int, goal=None) -> tuple[float, float]:
        return self._through_the_bus(scan_mm, lambda r: self.inner.act(r, heading_counts, goal))
