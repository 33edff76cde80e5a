"""``snake-bench pil [--board B]``: a board's image in the loop (the Cortex-M4F by default),
against the host build, in one run.

The same episode (the shipped export, firmware/generated, in the paper arena, limited to
``steps``) runs on the host build over the socketpair and on the PIL image under QEMU over
SLCAN. Reported: the image's instructions per control step during the episode (the core's
scan assembly and the controller step, and the step's inputs, network and gait: the image
measures the two pure parts again on each scan it computed), the worst scan's time at a stated clock against
the control period (instructions are not cycles: an M4F takes 1 to 14 cycles an
instruction, so this is a lower bound of the real time; the clock is the board's of
snake-bench mcu unless given), the image's flash and RAM, control
steps per second of each target and their ratio, and the SLCAN bytes per step.
"""

from __future__ import annotations

import time

from snakeneat import task as task_mod
from snakeneat.bench import ROOT
from snakeneat.bench import mcu as bench_mcu
from snakeneat.export.twin_loader import load_twin_module, twin_task
from snakeneat.hil_sim import pil
from snakeneat.hil_sim.harness import Faults, Harness
from snakeneat.hil_sim.transport import build_host_firmware, open_link
from snakeneat.train.sim.env import SnakeEnv

CTRL = ROOT / "firmware" / "generated"


def _episode(task, link, cost_unit: str) -> tuple[dict, float]:
    env = SnakeEnv("paper", task, goal_radius="eval")
    harness = Harness(env, link.bus, link.proc, Faults(), 2.0, None, goal_vector=task.inputs.set == "nav", cost_unit=cost_unit)
    t0 = time.perf_counter()
    try:
        m = harness.run()
    finally:
        env.close()
    return m, time.perf_counter() - t0


def run(steps: int = 300, clock_mhz: float | None = None, log=print, board: str = "m4f") -> dict:
    clock_mhz = clock_mhz or bench_mcu.TARGET_CLOCKS_MHZ[board][0]
    elf = pil.build_image(board=board)
    host_bin = build_host_firmware()
    task = task_mod.from_dict(twin_task(load_twin_module(CTRL / "controller_twin.py")), str(CTRL))
    task = task.replace(episode={"max_steps": steps})
    link = open_link("socketpair", str(host_bin), log=lambda s: None)
    try:
        m_host, host_s = _episode(task, link, "us")
    finally:
        link.close()
    target = pil.PilTarget(elf, board)
    try:
        link = target.open()
        try:
            m_pil, pil_s = _episode(task, link, "instructions")
            figures = target.figures(m_pil["steps"])
        finally:
            link.close()
    finally:
        target.cleanup()
    period_ms = 1e3 * task.physics.control_period_s
    worst = figures["instructions_total"]["max"]
    out = {"benchmark": "pil", "board": board, "part": bench_mcu.TARGET_PARTS[board], "steps": m_pil["steps"],
           "unit": "instructions (QEMU -icount, counted by the image), not cycles",
           "instructions_step": figures["instructions_step"], "instructions_scan_assembly": figures["instructions_scan_assembly"],
           "instructions_total": figures["instructions_total"], "self_check_1000_nops": figures["self_check_1000_nops"],
           "instructions_step_split": {part: figures[f"instructions_step_{part}"] for part in ("inputs", "network", "gait")},
           "worst_scan_at_clock": {"clock_mhz": clock_mhz, "ms_at_one_instruction_a_cycle": worst / (1e3 * clock_mhz),
                                   "control_period_ms": period_ms, "share_of_period": worst / (1e3 * clock_mhz) / period_ms},
           "image": pil.image_size(elf),
           "steps_per_s": {"pil": m_pil["steps"] / pil_s, "host_sil": m_host["steps"] / host_s},
           "ratio_pil_over_host": (m_pil["steps"] / pil_s) / (m_host["steps"] / host_s),
           "slcan_bytes_per_step": figures["slcan_bytes_per_step"],
           # a real serial line takes 10 bits a byte (8N1): the share of the control period the scan's lines need
           "serial_share_of_period_at_baud": {str(b): 10 * figures["slcan_bytes_per_step"]["to_target"] / b / (period_ms / 1e3)
                                              for b in (115200, 1000000)},
           "pil_round_trip_ms": m_pil["round_trip_ms"],
           "same_episode": (m_pil["steps"], m_pil["collisions"], m_pil["final_head_pose"])
           == (m_host["steps"], m_host["collisions"], m_host["final_head_pose"])}
    split = ", ".join(f"{part} {v['median']:.0f}" for part, v in out["instructions_step_split"].items())
    log(f"  PIL ({board}): {out['steps']} steps, instructions per scan {figures['instructions_total']} (step "
        f"{figures['instructions_step']['median']}: {split}; assembly {figures['instructions_scan_assembly']['median']}); worst "
        f"{100 * out['worst_scan_at_clock']['share_of_period']:.3f}% of the {period_ms:.1f} ms period at {clock_mhz:g} MHz "
        f"(one instruction a cycle); image {out['image']}; {out['steps_per_s']['pil']:.1f} steps/s against "
        f"{out['steps_per_s']['host_sil']:.0f} on the host (ratio {out['ratio_pil_over_host']:.3f}); "
        f"SLCAN {figures['slcan_bytes_per_step']['to_target']:.0f} B/step to the target, "
        f"{figures['slcan_bytes_per_step']['from_target']:.0f} back "
        f"({100 * out['serial_share_of_period_at_baud']['115200']:.0f}% of the period on a 115200 baud line); "
        f"same episode: {out['same_episode']}")
    return out
