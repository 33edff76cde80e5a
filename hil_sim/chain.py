"""The main job: the shipped controller through the whole chain, and the paper's table.

export (snake-export --fold-when-affine, or --quantize int8, into out/firmware/ctrl) -> build
(make -C firmware host CTRL=..., and the board's image where the ARM toolchain exists) -> size
and instructions on the board (snake-bench mcu) -> one episode of snake-sil over the bus with
that firmware and the task it was exported for -> where the toolchain exists, the first
PIL_STEPS steps of it with the board's image itself in the loop (snake-sil --target mcu),
checked against the host build -> a Markdown table beside the paper's rows. Every step uses
the one model given, in the one form; firmware/generated (the committed export) is not
touched.

``python -m snakeneat.hil_sim.chain [--model M] [--quantize int8] [--board m4f|m3|m0|rv32|rv32f] [--out DIR]``:
the model is exported, built, measured and run, all of it (the simulator runs the task it
was exported with). The board is the Cortex-M4F or the RV32IMAFC, or the Cortex-M3, the
Cortex-M0 or the RV32IMAC without an FPU, where a PPO policy goes in int8 (docs/porting.md, "Which
controller").
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from snakeneat import SHIPPED_MODEL
from snakeneat.bench import mcu as bench_mcu
from snakeneat.export.plan import build_plan
from snakeneat.genome_io import controller_size, load_controller, read_json, write_atomic
from snakeneat.hil_sim import cli as sil_cli
from snakeneat.hil_sim import pil
from snakeneat.hil_sim.transport import build_host_firmware
from snakeneat.task import START_JITTER
from snakeneat.train.sim import episode as episode_mod
from snakeneat.train.sim.episode import jittered_start
from snakeneat.train.sim.results import PAPER_ROWS

ROOT = Path(__file__).resolve().parents[1]
PIL_STEPS = 100  # PIL runs about 14 control steps a second (QEMU's UART): a short check, not the episode


def part(board: str) -> str:
    """The board's processor as the reports name it: "Cortex-M4F" (snake-bench mcu's part names)."""
    return bench_mcu.TARGET_PARTS[board].split(",")[0]


def export_and_build(model: Path, work: Path, log=print, quantize: bool = False) -> tuple[Path, Path]:
    """The model exported in the form the shipped firmware carries (folded if it is affine,
    else table-driven), or in int8 with ``quantize``, into ``work/ctrl`` and the host firmware
    built from it into ``work/build``: (controller folder, binary)."""
    from snakeneat.export.cli import main as export_main

    ctrl, build = (work / "ctrl").resolve(), (work / "build").resolve()
    form = ["--quantize", "int8"] if quantize else ["--fold-when-affine"]
    log(f"1. export {model} (snake-export {' '.join(form)} -o {ctrl}/controller.c)")
    if export_main([str(model), *form, "-o", str(ctrl / "controller.c")]) != 0:
        raise RuntimeError(f"snake-export {model} failed")
    log(f"2. build the host firmware from it (make -C firmware host CTRL={ctrl} BUILD={build})")
    return ctrl, build_host_firmware(ctrl, build)


def run(model: Path, out: Path, log=print, quantize: bool = False, board: str = "m4f") -> dict:
    genome, cfg, *_ = load_controller(model)
    size = controller_size(genome, cfg)
    ctrl, binary = export_and_build(model, out / "firmware", log, quantize)
    target = None
    try:
        bench_mcu.require_tools(board)
        log(f"3. build the {part(board)} image and measure it under QEMU (snake-bench mcu)")
        # the form firmware/generated ships, folded where the genome is affine; or int8
        fold = build_plan(genome, cfg).affine and not quantize
        target = bench_mcu.measure(model, fold=fold, log=log, target=board, quantize=quantize)
    except bench_mcu.ToolMissing as e:
        log(f"3. skipped the target: {e}")
    protocol_dir = model.parent / ("int8" if quantize else "protocol")  # the protocol of the form exported
    start = representative_start(model, protocol_dir)
    where = f"the start of the protocol's median successful nominal run (seed {start[0]:,})" if start else "the nominal start"
    log(f"4. one episode over the bus (snake-sil: the task the firmware was exported for), from {where}")
    dx, dy, dyaw = start[1] if start else (0.0, 0.0, 0.0)
    args = sil_cli.build_parser().parse_args(["--firmware", str(binary), "--controller", str(ctrl), f"--start={dx!r},{dy!r},{dyaw!r}",
                                              "--log", str(out / "sil.log"), "--plot", str(out / "sil-trajectory.png")])
    code, sil = sil_cli.run(args, log)
    if sil is None or code:
        raise RuntimeError(f"snake-sil failed: {(sil or {}).get('error', 'see above')}")
    pil = run_pil(ctrl, binary.parents[1], out, log, board) if target is not None else None
    name = str(model.resolve().relative_to(ROOT)) if model.resolve().is_relative_to(ROOT) else str(model)
    table = render(sil, size, target, pil, "median protocol start" if start else "nominal start", name, board)
    report = protocol_dir / "protocol.md"
    if report.is_file():  # the controller's evaluation protocol, committed beside it
        table += f"\nThe evaluation protocol of this controller ({report.relative_to(ROOT) if report.is_relative_to(ROOT) else report}, " \
                 "held-out seeds; one episode above is one draw):\n\n" + _protocol_rows(report.read_text(), name)
    write_atomic(out / "results.md", table)
    print(table)
    return {"sil": sil, "size": size, "target": target, "pil": pil}


def run_pil(ctrl: Path, build: Path, out: Path, log=print, board: str = "m4f") -> dict:
    """The first PIL_STEPS steps on the board's PIL image and on the host build: the same to the bit?"""
    log(f"5. the {part(board)} image in the loop for {PIL_STEPS} steps (make -C firmware mcu-pil "
        f"TARGET={board}; snake-sil --target mcu --board {board} --max-steps {PIL_STEPS}), against the host build")
    image = pil.build_image(ctrl, build, board)
    runs = {}
    for name, how in (("mcu", ["--target", "mcu", "--board", board, "--image", str(image)]),
                      ("host", ["--firmware", str(build / "host" / "snake_ctrl")])):
        args = sil_cli.build_parser().parse_args([*how, "--controller", str(ctrl), "--max-steps", str(PIL_STEPS),
                                                  "--log", str(out / f"pil-{name}.log"), "--plot", str(out / f"pil-{name}.png")])
        code, runs[name] = sil_cli.run(args, log)
        if runs[name] is None or code:
            raise RuntimeError(f"snake-sil --target {name} failed: {(runs[name] or {}).get('error', 'see above')}")
    key = lambda m: (m["steps"], m["collisions"], m["final_head_pose"])  # noqa: E731
    return {"steps": runs["mcu"]["steps"], "same_as_host": key(runs["mcu"]) == key(runs["host"]), **runs["mcu"]["pil"]}


