"""``snake-bench sil``: snake-sil against the same episode with the twin in the simulator.

Both run the shipped export (firmware/generated, on the task it was exported for) for the
same number of steps in the paper arena, one after the other in this process: control steps
per second of each and their ratio, and the per-step bus round trip (the scan's frames out,
3 back, the firmware's compute included) against the simulation's own cost per step; snake-sil
both free and with it and the firmware pinned to one CPU (``snake-sil --pin-cpu``).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from snakeneat import task as task_mod
from snakeneat.bench import ROOT
from snakeneat.export.twin_loader import TwinController, load_twin_module, twin_task
from snakeneat.hil_sim.harness import Faults, Harness
from snakeneat.hil_sim.transport import build_host_firmware, open_link, pin_to_cpu
from snakeneat.train.sim.env import SnakeEnv
from snakeneat.train.sim.episode import run_episode


def _twin_run(env, twin) -> tuple[dict, float]:
    t0 = time.perf_counter()
    m, _ = run_episode(env, twin)
    return m, time.perf_counter() - t0


def _sil_run(env, firmware: Path, goal_vector: bool, pin_cpu: int | None = None) -> tuple[dict, float, str]:
    link = open_link("socketpair", str(firmware), log=lambda s: None)
    affinity = os.sched_getaffinity(0)
    try:
        if pin_cpu is not None:
            pin_to_cpu(link, pin_cpu)
        harness = Harness(env, link.bus, link.proc, Faults(), 0.5, None, goal_vector=goal_vector)
        t0 = time.perf_counter()
        m = harness.run()
        return m, time.perf_counter() - t0, link.name
    finally:
        link.close()
        os.sched_setaffinity(0, affinity)


def _figures(m: dict, seconds: float, twin_steps_per_s: float) -> dict:
    rt = m["round_trip_ms"]
    sim_ms = 1e3 * seconds / m["steps"] - (rt["mean"] or 0.0)  # the rest of the step: the simulation
    return {"steps_per_s": m["steps"] / seconds, "round_trip_ms": rt, "compute_us": m["compute_cost_us"],
            "simulation_ms_per_step": sim_ms,
            "bus_share_of_step": (rt["p50"] or 0.0) / (sim_ms + (rt["p50"] or 0.0)),  # the typical step's
            "ratio_sil_over_twin": (m["steps"] / seconds) / twin_steps_per_s}


def run(steps: int = 300, repeats: int = 3, pin_cpu: int | None = None, log=print) -> dict:
    """``repeats`` runs of each, alternating twin, snake-sil and snake-sil with both processes
    on CPU ``pin_cpu`` (default: the last this process may use), so that all meet the same
    machine load; the fastest run of each counts (the least disturbed)."""
    twin_path = ROOT / "firmware" / "generated" / "controller_twin.py"
    t = task_mod.from_dict(twin_task(load_twin_module(twin_path)), str(twin_path))
    t = t.replace(episode={"max_steps": steps, "no_progress_window_steps": 0})
    pin_cpu = max(os.sched_getaffinity(0)) if pin_cpu is None else pin_cpu
    env = SnakeEnv("paper", t, goal_radius="eval")
    twin = TwinController(twin_path)
    firmware = build_host_firmware()
    twins, free, pinned = [], [], []
    try:
        for _ in range(repeats):
            twins.append(_twin_run(env, twin))
            free.append(_sil_run(env, firmware, t.inputs.set == "nav"))
            pinned.append(_sil_run(env, firmware, t.inputs.set == "nav", pin_cpu))
    finally:
        env.close()
    m_twin, twin_s = min(twins, key=lambda r: r[1])
    twin_rate = m_twin["steps"] / twin_s
    best = {name: min(runs, key=lambda r: r[1]) for name, runs in (("sil", free), ("sil_pinned", pinned))}
    out = {"benchmark": "sil", "transport": best["sil"][2], "steps": m_twin["steps"], "repeats": repeats,
           "twin_in_simulator": {"steps_per_s": twin_rate},
           **{name: _figures(m, seconds, twin_rate) for name, (m, seconds, _) in best.items()},
           "pin_cpu": pin_cpu,
           "same_episode": all(m["final_head_pose"] == m_twin["final_head_pose"] for m, _, _ in best.values())}
    for name in ("sil", "sil_pinned"):
        f = out[name]
        log(f"  {name}: {f['steps_per_s']:.0f} steps/s against the twin's {twin_rate:.0f} (ratio "
            f"{f['ratio_sil_over_twin']:.2f}); bus round trip p50 {f['round_trip_ms']['p50']:.3f} ms against "
            f"{f['simulation_ms_per_step']:.2f} ms of simulation per step ({100 * f['bus_share_of_step']:.0f}% of the step)")
    log(f"  same episode: {out['same_episode']}")
    return out
