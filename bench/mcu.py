"""``snake-bench mcu``: flash, RAM and instructions of the controller on each target.

Builds the target's image (make -C firmware mcu TARGET=NAME), runs the measurement image
under QEMU with ``-singlestep -d exec,nochain`` (one log line per instruction) and counts
the instructions between the markers main_mcu.c places around the network, one controller
step, one whole scan through the application core, and each parity vector's scan in turn
(the worst of them). QEMU has no cycle model: these are instructions, not cycles, and a
time at a clock is a lower bound. Sizes come from the target's ``nm -S`` of the linked image,
counting only the controller's own symbols (network, gait, application core, CAN codec)
and the libgcc routines linked in (soft float, division);
startup, semihosting, the test vectors and main are left out.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from snakeneat import genome_io
from snakeneat.bench import ROOT
from snakeneat.export.plan import ExportError, build_plan
from snakeneat.export.quantize import input_ranges, quantize
from snakeneat.hil_sim.transport import firmware_value, make_firmware

FIRMWARE = ROOT / "firmware"


# The targets of firmware/Makefile's table, with a clock typical of a part of each core: the
# worst scan is timed at these, one instruction a cycle (a lower bound: QEMU counts
# instructions, and no part runs one a cycle from flash with wait states).
TARGET_CLOCKS_MHZ = {"m4f": (168.0,), "m3": (72.0,), "m0": (16.0, 48.0), "rv32": (320.0,), "rv32f": (144.0,)}
TARGET_PARTS = {"m4f": "Cortex-M4F, hard float (QEMU mps2-an386; at 168 MHz: an STM32F407)",
                "m3": "Cortex-M3, soft float (QEMU mps2-an385; at 72 MHz: an STM32F103)",
                "m0": "Cortex-M0, soft float (QEMU microbit; at 16 MHz: the nRF51822, at 48 MHz: an STM32F0)",
                "rv32": "RV32IMAC, soft float (QEMU sifive_e; at 320 MHz: the FE310's E31)",
                "rv32f": "RV32IMAFC, hard float (QEMU virt; at 144 MHz: a CH32V307)"}
TARGETS = tuple(TARGET_CLOCKS_MHZ)


def qemu_command(target: str = "m4f") -> list[str]:
    """How ``target``'s image runs: the emulator and the firmware Makefile's QEMU_RUN, its one definition."""
    return firmware_value("qemu-args", target).split()


def tool(target: str, name: str) -> str:
    """``target``'s binutils program ``name`` (nm, size)."""
    return firmware_value("mcu-tool", target) + name


# what the controller's own flash and RAM are made of, by symbol name
GROUPS = {
    "network": re.compile(r"^snake_(net_eval|nodes|source|weight|output_index|activate|aggregate|weighted_sum|dot"
                          r"|copy_quads|v|zero|a|c|expf|tanhf|sinf|logf|pow2"
                          r"|qnodes|qsource|qweight|q|acc|acc_scale|srdhm|rdbpot|requantize)$"),
    "gait": re.compile(r"^snake_(ctrl_\w+|joint_phase|quantize_proximity|quantize_unit)$"),
    "core": re.compile(r"^snake_(app_\w+|on_\w+|send\w*|fault_tick|result_\w+|straight|sat8)$"),
    "codec": re.compile(r"^snake_bus_\w+$"),
    # libgcc's routines linked into the image: the controller's soft float where the core has
    # no FPU, integer division where it has no divider (the Cortex-M0); an alias (__aeabi_fadd,
    # __addsf3) counts once
    "libgcc": re.compile(r"^__(?!global_pointer)\w+$"),
}


class ToolMissing(RuntimeError):
    pass


PACKAGES = {"arm": "gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm",
            "riscv": "gcc-riscv64-unknown-elf picolibc-riscv64-unknown-elf qemu-system-misc"}


def packages(target: str = "m4f") -> str:
    """The Debian packages of ``target``'s toolchain and emulator."""
    return PACKAGES["riscv" if target.startswith("rv32") else "arm"]


def require_tools(target: str = "m4f") -> None:
    tools = [tool(target, "gcc"), tool(target, "nm"), qemu_command(target)[0]]
    missing = [t for t in tools if shutil.which(t) is None]
    if missing:
        raise ToolMissing(f"{', '.join(missing)} not found: apt-get install {packages(target)}")


def build(ctrl_dir: Path, build_dir: Path, target: str = "m4f") -> None:
    make_firmware("mcu", ctrl_dir, build_dir, target)


def symbol_sizes(elf: Path, groups: dict = GROUPS, target: str = "m4f") -> dict:
    out = subprocess.run([tool(target, "nm"), "-S", "--size-sort", str(elf)], capture_output=True, text=True, check=True).stdout
    sizes = {g: {"flash": 0, "ram": 0} for g in groups}
    seen: set[int] = set()
    for line in out.splitlines():
        parts = line.split()
        if len(parts) != 4 or int(parts[0], 16) in seen:
            continue
        seen.add(int(parts[0], 16))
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