def _protocol_rows(md: str, controller: str | None = None) -> str:
    """The first table of a protocol.md (the conditions), without its preamble or the tables
    after it; with ``controller``, only that controller's rows under the header."""
    lines = md.splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("|"))
    end = next((i for i in range(first, len(lines)) if not lines[i].startswith("|")), len(lines))
    rows = lines[first:end]
    if controller is not None:
        names = [r.split("|")[1].strip() for r in rows[2:]]
        if controller not in names:  # run under another path: the protocol's first controller is the model's
            controller = names[0]
        rows = rows[:2] + [r for r, n in zip(rows[2:], names) if n == controller]
    return "\n".join(rows) + "\n"


def representative_start(model: Path, protocol_dir: Path | None = None) -> tuple[int, tuple[float, float, float]] | None:
    """The seed and start offset of the median successful run of the ``nominal`` condition
    in the protocol committed beside the controller (protocol/protocol.json, or the one in
    ``protocol_dir``: models/X/int8 holds its int8 form's), or None: the
    one episode the main job shows is then a typical one, not whatever the layout's own
    start happens to draw (a previous controller, models/nav v2, failed from it while 97.5%
    of nominal starts succeeded). The model is the protocol's first controller; the file may
    be stored gzipped (protocol.json.gz)."""
    folder = protocol_dir or model.parent / "protocol"
    path = next((p for p in (folder / n for n in ("protocol.json", "protocol.json.gz")) if p.is_file()), None)
    if path is None:
        return None
    doc = read_json(path)
    runs = [r for r in doc["episodes"] if r["controller"] == 0 and r["condition"] == 0]
    k = episode_mod.representative(runs).get("median success")
    if k is None:
        return None
    seed = runs[k]["seed"]
    return seed, jittered_start(seed, START_JITTER)  # the nominal condition's jitter


