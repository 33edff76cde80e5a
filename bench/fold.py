"""``snake-bench fold``: the folded network (y = A x + c) against the unfolded one, in float32.

Both exports of one model run as twins in the simulator. Reports the largest deviation of
the two network outputs over the inputs the unfolded controller saw in its episode, and
each episode's outcome, to show whether folding changes what the snake does.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from snakeneat import genome_io
from snakeneat import task as task_mod
from snakeneat.export.cli import main as export_main
from snakeneat.export.plan import build_plan
from snakeneat.export.twin_loader import TwinController
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode


class _Recording(TwinController):
    def __init__(self, path):
        super().__init__(path)
        self.inputs: list[list[float]] = []

    def step_counts(self, scan_mm, heading_counts, goal=None):
        self.inputs.append(self.module.inputs_from_sensors([int(v) for v in scan_mm], goal))
        return super().step_counts(scan_mm, heading_counts, goal)


def run(model: Path, arena: str = "paper", log=print) -> dict:
    genome, cfg, _text, task_dict, _arena = genome_io.load_controller(model)
    if not build_plan(genome, cfg).affine:
        raise ValueError(f"{model} has nonlinear nodes: there is no folded form to compare (it ships table-driven)")
    task = task_mod.resolve_task(None, task_dict, str(model))
    with tempfile.TemporaryDirectory(prefix="snake-fold-") as tmp:
        paths = {}
        for mode, extra in (("table", []), ("fold_affine", ["--fold-affine"])):
            c = Path(tmp) / mode / "controller.c"
            if export_main([str(model), "-o", str(c), *extra]) != 0:
                raise RuntimeError("snake-export failed")
            paths[mode] = c.with_name("controller_twin.py")
        unfolded = _Recording(paths["table"])
        folded = TwinController(paths["fold_affine"])
        env = SnakeEnv(arena, task, goal_radius="eval")
        outcome = {}
        for mode, ctrl in (("table", unfolded), ("fold_affine", folded)):
            m, _ = run_episode(env, ctrl)
            outcome[mode] = {k: m[k] for k in ("reached_goal", "steps", "collisions", "final_distance_m")}
            log(f"  {mode}: {outcome[mode]}")
        env.close()
        worst_abs, worst_rel = 0.0, 0.0
        for x in unfolded.inputs:
            a = unfolded.module.net_eval(x)
            b = folded.module.net_eval(x)
            for u, v in zip(a, b):
                worst_abs = max(worst_abs, abs(u - v))
                worst_rel = max(worst_rel, abs(u - v) / max(abs(u), 1e-30))
    same = all(outcome["table"][k] == outcome["fold_affine"][k] for k in ("reached_goal", "steps", "collisions"))
    log(f"  largest output deviation over {len(unfolded.inputs)} steps: {worst_abs:.3g} absolute, {worst_rel:.3g} relative; "
        f"outcome {'unchanged' if same else 'CHANGED'}")
    return {"benchmark": "fold", "model": str(model), "arena": arena, "steps_compared": len(unfolded.inputs),
            "max_abs_deviation": worst_abs, "max_rel_deviation": worst_rel, "outcome": outcome, "outcome_unchanged": same}
