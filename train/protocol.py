"""The evaluation protocol: how every figure of a controller is measured from now on.

``snake-eval protocol CONTROLLER... [--seeds report|select]`` runs each controller on the
same episodes of six conditions and reports, per condition, the success rate with its
Wilson 95% interval, failures by collision and by timeout, the share of collision-free
runs, mean collisions and steps of the successful runs and of all runs, and which part of
the body began each collision (the head, the tail or a segment between), and in ``paper``
which obstacles were hit and how often (collisions.png):

| condition | arena | start jitter | sensing |
| --- | --- | --- | --- |
| ``nominal`` | paper | +-2 cm, +-2 deg | exact |
| ``hard-starts`` | paper | +-10 cm, +-10 deg | exact |
| ``range-noise`` | paper | +-2 cm, +-2 deg | Gaussian range noise, 10 mm |
| ``layouts`` | random:1 to random:50 (report), one episode each | +-2 cm, +-2 deg | exact |
| ``loss-1%`` | paper | +-2 cm, +-2 deg | 1% of LIDAR_SEG frames lost, filled as the firmware does |
| ``loss-5%`` | paper | +-2 cm, +-2 deg | 5% lost |

``--set stress`` runs the robot a controller will really meet instead, on the nominal
starts: the servo time constant x2 and x3, commands 1 and 2 control steps late, lateral grip
x0.5 and x1.5, rolling drag x2.5, link mass x1.5, servo torque x0.6, a goal bearing bias of
10 degrees, bearing noise of 5 degrees, 10% of the used rays dead, and all of them drawn per
episode (``combined``; train/sim/perturb.py). Its conditions' seeds follow the six's in the
same range. ``--set all`` runs both sets; a recipe's selection names any of them.

Every episode has its own seed (start pose, noise, losses), from ``seeds.REPORT_EPISODES``
(``--seeds report``, the default) or ``seeds.SELECT_EPISODES`` (``--seeds select``, for
choosing and tuning; its layouts are random:60000 and up). No training run uses either
range (``train/seeds.py``), so a controller is never reported on the episodes it was chosen
on. Losses are applied by ``frame_loss.FrameLoss``, which tests/test_frame_loss.py holds to
the firmware over the bus; a baseline that outputs (omega, phi0) goes through the same
scan assembly (``CommandLoss``). Episodes run in worker processes; the results are the same
in any order and number of workers.
"""

from __future__ import annotations

import dataclasses
import multiprocessing as mp
import statistics
from collections import Counter
from collections.abc import Iterable

from snakeneat import contract
from snakeneat.task import START_JITTER
from snakeneat.train import seeds
from snakeneat.train.controllers import load
from snakeneat.train.sim import arena as arena_mod
from snakeneat.train.sim import episode as episode_mod
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import jittered_start, run_episode
from snakeneat.train.sim.frame_loss import CommandLoss, FrameLoss
from snakeneat.train.sim.perturb import NAMED, Perturbations
from snakeneat.train.sim.results import wilson


@dataclasses.dataclass(frozen=True)
class Condition:
    name: str
    what: str
    seed_offset: int  # the condition's episode seeds: the range's base + seed_offset + episode
    jitter: tuple[float, float] = START_JITTER  # metres, degrees
    range_noise_mm: float = 0.0
    drop_rate: float = 0.0
    layouts: bool = False  # one episode in each of the protocol's random layouts, else paper
    perturbations: Perturbations = Perturbations()  # the robot it meets (train/sim/perturb.py)


