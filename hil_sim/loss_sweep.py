"""``snake-sil loss-sweep``: the compiled controller's success rate under LiDAR frame loss.

For each drop rate and each fault seed, one snake-sil episode (firmware over the bus, the
drops seeded on the sim-to-controller direction) from a start jittered by the same seed
(+-2 cm, +-2 deg), so no episode is the same one repeated; the table gives, per rate, how many
episodes reached the goal, their mean steps and collisions, and the fault counters of
both sides, so a reader sees that the firmware counted what the harness dropped.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

from snakeneat.cli_options import fail
from snakeneat.genome_io import write_atomic
from snakeneat.hil_sim import cli as sil_cli
from snakeneat.task import START_JITTER
from snakeneat.train.sim.episode import jittered_start


def _rates(text: str) -> list[float]:
    rates = [float(v) for v in text.split(",")]
    if not all(0.0 <= r <= 1.0 for r in rates):
        raise ValueError("--drop-rates must be fractions in [0, 1]")
    return rates


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="snake-sil loss-sweep", description=__doc__.splitlines()[0])
    ap.add_argument("--drop-rates", default="0,0.01,0.05,0.2", help="fractions of LIDAR_SEG frames dropped (default: 0,0.01,0.05,0.2)")
    ap.add_argument("--seeds", type=int, default=5, help="fault seeds per rate, 1..N (default: 5)")
    ap.add_argument("--arena", default="paper")
    ap.add_argument("--controller", type=Path, default=sil_cli.DEFAULT_CONTROLLER,
                    help=f"the exported controller the firmware was built from (default: {sil_cli.DEFAULT_CONTROLLER})")
    ap.add_argument("--firmware", default=str(sil_cli.DEFAULT_FIRMWARE))
    ap.add_argument("--can", default="auto")
    ap.add_argument("--out", type=Path, default=Path("out/loss-sweep"),
                    help="folder: every episode's log and trajectory, and loss-sweep.md")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = ap.parse_args(argv)
    err = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    try:
        rates = _rates(args.drop_rates)
        if args.seeds < 1:
            raise ValueError("--seeds must be at least 1")
    except ValueError as e:
        return fail("snake-sil loss-sweep", e)
    rows = []
    for rate in rates:
        episodes = []
        for seed in range(1, args.seeds + 1):
            tag = f"drop{rate:g}-seed{seed}"
            ns = sil_cli.build_parser().parse_args([
                "--can", args.can, "--firmware", args.firmware, "--arena", args.arena, "--controller", str(args.controller),
                "--drop-rate", str(rate), "--seed", str(seed), "--start=%r,%r,%r" % jittered_start(seed, START_JITTER),
                "--log", str(args.out / f"{tag}.log"), "--plot", str(args.out / f"{tag}.png")])
            code, m = sil_cli.run(ns, lambda s: None)
            if m is None or code:
                err(f"snake-sil loss-sweep: error: episode {tag} failed: {(m or {}).get('error', 'see snake-sil')}")
                return 1
            err(f"drop {rate:g} seed {seed}: {'GOAL' if m['reached_goal'] else 'no goal'}, {m['steps']} steps, "
                f"{m['collisions']} collisions, {m['faults_harness']['dropped']} frames dropped")
            episodes.append(m)
        rows.append({
            "drop_rate": rate,
            "episodes": len(episodes),
            "reached": sum(m["reached_goal"] for m in episodes),
            "steps_mean": statistics.fmean(m["steps"] for m in episodes),
            "collisions_mean": statistics.fmean(m["collisions"] for m in episodes),
            "dropped_by_harness": sum(m["faults_harness"]["dropped"] for m in episodes),
            "scans_with_drops_harness": sum(m["faults_harness"]["scans_with_drops"] for m in episodes),
            "scan_faults_firmware": sum(m["faults_firmware"].get("scan_faults", 0) for m in episodes),
            "holds_firmware": sum(m["faults_firmware"].get("holds", 0) for m in episodes),
            "safe_stops_firmware": sum(m["faults_firmware"].get("safe_stops", 0) for m in episodes),
            "out_of_limit_commands": sum(m["faults_harness"]["out_of_limit_commands"] for m in episodes),
        })
    command = "snake-sil loss-sweep " + " ".join(argv)
    table = render(rows, args.arena, command)
    write_atomic(args.out / "loss-sweep.md", table)
    if args.json:
        print(json.dumps({"arena": args.arena, "rows": rows}))
    else:
        print(table)
    return 0


def render(rows: list[dict], arena: str, command: str) -> str:
    lines = [f"# LiDAR frame loss, firmware over CAN, `{arena}`", "", f"Made by `{command}`.", "",
             "| LIDAR_SEG drop rate | goal reached | mean steps | mean collisions | frames dropped | scans that lost a frame "
             "(harness) | scan faults (firmware) | holds / safe stops (firmware) | commands outside the joint limits |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {100 * r['drop_rate']:g}% | {r['reached']}/{r['episodes']} | {r['steps_mean']:.0f} | "
                     f"{r['collisions_mean']:.1f} | {r['dropped_by_harness']} | {r['scans_with_drops_harness']} | "
                     f"{r['scan_faults_firmware']} | {r['holds_firmware']} / {r['safe_stops_firmware']} | "
                     f"{r['out_of_limit_commands']} |")
    lines += ["", "A scan that lost frames is computed when each lost segment came in one of the two scans before "
              "(firmware/core/snake_app.h), else the last command is held once, then the body is stopped straight. "
              "The firmware's counters are the totals of CTRL_STATUS's rolling 8-bit counters. Episode k starts from "
              "a pose jittered by seed k (+-2 cm, +-2 deg). This is a check of the firmware on a few episodes; the "
              "success rates with their intervals are the protocol's (snake-eval protocol, loss-1% and loss-5%)."]
    return "\n".join(lines) + "\n"
