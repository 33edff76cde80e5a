"""``snake-bench mcu``: flash, RAM and instructions of the controller on the Cortex-M4F.

Builds the target image (make -C firmware mcu), runs the measurement image under
``qemu-system-arm -singlestep -d exec,nochain`` (one log line per instruction) and counts
the instructions between the markers main_mcu.c places around the network, one controller
step, and one whole scan through the application core. QEMU has no cycle model: these are
instructions, not cycles. Sizes come from ``arm-none-eabi-nm -S`` of the linked image,
counting only the controller's own symbols (network, gait, application core, CAN codec);
startup, semihosting, the test vectors and main are left out.
"""

from __future__ import annotations

import functools
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from snakeneat import genome_io
from snakeneat.bench import ROOT
from snakeneat.export.plan import build_plan

FIRMWARE = ROOT / "firmware"


@functools.cache
def qemu_args() -> list[str]:
    """How the image runs under qemu-system-arm: the firmware Makefile's QEMU_RUN, its one definition."""
    r = subprocess.run(["make", "-s", "-C", str(FIRMWARE), "qemu-args"], capture_output=True, text=True, check=True)
    return r.stdout.split()


# what the controller's own flash and RAM are made of, by symbol name
GROUPS = {
    "network": re.compile(r"^snake_(net_eval|nodes|source|weight|output_index|activate|aggregate|weighted_sum|dot"
                          r"|copy_quads|v|zero|a|c|expf|tanhf|sinf|logf|pow2)$"),
    "gait": re.compile(r"^snake_(ctrl_\w+|joint_phase)$"),
    "core": re.compile(r"^snake_(app_\w+|on_\w+|send\w*|fault_tick|result_\w+|straight|sat8)$"),
    "codec": re.compile(r"^snake_bus_\w+$"),
}


class ToolMissing(RuntimeError):
    pass


def require_tools() -> None:
    missing = [t for t in ("arm-none-eabi-gcc", "arm-none-eabi-nm", "qemu-system-arm") if shutil.which(t) is None]
    if missing:
        raise ToolMissing(f"{', '.join(missing)} not found: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm")


def build(ctrl_dir: Path, build_dir: Path) -> None:
    r = subprocess.run(["make", "-C", str(FIRMWARE), "mcu", f"CTRL={ctrl_dir}", f"BUILD={build_dir}"],
                       capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"make -C firmware mcu failed: {(r.stdout + r.stderr).strip().splitlines()[-1]}")


def symbol_sizes(elf: Path, groups: dict = GROUPS) -> dict:
    out = subprocess.run(["arm-none-eabi-nm", "-S", "--size-sort", str(elf)], capture_output=True, text=True, check=True).stdout
    sizes = {g: {"flash": 0, "ram": 0} for g in groups}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) != 4:
            continue
        size, kind, name = int(parts[1], 16), parts[2].lower(), parts[3]
        for group, pattern in groups.items():
            if pattern.match(name):
                if kind in ("t", "r"):
                    sizes[group]["flash"] += size
                elif kind == "d":
                    sizes[group]["flash"] += size
                    sizes[group]["ram"] += size
                elif kind == "b":
                    sizes[group]["ram"] += size
                break
    total = {"flash": sum(v["flash"] for v in sizes.values()), "ram": sum(v["ram"] for v in sizes.values())}
    return {"by_part": sizes, **{f"{k}_bytes": v for k, v in total.items()}}


def marked_regions(elf: Path, workdir: Path, regions: int) -> tuple[list[int], str]:
    """Instructions between the pairs of snake_mark calls of an image run under QEMU
    -singlestep (region 0 first: the markers' own cost, taken off the others), and its stdout."""
    nm = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    mark = next(int(line.split()[0], 16) for line in nm.splitlines() if line.endswith(" snake_mark"))
    log = workdir / "exec.log"
    run = subprocess.run(["qemu-system-arm", *qemu_args(), "-kernel", str(elf), "-singlestep", "-d", "exec,nochain", "-D", str(log)],
                         capture_output=True, text=True, timeout=300, check=True)
    pat = re.compile(r"\[[0-9a-f]+/([0-9a-f]+)/")
    hits, n = [], 0
    with open(log) as fh:
        for line in fh:
            m = pat.search(line)
            if not m:
                continue
            if int(m.group(1), 16) == mark:
                hits.append(n)
            n += 1
    if len(hits) != 2 * regions:
        raise RuntimeError(f"expected {2 * regions} marker hits in the instruction log, found {len(hits)}")
    raw = [hits[2 * k + 1] - hits[2 * k] for k in range(regions)]
    return [r - raw[0] for r in raw[1:]], run.stdout