CONDITION_STRIDE = 100_000  # episode seeds of robust condition c: base + c * stride + episode
CONDITIONS = (
    Condition("nominal", "paper, starts +-2 cm / +-2 deg", 0 * CONDITION_STRIDE),
    Condition("hard-starts", "paper, starts +-10 cm / +-10 deg", 1 * CONDITION_STRIDE, jitter=(0.10, 10.0)),
    Condition("range-noise", "paper, LiDAR range noise 10 mm", 2 * CONDITION_STRIDE, range_noise_mm=10.0),
    Condition("layouts", "unseen random layouts, one start each", 3 * CONDITION_STRIDE, layouts=True),
    Condition("loss-1%", "paper, 1% of LIDAR_SEG frames lost", 4 * CONDITION_STRIDE, drop_rate=0.01),
    Condition("loss-5%", "paper, 5% of LIDAR_SEG frames lost", 5 * CONDITION_STRIDE, drop_rate=0.05),
)
# The stress set (--set stress): the robot a controller will really meet, each perturbation
# alone on the nominal starts, then all of them drawn per episode. Its seeds follow the
# robust set's six conditions in the same range, 10,000 a condition.
STRESS_BASE, STRESS_STRIDE = 600_000, 10_000
STRESS = tuple(Condition(name, f"paper, {what}", STRESS_BASE + k * STRESS_STRIDE, perturbations=pert)
               for k, (name, (what, pert)) in enumerate(NAMED.items()))
ALL_CONDITIONS = CONDITIONS + STRESS  # an episode's condition indexes this
CONDITION_SETS = {"robust": CONDITIONS, "stress": STRESS, "all": ALL_CONDITIONS}


@dataclasses.dataclass(frozen=True)
class Episode:
    controller: int  # index into the spec list
    condition: int  # index into CONDITIONS
    index: int
    seed: int
    arena: str


def plan(n_controllers: int, starts: int, layouts: int, which: str, skip: int = 0,
         conditions: tuple[str, ...] | None = None, condition_set: str = "robust") -> list[Episode]:
    """Every episode of the protocol, in a fixed order. ``skip``: leave out the first ``skip``
    episodes of each condition (layouts included), so a second look meets only new ones.
    ``conditions``: only these (by name) of ``condition_set`` (robust, stress); an episode's
    seed is the same either way."""
    if condition_set not in CONDITION_SETS:
        raise ValueError(f"no condition set {condition_set!r}: {', '.join(CONDITION_SETS)}")
    chosen = CONDITION_SETS[condition_set]
    names = [c.name for c in chosen]
    unknown = [c for c in conditions or () if c not in names]
    if unknown:
        raise ValueError(f"no condition {unknown[0]!r} in the {condition_set} set: {', '.join(names)}")
    if any(c in STRESS and (not conditions or c.name in conditions) for c in chosen) and skip + starts > STRESS_STRIDE:
        raise ValueError(f"at most {STRESS_STRIDE} starts a stress condition")
    base = {"report": seeds.REPORT_EPISODES, "select": seeds.SELECT_EPISODES}[which].start
    layout_seeds = {"report": seeds.REPORT_LAYOUTS, "select": seeds.SELECT_LAYOUTS}[which]
    if skip < 0:
        raise ValueError("the episodes skipped must be 0 or more")
    if skip + layouts > len(layout_seeds):
        raise ValueError(f"at most {len(layout_seeds)} layouts in the {which} range")
    out = []
    for ci in range(n_controllers):
        for cond in chosen:
            if conditions and cond.name not in conditions:
                continue
            count = layouts if cond.layouts else starts
            for i in range(skip, skip + count):
                arena = f"random:{layout_seeds[i]}" if cond.layouts else "paper"
                out.append(Episode(ci, ALL_CONDITIONS.index(cond), i, base + cond.seed_offset + i, arena))
    return out


# -- episodes in worker processes, each controller built once per worker ------------------

_W: dict = {}


def _init(specs: list[str]) -> None:
    _W["specs"] = specs
    _W["loaded"] = {}
    _W["envs"] = {}


