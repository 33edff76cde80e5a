"""``snake-bench sil``: snake-sil against the same episode with the twin in the simulator.

Both run the shipped export (firmware/generated, on the task it was exported for) for the
same number of steps in the paper arena, one after the other in this process: control steps
per second of each and their ratio, and the per-step bus round trip (the scan's frames out,
3 back, the firmware's compute included) against the simulation's own cost per step.
"""

from __future__ import annotations

import time
from pathlib import Path

from snakeneat import task as task_mod
from snakeneat.export.twin_loader import TwinController, load_twin_module, twin_task
from snakeneat.hil_sim.harness import Faults, Harness
from snakeneat.hil_sim.transport import open_link
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode

ROOT = Path(__file__).resolve().parents[1]


def _twin_run(env, twin) -> tuple[dict, float]:
    t0 = time.perf_counter()
    m, _ = run_episode(env, twin)
    return m, time.perf_counter() - t0


def _sil_run(env, goal_vector: bool) -> tuple[dict, float, str]:
    link = open_link("socketpair", str(ROOT / "firmware" / "build" / "host" / "snake_ctrl"), log=lambda s: None)
    try:
        harness = Harness(env, link.bus, link.proc, Faults(), 0.5, None, goal_vector=goal_vector)
        t0 = time.perf_counter()
        m = harness.run()
        return m, time.perf_counter() - t0, link.name
    finally:
        link.close()


def run(steps: int = 300, repeats: int = 3, log=print) -> dict:
    """``repeats`` runs of each, alternating twin and snake-sil so that both meet the same
    machine load; the fastest run of each counts (the least disturbed)."""
    twin_path = ROOT / "firmware" / "generated" / "controller_twin.py"
    t = task_mod.from_dict(twin_task(load_twin_module(twin_path)), str(twin_path))
    t = t.replace(episode={"max_steps": steps, "no_progress_window_steps": 0})
    env = SnakeEnv("paper", t, goal_radius="eval")
    twin = TwinController(twin_path)
    twins, sils = [], []
    try:
        for _ in range(repeats):
            twins.append(_twin_run(env, twin))
            sils.append(_sil_run(env, t.inputs.set == "nav"))
    finally:
        env.close()
    m_twin, twin_s = min(twins, key=lambda r: r[1])
    m_sil, sil_s, transport = min(sils, key=lambda r: r[1])
    rt = m_sil["round_trip_ms"]
    sim_ms = 1e3 * sil_s / m_sil["steps"] - (rt["mean"] or 0.0)  # the rest of the step: the simulation
    out = {"benchmark": "sil", "transport": transport, "steps": m_sil["steps"], "repeats": repeats,
           "twin_in_simulator": {"steps_per_s": m_twin["steps"] / twin_s},
           "sil": {"steps_per_s": m_sil["steps"] / sil_s, "round_trip_ms": rt, "compute_us": m_sil["compute_cost_us"]},
           "ratio_sil_over_twin": (m_sil["steps"] / sil_s) / (m_twin["steps"] / twin_s),
           "simulation_ms_per_step": sim_ms,
           "bus_share_of_step": (rt["p50"] or 0.0) / (sim_ms + (rt["p50"] or 0.0)),  # the typical step's
           "same_episode": m_sil["final_head_pose"] == m_twin["final_head_pose"]}
    log(f"  twin in the simulator {out['twin_in_simulator']['steps_per_s']:.0f} steps/s, snake-sil "
        f"{out['sil']['steps_per_s']:.0f} steps/s (ratio {out['ratio_sil_over_twin']:.2f}); bus round trip p50 "
        f"{rt['p50']:.2f} ms against {sim_ms:.2f} ms of simulation per step ({100 * out['bus_share_of_step']:.0f}% of the step); "
        f"same episode: {out['same_episode']}")
    return out
