"""snake-bench: benchmarks measured side by side in one run, reported as ratios (JSON with --json)."""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys

from snakeneat import SHIPPED_MODEL
from snakeneat.cli_options import error_text, fail, parents

DEFAULT_MODEL = SHIPPED_MODEL


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="snake-bench", description=__doc__)
    sub = ap.add_subparsers(dest="what", required=True)
    common = parents(json=True)
    sim = sub.add_parser("sim", parents=common, help="paper-style simulation path against the training path; gait speed per physics rate")
    sim.add_argument("--steps", type=int, default=200, help="control steps per path (default: 200)")
    sim.add_argument("--seed", type=int, default=1, help="seed of the paper-config genome that drives both paths")
    sim.add_argument("--repeats", type=int, default=3, help="interleaved repeats of each path; the best counts (default: 3)")
    mcu = sub.add_parser("mcu", parents=common, help="flash, RAM and instructions of the controller on a target under QEMU")
    mcu.add_argument("--model", default=DEFAULT_MODEL, help=f"trained controller (default: {DEFAULT_MODEL})")
    mcu.add_argument("--target", default="m4f", choices=["m4f", "m3", "m0", "rv32", "rv32f", "all"],
                     help="m4f (default): the Cortex-M4F, its table and folded forms and the paper-size network; "
                          "m3, m0, rv32, rv32f or all: the form the firmware carries on each, with the worst scan at "
                          "its typical clocks")
    mcu.add_argument("--peers", action="store_true",
                     help="also the same folded network exported by emlearn (and onnx2c where it builds), on the same QEMU")
    fold = sub.add_parser("fold", parents=common, help="the folded network against the unfolded one: output deviation and episode outcome")
    fold.add_argument("--model", default=DEFAULT_MODEL, help=f"trained controller (default: {DEFAULT_MODEL})")
    fold.add_argument("--arena", default="paper", help="layout of the episode (default: paper)")
    sil = sub.add_parser("sil", parents=common, help="snake-sil against the twin in the simulator: steps per second, bus round trip")
    sil.add_argument("--steps", type=int, default=300, help="control steps of each run (default: 300)")
    sil.add_argument("--repeats", type=int, default=3, help="alternating runs of each; the fastest counts (default: 3)")
    sil.add_argument("--pin-cpu", type=int, default=None, help="CPU of the pinned runs (default: the last one)")
    from snakeneat.hil_sim.pil import BOARDS as PIL_BOARDS
    pil = sub.add_parser("pil", parents=common, help="a board's image in the loop under QEMU against the host build")
    pil.add_argument("--board", default="m4f", choices=PIL_BOARDS,
                     help="the board whose PIL image runs (snake-sil --board; default: m4f)")
    pil.add_argument("--steps", type=int, default=300, help="control steps of each run (default: 300)")
    pil.add_argument("--clock-mhz", type=float, default=None,
                     help="clock the worst scan is timed at, one instruction a cycle (default: the board's in snake-bench mcu: "
                          "168 MHz for the M4F, an STM32F407)")
    breed = sub.add_parser("breed", parents=common, help="breeding with neat-python's crossover against the fixed one: time and equality")
    breed.add_argument("--generations", type=int, default=3, help="generations bred by each (default: 3)")
    breed.add_argument("--seed", type=int, default=1, help="seed of both populations (default: 1)")
    sub.metavar = "{" + ",".join(sub.choices) + "}"  # what a missing one's error names (else its dest)
    args = ap.parse_args(argv)
    log = (lambda s: print(s, file=sys.stderr, flush=True))  # noqa: E731
    if args.what == "sim":
        if args.steps < 1 or args.repeats < 1:
            return fail("snake-bench", "--steps and --repeats must be at least 1")
        from snakeneat.bench import sim as bench_sim
        result = bench_sim.run(steps=args.steps, seed=args.seed, repeats=args.repeats, log=log)
    elif args.what == "breed":
        if args.generations < 1:
            return fail("snake-bench", "--generations must be at least 1")
        from snakeneat.bench import breed as bench_breed
        result = bench_breed.run(generations=args.generations, seed=args.seed, log=log)
    elif args.what == "sil":
        from snakeneat.bench import sil as bench_sil
        try:
            if args.steps < 1 or args.repeats < 1:
                return fail("snake-bench", "--steps and --repeats must be at least 1")
            result = bench_sil.run(steps=args.steps, repeats=args.repeats, pin_cpu=args.pin_cpu, log=log)
        except (RuntimeError, ValueError, OSError) as e:
            return fail("snake-bench", f"{error_text(e)} (build the firmware: make -C firmware)")
    elif args.what == "pil":
        if args.steps < 1 or (args.clock_mhz is not None and args.clock_mhz <= 0):
            return fail("snake-bench", "--steps must be at least 1 and --clock-mhz positive")
        from snakeneat.bench import pil as bench_pil
        from snakeneat.hil_sim.transport import TransportError
        try:
            result = bench_pil.run(steps=args.steps, clock_mhz=args.clock_mhz, log=log, board=args.board)
        except (TransportError, RuntimeError, ValueError, OSError) as e:
            return fail("snake-bench", e)
    elif args.what == "fold":
        from pathlib import Path

        from snakeneat.bench import fold as bench_fold
        try:
            result = bench_fold.run(Path(args.model), args.arena, log=log)
        except (RuntimeError, ValueError, OSError) as e:
            return fail("snake-bench", e)
    elif args.what == "mcu":
        from pathlib import Path

        from snakeneat.bench import mcu as bench_mcu
        try:
            if args.target != "m4f":
                if args.peers:
                    return fail("snake-bench", "--peers measures on the m4f only")
                targets = bench_mcu.TARGETS if args.target == "all" else (args.target,)
                result = bench_mcu.run_targets(Path(args.model), targets, log=log)
            else:
                result = bench_mcu.run(Path(args.model), log=log)
            if args.peers:
                from snakeneat.bench import peers as bench_peers
                result["peers"] = bench_peers.run(bench_mcu.folded_form_model(Path(args.model)), log=log)
        except (bench_mcu.ToolMissing, RuntimeError, ValueError, OSError) as e:  # TransportError is a RuntimeError
            return fail("snake-bench", e)
    result["machine"] = {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version()}
    if args.json:
        print(json.dumps(result))
    else:
        print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