def _run(ep: Episode) -> dict:
    spec = _W["specs"][ep.controller]
    if spec not in _W["loaded"]:
        _W["loaded"][spec] = load(spec)
    controller, task = _W["loaded"][spec]
    cond = ALL_CONDITIONS[ep.condition]
    key = (spec, ep.arena, cond.range_noise_mm, cond.perturbations)
    env = _W["envs"].get(key)
    if env is None:
        for old in [k for k in _W["envs"] if k[0] == spec and (k[1] != "paper" or k[3] != cond.perturbations)]:
            _W["envs"].pop(old).close()  # one random layout, one perturbation at a time
        env = _W["envs"][key] = SnakeEnv(arena_mod.load_layout(ep.arena), task, goal_radius="eval",
                                         range_noise_mm=cond.range_noise_mm, perturbations=cond.perturbations)
    if cond.drop_rate:
        lossy = FrameLoss if hasattr(controller, "step_counts") else CommandLoss
        ctrl = lossy(controller, cond.drop_rate, ep.seed)
    else:
        ctrl = controller
    m, _ = run_episode(env, ctrl, seed=ep.seed, start_offset=jittered_start(ep.seed, cond.jitter))
    return {"controller": ep.controller, "condition": ep.condition, "index": ep.index, "seed": ep.seed, "arena": ep.arena,
            "reached_goal": m["reached_goal"], "failure": episode_mod.failure(m, task.episode.max_collisions),
            "steps": m["steps"], "collisions": m["collisions"],
            "collision_segments": m["collision_segments"], "collision_obstacles": m["collision_obstacles"],
            "final_distance_m": m["final_distance_m"]}


def run(specs: list[str], starts: int, layouts: int, which: str = "report", workers: int = 1, progress=None,
        skip: int = 0, conditions: tuple[str, ...] | None = None, condition_set: str = "robust") -> list[dict]:
    """Every episode's outcome, in plan order (the same for any number of workers). A bad
    spec or layout count raises ValueError or OSError here, before any episode runs.
    ``progress(done, total)``: once with 0 done when the episodes are planned and their
    controllers read, then every 25 episodes and at the last."""
    episodes = plan(len(specs), starts, layouts, which, skip, conditions, condition_set)
    for spec in specs:
        load(spec)
    if progress:
        progress(0, len(episodes))
    out = []
    if workers <= 1:
        _init(specs)
        results: Iterable[dict] = map(_run, episodes)
    else:
        pool = mp.get_context("spawn").Pool(workers, initializer=_init, initargs=(specs,))
        results = pool.imap(_run, episodes, chunksize=4)
    try:
        for k, r in enumerate(results):
            out.append(r)
            if progress and ((k + 1) % 25 == 0 or k + 1 == len(episodes)):
                progress(k + 1, len(episodes))
    finally:
        if workers > 1:
            pool.terminate()
            pool.join()
        else:
            for env in _W.get("envs", {}).values():
                env.close()
    return out


def summarise(results: list[dict], specs: list[str]) -> list[dict]:
    """One row per controller and condition."""
    rows = []
    for ci, spec in enumerate(specs):
        for k, cond in enumerate(ALL_CONDITIONS):
            rs = [r for r in results if r["controller"] == ci and r["condition"] == k]
            if not rs:
                continue
            ok = [r for r in rs if r["reached_goal"]]
            lo, hi = wilson(len(ok), len(rs))
            rows.append({
                "controller": spec, "condition": cond.name, "what": cond.what, "episodes": len(rs),
                "success": len(ok), "success_rate": len(ok) / len(rs), "wilson95": [lo, hi],
                "collision_failures": sum(r["failure"] == "collisions" for r in rs),
                "timeouts": sum(r["failure"] == "timeout" for r in rs),
                "collision_free": sum(r["collisions"] == 0 for r in ok),
                "collisions_mean_success": statistics.fmean(r["collisions"] for r in ok) if ok else None,
                "steps_mean_success": statistics.fmean(r["steps"] for r in ok) if ok else None,
                "collisions_mean_all": statistics.fmean(r["collisions"] for r in rs),
                "steps_mean_all": statistics.fmean(r["steps"] for r in rs),
                "collisions_begin": body_parts([seg for r in rs for seg in r["collision_segments"]]),
                "obstacles_hit": None if cond.layouts else obstacles_hit(rs),
            })
    return rows


