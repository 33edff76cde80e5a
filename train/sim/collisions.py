"""Collision events, counted as the paper counts collisions.

An undulating body brushing past a cylinder touches, leaves and touches it again several
times (raw contact onsets counted about five per pass). Here an *event* is the onset of
contact between the snake and one obstacle (a cylinder, the beacon, or one side of the
perimeter wall) after at least ``separation_s`` without any contact with that obstacle.
One brush is one event; a second approach to the same cylinder after a second is another.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable


class CollisionCounter:
    def __init__(self, separation_s: float):
        self.separation_s = separation_s
        self.count = 0
        self._last_contact_s: dict[Hashable, float] = {}

    def reset(self) -> None:
        self.count = 0
        self._last_contact_s.clear()

    def update(self, t_s: float, touching: Iterable[Hashable], previous_t_s: float) -> list:
        """Record the obstacles touched during the step (previous_t_s, t_s]; return those whose
        contact is a new event."""
        new = []
        for key in touching:
            last = self._last_contact_s.get(key)
            # an obstacle touched during the previous step is still the same contact
            if last is None or previous_t_s - last >= self.separation_s:
                new.append(key)
            self._last_contact_s[key] = t_s
        self.count += len(new)
        return new
