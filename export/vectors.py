"""Parity vectors for the target, written by an exported twin: the MCU checks them bit for bit.

``python -m snakeneat.export.vectors controller_twin.py vectors.h [--steps N] [--seed S]``
writes a C header of N control steps: the ranges, heading and goal vector in, the network's two outputs
(as float32 bit patterns) and the eight servo counts the twin computes, in order.
"""

from __future__ import annotations

import argparse
import random
import struct
import sys
from pathlib import Path

from snakeneat import contract
from snakeneat.cli_options import fail
from snakeneat.export.twin_loader import load_twin_module
from snakeneat.genome_io import write_atomic


def render(twin, steps: int, seed: int) -> str:
    rng = random.Random(seed)
    ctrl = twin.Controller()
    rows_in, rows_out = [], []
    for k in range(steps):
        if k == 0:
            ranges = [0] * contract.LIDAR_USED_RAYS
        elif k == 1:
            ranges = [contract.LIDAR_NO_RETURN] * contract.LIDAR_USED_RAYS
        else:
            ranges = [rng.choice([rng.randrange(0, 6000), contract.LIDAR_NO_RETURN]) for _ in range(contract.LIDAR_USED_RAYS)]
        heading = rng.randrange(-15000, 15000)
        goal = (rng.randrange(-31416, 31417), rng.choice([rng.randrange(0, 9000), contract.GOAL_BEYOND]),
                rng.randrange(-31416, 31417))
        out = twin.net_eval(twin.inputs_from_sensors(ranges, goal))
        counts = ctrl.step(ranges, heading, goal)
        bits = [struct.unpack("<I", struct.pack("<f", v))[0] for v in out]
        rows_in.append("    { {" + ", ".join(f"{r}u" for r in ranges) + f"}}, {heading}, {{ {goal[0]}, {goal[1]}u, {goal[2]} }} }},")
        rows_out.append("    { {" + ", ".join(f"0x{b:08x}u" for b in bits) + "}, {" + ", ".join(str(c) for c in counts) + "} },")
    return "\n".join([
        "/* Parity vectors written by snakeneat.export.vectors from the exported twin; do not edit. */",
        "#ifndef SNAKE_VECTORS_H", "#define SNAKE_VECTORS_H", "#include <stdint.h>",
        f"#define SNAKE_VECTOR_STEPS {steps}u",
        "typedef struct { uint16_t ranges[SNAKE_RANGES]; int16_t heading; snake_goal_t goal; } snake_vector_in_t;",
        "typedef struct { uint32_t out_bits[SNAKE_NET_OUTPUTS]; int16_t servo[SNAKE_JOINTS]; } snake_vector_out_t;",
        "static const snake_vector_in_t snake_vector_in[SNAKE_VECTOR_STEPS] = {", *rows_in, "};",
        "static const snake_vector_out_t snake_vector_out[SNAKE_VECTOR_STEPS] = {", *rows_out, "};",
        "#endif", ""])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m snakeneat.export.vectors", description=__doc__.splitlines()[0])
    ap.add_argument("twin", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--steps", type=int, default=48)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    try:
        twin = load_twin_module(args.twin)
    except (OSError, ValueError) as e:
        return fail("vectors", e)
    write_atomic(args.out, render(twin, args.steps, args.seed))
    return 0


if __name__ == "__main__":
    sys.exit(main())