def marked_regions(elf: Path, workdir: Path, regions: int | None = None, target: str = "m4f") -> tuple[list[int], str]:
    """Instructions between the pairs of snake_mark calls of an image run under QEMU
    -singlestep (region 0 first: the markers' own cost, taken off the others; ``regions``:
    how many pairs there must be, None for any number), and its stdout."""
    nm = subprocess.run([tool(target, "nm"), str(elf)], capture_output=True, text=True, check=True).stdout
    mark = next(int(line.split()[0], 16) for line in nm.splitlines() if line.endswith(" snake_mark"))
    log = workdir / "exec.log"
    # A PPO policy's 48 scans on a soft-float core log about 80 million instructions: minutes
    # alone, several times that on a loaded machine. The count does not depend on the time.
    run = subprocess.run([*qemu_command(target), "-kernel", str(elf), "-singlestep", "-d", "exec,nochain", "-D", str(log)],
                         capture_output=True, text=True, timeout=1800, check=True)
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
    if (regions is not None and len(hits) != 2 * regions) or len(hits) % 2 or not hits:
        raise RuntimeError(f"expected {2 * regions if regions else 'pairs of'} marker hits in the instruction log, "
                           f"found {len(hits)}")
    raw = [hits[2 * k + 1] - hits[2 * k] for k in range(len(hits) // 2)]
    return [r - raw[0] for r in raw[1:]], run.stdout


def count_instructions(elf: Path, workdir: Path, target: str = "m4f") -> dict:
    """main_mcu.c's regions: the network, one controller step and one scan through a fresh
    core on parity vector 2, then every parity vector's scan in turn (the worst of them)."""
    (network, step, scan, *scans), stdout = marked_regions(elf, workdir, None, target)
    if "1 scan computed through the core" not in stdout or f"{len(scans)} scans computed in turn" not in stdout:
        raise RuntimeError(f"a measured scan was not computed by the core: {stdout.strip()!r}")
    return {"network": network, "controller_step": step, "scan_through_core": scan,
            "scan_worst_of_vectors": max(scans), "scans_measured": len(scans)}


def measure(model: Path, fold: bool, log=print, target: str = "m4f", quantize: bool = False) -> dict:
    genome, cfg, *_ = genome_io.load_controller(model)
    plan = build_plan(genome, cfg)
    with tempfile.TemporaryDirectory(prefix="snake-bench-mcu-") as tmp_name:
        tmp = Path(tmp_name)
        ctrl = tmp / "ctrl"
        from snakeneat.export.cli import main as export_main
        args = [str(model), "-o", str(ctrl / "controller.c")] + (["--fold-affine"] if fold else []) \
            + (["--quantize", "int8"] if quantize else [])
        if export_main(args) != 0:
            raise RuntimeError("snake-export failed")
        build(ctrl, tmp / "build", target)
        elf = tmp / "build" / target / "snake_mcu.elf"
        parity = subprocess.run([*qemu_command(target), "-kernel", str(elf)], capture_output=True, text=True, timeout=120)
        sizes = symbol_sizes(elf, target=target)
        counts = count_instructions(tmp / "build" / target / "snake_measure.elf", tmp, target)
    mode = "int8" if quantize else "fold-affine" if fold else "table"
    conns = 2 * plan.num_inputs if fold else plan.connections
    result = {"mode": mode, "connections_evaluated": conns, "parameters": plan.parameters,
              "parity": parity.stdout.strip().splitlines()[0] if parity.stdout else "", "parity_exit_code": parity.returncode,
              **sizes, "instructions": counts,
              "instructions_per_connection": round(counts["network"] / conns, 2)}
    log(f"  {target} {mode}: flash {sizes['flash_bytes']} B, RAM {sizes['ram_bytes']} B, network {counts['network']} "
        f"instructions ({result['instructions_per_connection']} per connection), controller step "
        f"{counts['controller_step']}, whole scan through the core {counts['scan_through_core']} (worst of "
        f"{counts['scans_measured']}: {counts['scan_worst_of_vectors']}); {result['parity']}")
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


def run_targets(model: Path, targets: tuple[str, ...] = TARGETS, log=print) -> dict:
    """``model`` in the form the firmware carries it (folded where affine, else the table) on
    each target, and in its int8 form where it has one: sizes, instructions and the worst
    scan at the target's typical clocks."""
    from snakeneat.train.controllers import load
    for target in targets:
        require_tools(target)
    period_ms = 1e3 * load(str(model))[1].physics.control_period_s
    fold = is_affine(model)
    log(f"{model} ({'fold-affine' if fold else 'table'}) on {', '.join(targets)}: instructions, not cycles")
    out: dict = {"benchmark": "mcu-targets", "model": str(model), "form": "fold-affine" if fold else "table",
                 "unit": "instructions (QEMU -singlestep), not cycles; times at a clock are lower bounds "
                         "(one instruction a cycle)", "control_period_ms": period_ms, "targets": {}}
    try:
        plan = build_plan(*genome_io.load_controller(model)[:2])
        quantize(plan, input_ranges(plan.num_inputs, None))
        int8 = True
    except ExportError as e:
        log(f"no int8 form: {e}")
        int8 = False
    for target in targets:
        got = {"part": TARGET_PARTS[target], **_with_clocks(measure(model, fold=fold, log=log, target=target),
                                                            target, period_ms)}
        if int8:
            got["int8"] = _with_clocks(measure(model, fold=False, log=log, target=target, quantize=True), target, period_ms)
            got["int8"]["network_over_float"] = got["int8"]["instructions"]["network"] / got["instructions"]["network"]
        out["targets"][target] = got
    return out


def _with_clocks(got: dict, target: str, period_ms: float) -> dict:
    worst = got["instructions"]["scan_worst_of_vectors"]
    got["worst_scan_at_clock"] = [{"clock_mhz": mhz, "ms_lower_bound": worst / (1e3 * mhz),
                                   "share_of_control_period": worst / (1e3 * mhz) / period_ms}
                                  for mhz in TARGET_CLOCKS_MHZ[target]]
    return got