def count_instructions(elf: Path, workdir: Path) -> dict:
    (network, step, scan), stdout = marked_regions(elf, workdir, 4)
    if "1 scan computed through the core" not in stdout:  # else region 3 counted a scan that was refused
        raise RuntimeError(f"the measured scan was not computed by the core: {stdout.strip()!r}")
    return {"network": network, "controller_step": step, "scan_through_core": scan}


def measure(model: Path, fold: bool, log=print) -> dict:
    genome, cfg, *_ = genome_io.load_controller(model)
    plan = build_plan(genome, cfg)
    with tempfile.TemporaryDirectory(prefix="snake-bench-mcu-") as tmp_name:
        tmp = Path(tmp_name)
        ctrl = tmp / "ctrl"
        from snakeneat.export.cli import main as export_main
        args = [str(model), "-o", str(ctrl / "controller.c")] + (["--fold-affine"] if fold else [])
        if export_main(args) != 0:
            raise RuntimeError("snake-export failed")
        build(ctrl, tmp / "build")
        elf = tmp / "build" / "mcu" / "snake_mcu.elf"
        parity = subprocess.run(["qemu-system-arm", *qemu_args(), "-kernel", str(elf)], capture_output=True, text=True, timeout=120)
        sizes = symbol_sizes(elf)
        counts = count_instructions(tmp / "build" / "mcu" / "snake_measure.elf", tmp)
    mode = "fold-affine" if fold else "table"
    conns = 2 * plan.num_inputs if fold else plan.connections
    result = {"mode": mode, "connections_evaluated": conns, "parameters": plan.parameters,
              "parity": parity.stdout.strip().splitlines()[0] if parity.stdout else "", "parity_exit_code": parity.returncode,
              **sizes, "instructions": counts,
              "instructions_per_connection": round(counts["network"] / conns, 2)}
    log(f"  {mode}: flash {sizes['flash_bytes']} B, RAM {sizes['ram_bytes']} B, network {counts['network']} instructions "
        f"({result['instructions_per_connection']} per connection), controller step {counts['controller_step']}, "
        f"whole scan through the core {counts['scan_through_core']}; {result['parity']}")
    return result


# The paper-size network (1,216 connections over 27 nodes): where the table form's cost a
# connection is the kernel's, not the nodes' own work (models/nav has 30 connections).
TABLE_REFERENCE = ROOT / "models" / "paper" / "best.pkl"


# An affine nav genome (models/nav v7, where models/nav's stage 3 started): the folded form is the same 2 x 27 + 2 for every
# one, so where the shipped genome has nonlinear nodes (and ships table-driven) the folded
# form is measured on this one.
FOLD_REFERENCE = ROOT / "models" / "nav" / "stage2" / "best.pkl"


def is_affine(model: Path) -> bool:
    genome, cfg, *_ = genome_io.load_controller(model)
    return build_plan(genome, cfg).affine


def folded_form_model(model: Path) -> Path:
    """``model`` if it can be folded, else ``FOLD_REFERENCE``."""
    return model if is_affine(model) else FOLD_REFERENCE


def run(model: Path, log=print) -> dict:
    require_tools()
    log(f"Cortex-M4F (QEMU mps2-an386), {model}: instructions, not cycles (QEMU has no cycle model)")
    out = {"benchmark": "mcu", "model": str(model), "unit": "instructions (QEMU -singlestep), not cycles",
           "table": measure(model, fold=False, log=log)}
    folded = folded_form_model(model)
    if folded != model:
        log(f"{model} has nonlinear nodes (it ships table-driven); the folded form on {folded.relative_to(ROOT)}:")
    out["fold_affine"] = {"model": str(folded.relative_to(ROOT) if folded.is_relative_to(ROOT) else folded),
                          **measure(folded, fold=True, log=log)}
    if model.resolve() != TABLE_REFERENCE.resolve():
        log(f"the table form on the paper-size network, {TABLE_REFERENCE.relative_to(ROOT)}:")
        out["table_paper_size"] = {"model": str(TABLE_REFERENCE.relative_to(ROOT)), **measure(TABLE_REFERENCE, fold=False, log=log)}
    return out