def obstacles_hit(results: list[dict]) -> dict[str, int]:
    """Collision events per obstacle over episodes in one layout ("cylinder 25": 16), most
    hit first (ties in the layout's order): where a controller's collisions are."""
    counts = Counter((kind, index) for r in results for kind, index in r["collision_obstacles"])
    return {f"{kind} {index}": n for (kind, index), n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))}


def paper_obstacles_hit(rows: list[dict], spec: str) -> dict[str, int]:
    """``obstacles_hit`` of one controller summed over the conditions run in ``paper``."""
    total = sum((Counter(r["obstacles_hit"]) for r in rows if r["controller"] == spec and r["obstacles_hit"] is not None),
                Counter())
    return dict(total.most_common())


TAIL_SEGMENT = contract.NUM_JOINTS  # the body's segments: 0 (the head) to NUM_JOINTS (the tail)


def body_parts(segments: list[int]) -> dict:
    """Collision events by the part of the body that began them: the head, the tail, the rest."""
    return {"head": sum(s == 0 for s in segments), "body": sum(0 < s < TAIL_SEGMENT for s in segments),
            "tail": sum(s == TAIL_SEGMENT for s in segments)}


def _f(v, fmt):
    return "-" if v is None else format(v, fmt)


def _parts(p: dict) -> str:
    n = p["head"] + p["body"] + p["tail"]
    return " / ".join(f"{p[k]}" + (f" ({100 * p[k] / n:.0f}%)" if n else "") for k in ("head", "body", "tail"))


def table(rows: list[dict], command: str, which: str) -> str:
    lines = [f"Made by `{command}` (seeds: {which} range, train/seeds.py).", "",
             "| controller | condition | success (95% interval) | collision failures | timeouts | collision-free "
             "successes | collisions: successes / all | collisions begun by head / body / tail | steps: successes / all |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lo, hi = r["wilson95"]
        lines.append(
            f"| {r['controller']} | {r['condition']}: {r['what']} | {r['success']}/{r['episodes']} = "
            f"{100 * r['success_rate']:.1f}% ({100 * lo:.1f}-{100 * hi:.1f}%) | {r['collision_failures']} | {r['timeouts']} | "
            f"{r['collision_free']} | {_f(r['collisions_mean_success'], '.2f')} / {r['collisions_mean_all']:.2f} | "
            f"{_parts(r['collisions_begin'])} | {_f(r['steps_mean_success'], '.0f')} / {r['steps_mean_all']:.0f} |")
    lines += ["", f"Where the collisions in `paper` are (every condition but layouts; the {HIT_LIST} obstacles hit most, "
              "with their centres; collisions.png):", "", "| controller | collision events | obstacles hit most |",
              "| --- | --- | --- |"]
    cylinders = arena_mod.load_layout("paper").cylinders
    for spec in dict.fromkeys(r["controller"] for r in rows):
        hit = paper_obstacles_hit(rows, spec)
        where = ", ".join(f"{key}{_centre(key, cylinders)}: {n}" for key, n in list(hit.items())[:HIT_LIST])
        lines.append(f"| {spec} | {sum(hit.values())} | {where or '-'} |")
    return "\n".join(lines) + "\n"


HIT_LIST = 5


def _centre(key: str, cylinders) -> str:
    kind, index = key.split()
    if kind != "cylinder":
        return ""
    x, y = cylinders[int(index)]
    return f" at ({x:.2f}, {y:.2f})"


def representative(results: list[dict], controller: int, condition: int = 0) -> dict:
    """The episodes a figure should show (``episode.representative``): the successful run of
    median steps, and a typical failure."""
    rs = [r for r in results if r["controller"] == controller and r["condition"] == condition]
    return {label: rs[k] for label, k in episode_mod.representative(rs).items()}
