"""Every seed range of the project in one place, disjoint by construction.

A controller is reported on episodes that no training run and no selection touched:

| use | episode seeds (start jitter, noise, frame loss) | random layouts |
| --- | --- | --- |
| training (``snake-train``) | ``train_episode``: 2,000,000,000 + 10,000 x generation + ... | ``train_layouts``: random:100000 and up |
| selection (``snake-train pick``, ``--protocol select``) | 3,000,000 - 3,999,999 | random:60000 - 69999 |
| report (``snake-eval --protocol robust``) | 1,000,000 - 1,999,999 | random:1 - random:50 |

``snake-eval --runs N --seed S`` (the quick look) uses seeds S.. as given by the user.
"""

from __future__ import annotations

REPORT_EPISODES = range(1_000_000, 2_000_000)
REPORT_LAYOUTS = range(1, 51)
SELECT_EPISODES = range(3_000_000, 4_000_000)
SELECT_LAYOUTS = range(60_000, 70_000)
TRAIN_EPISODE_BASE = 2_000_000_000
TRAIN_LAYOUT_BASE = 100_000


def train_episode(generation: int, layout_index: int, start_index: int) -> int:
    """The seed of one training episode: keyed by the generation, so elites meet new noise."""
    return TRAIN_EPISODE_BASE + 10_000 * generation + 100 * layout_index + start_index


def train_layouts(generation: int, count: int) -> list[int]:
    """The random layouts of one generation's training episodes (``--train-layouts``)."""
    return [TRAIN_LAYOUT_BASE + 100 * generation + k for k in range(count)]


def check_disjoint() -> None:
    """Raise if two ranges of the table overlap (run by the tests)."""
    episodes = [REPORT_EPISODES, SELECT_EPISODES, range(TRAIN_EPISODE_BASE, TRAIN_EPISODE_BASE + 10**9)]
    layouts = [REPORT_LAYOUTS, SELECT_LAYOUTS, range(TRAIN_LAYOUT_BASE, 10**9)]
    for group in (episodes, layouts):
        for i, a in enumerate(group):
            for b in group[i + 1:]:
                if a.start < b.stop and b.start < a.stop:
                    raise AssertionError(f"seed ranges {a} and {b} overlap")