FORMS = {"fold-affine": "folded", "table": "table-driven", "int8": "int8"}  # snake-bench mcu's modes, in words


def render(sil: dict, size: dict, target: dict | None, pil: dict | None = None, start: str = "nominal start",
           name: str = SHIPPED_MODEL, board: str = "m4f") -> str:
    t = target or {}
    flash = f"{t['flash_bytes'] / 1024:.1f}" if t else "-"
    instr = f"{t['instructions']['controller_step']}" if t else "-"
    short = part(board).removeprefix("Cortex-")
    lines = [
        f"| method | routing time (s) | collisions | goal | size (KB) | parameters | {short} flash (KB) | {short} instructions / step |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
        f"| {name}, this project: firmware over CAN, {sil['arena']}, {start} (measured) | "
        f"{sil['routing_time_10ms_s']:.2f} | {sil['collisions']} | "
        f"{'reached' if sil['reached_goal'] else 'not reached'} | {size['size_kb']:.2f} | {size['parameters']} | {flash} | {instr} |",
    ]
    for name, rt, col, kb, params in PAPER_ROWS:
        lines.append(f"| {name}, reported | {rt:.2f} | {col} | - | {kb if kb else '-'} | {params if params else '-'} | - | - |")
    bus = sil["bus"]
    compute_us = sil["compute_cost_us"]["p50"]  # CTRL_STATUS carries whole microseconds
    compute = "under 1 us" if compute_us == 0 else f"{compute_us} us"
    lines += ["", f"Routing time is steps x 10 ms (the paper's normalisation). Bus load {100 * bus['load_1mbit_worst_case']:.1f}% "
              f"of 1 Mbit/s with worst-case stuffing; controller compute p50 {compute} on the host; "
              f"harness round trip p50 {sil['round_trip_ms']['p50']:.2f} ms. Target figures are the exported form's "
              f"({FORMS[target['mode']] if target else 'table-driven'}) flash and instructions per "
              "control step under QEMU, not cycles."]
    if pil:
        lines += ["", f"Processor-in-the-loop: the {part(board)} image itself under QEMU steered the first {pil['steps']} steps over "
                  "SLCAN on its UART "
                  + ("exactly as the host build (the same pose, to the bit); " if pil["same_as_host"]
                     else "DIFFERENTLY from the host build; ")
                  + f"it counted {pil['instructions_step']['median']:.0f} instructions a control step (median; at most "
                  f"{pil['instructions_step']['max']}) and {pil['instructions_total']['median']:.0f} a scan through the core."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m snakeneat.hil_sim.chain", description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, default=ROOT / SHIPPED_MODEL,
                    help=f"the controller (default: {SHIPPED_MODEL}, the shipped one)")
    ap.add_argument("--quantize", choices=["int8"],
                    help="export the network in int8 (snake-export --quantize int8): the form for a part without an FPU")
    ap.add_argument("--board", choices=pil.BOARDS, default="m4f",
                    help="the board measured and put in the loop: m4f (default) or rv32f (the RV32IMAFC), with an FPU; "
                         "m3 (the Cortex-M3), m0 (the Cortex-M0) or rv32 (the RV32IMAC), without")
    ap.add_argument("--out", type=Path, default=Path("out"))
    args = ap.parse_args(argv)
    try:
        run(args.model, args.out, log=lambda s: print(s, file=sys.stderr, flush=True),
            quantize=args.quantize == "int8", board=args.board)
    except (RuntimeError, ValueError, OSError) as e:
        print(f"chain: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
