"""The paper's per-step fitness, equations (f_prog), (f_corr), (f_coll), (f_live) and (fitness).

Progress is measured on the body's centroid along the goal axis (y): the head sways with
the gait, and crediting head sway (forward in full, backward floored at -epsilon) paid
11.7 m of credit for 7.1 m of real progress. The corridor penalty uses the head's x, as
the paper says.
"""

from __future__ import annotations

import dataclasses

from snakeneat.task import Fitness


@dataclasses.dataclass(frozen=True)
class StepTerms:
    progress: float
    corridor: float
    collision: float
    living: float

    @property
    def total(self) -> float:
        return self.progress + self.corridor + self.collision + self.living


def step_terms(f: Fitness, d_prev_m: float, d_now_m: float, head_x_m: float, collided: bool) -> StepTerms:
    """Terms of one step; ``d_*`` are goal-axis distances before and after the step."""
    delta = d_prev_m - d_now_m
    return StepTerms(
        progress=f.beta_p * max(delta, -f.epsilon_m),
        corridor=-f.beta_c * max(0.0, f.x_min_m - head_x_m, head_x_m - f.x_max_m),
        collision=-f.gamma if collided else 0.0,
        living=f.lambda_live,
    )
