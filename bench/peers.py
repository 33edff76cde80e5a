"""``snake-bench mcu --peers``: the shipped network exported by another tool, on the same QEMU.

The folded (affine) form of the model is handed to each peer as the dense layer it is
(27 x 2 weights and 2 biases for models/nav): emlearn (``emlearn.net``, its eml_net C, from
the PyPI package) writes it as an EmlNet (followed by an identity layer: eml_net runs two
layers or more); one image (firmware/port/mcu/main_peer.c) carries
the peer's code and this project's snake_net_eval, evaluates both on the parity vectors'
inputs (float bits printed for each) and marks one evaluation of each for the instruction
count. Compiled with the firmware's flags; a peer's own headers are system headers
(-isystem) when they do not pass -Werror with them, and the JSON says how many warnings
they raise. onnx2c is listed when it can be built here.
"""

from __future__ import annotations

import re
import shutil
import struct
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from snakeneat import genome_io
from snakeneat.bench.mcu import FIRMWARE, marked_regions, symbol_sizes
from snakeneat.export.plan import build_plan, fold_affine

PEER_GROUPS = {"peer": re.compile(r"^(eml_\w+|snake_peer\w*)$"),
               "ours": re.compile(r"^snake_(net_eval|a|c)$")}


def _float(bits: int) -> float:
    return struct.unpack("<f", struct.pack("<I", bits))[0]


def emlearn_source(model: Path) -> tuple[str, str, str]:
    """(peer_net.h, emlearn's include folder, its version) for the folded network of ``model``."""
    import emlearn
    from emlearn import net

    genome, cfg, *_ = genome_io.load_controller(model)
    folded = fold_affine(build_plan(genome, cfg))
    weights = np.array(folded.A, dtype=np.float32).T  # emlearn's layout: inputs x outputs
    n = folded.num_outputs
    # eml_net runs networks of two layers or more: the affine map, then an identity n x n
    # (x * 1 + 0 * y + 0: the same value), which costs it n * n multiply-adds more
    code = net.c_generate_net_loadable(["identity", "identity"], [weights, np.eye(n, dtype=np.float32)],
                                       [np.array(folded.c, dtype=np.float32), np.zeros(n, dtype=np.float32)], "snake_peer")
    code += ("\n#define SNAKE_PEER_EVAL(in, out) "
             "snake_peer_regress((in), SNAKE_NET_INPUTS, (out), SNAKE_NET_OUTPUTS)\n")
    return code, emlearn.includedir, emlearn.__version__


def _header_warnings(tmp: Path, include: str) -> int:
    """Warnings the peer's headers raise under the firmware's flags when they are not system headers."""
    flags = subprocess.run(["make", "-s", "-C", str(FIRMWARE), "mcu-cflags", f"CTRL={tmp / 'ctrl'}", f"BUILD={tmp / 'build'}"],
                           capture_output=True, text=True, check=True).stdout.split()
    flags = [f for f in flags if f != "-Werror"]
    r = subprocess.run(["arm-none-eabi-gcc", *flags, f"-I{tmp / 'peer'}", f"-I{include}", "-c",
                        str(FIRMWARE / "port" / "mcu" / "main_peer.c"), "-o", str(tmp / "probe.o")],
                       capture_output=True, text=True, cwd=FIRMWARE)
    return r.stderr.count("warning:")


def measure_emlearn(model: Path, log=print) -> dict:
    code, include, version = emlearn_source(model)
    with tempfile.TemporaryDirectory(prefix="snake-bench-peer-") as tmp_name:
        tmp = Path(tmp_name)
        from snakeneat.export.cli import main as export_main
        if export_main([str(model), "--fold-affine", "-o", str(tmp / "ctrl" / "controller.c")]) != 0:
            raise RuntimeError("snake-export failed")
        (tmp / "peer").mkdir()
        (tmp / "peer" / "peer_net.h").write_text(code)
        r = subprocess.run(["make", "-C", str(FIRMWARE), "mcu-peer", f"CTRL={tmp / 'ctrl'}", f"BUILD={tmp / 'build'}",
                            f"PEER={tmp / 'peer'}", f"PEER_INC={include}"], capture_output=True, text=True)
        if r.returncode:
            raise RuntimeError(f"make -C firmware mcu-peer failed: {(r.stdout + r.stderr).strip().splitlines()[-1]}")
        elf = tmp / "build" / "m4f" / "snake_peer.elf"
        (peer_instr, ours_instr), stdout = marked_regions(elf, tmp, 3)
        sizes = symbol_sizes(elf, PEER_GROUPS)["by_part"]
        warnings = _header_warnings(tmp, include)
    if "peer errors 0" not in stdout:
        raise RuntimeError(f"the peer's evaluation failed on the target: {stdout.strip().splitlines()[-1]}")
    rows = [[int(v) for v in line.split()[2:]] for line in stdout.splitlines() if re.match(r"peer \d", line)]
    n_out = len(rows[0]) // 2
    exact = sum(row[:n_out] == row[n_out:] for row in rows)
    deviation = max(abs(_float(p) - _float(o)) for row in rows for o, p in zip(row[:n_out], row[n_out:]))
    genome, cfg, *_ = genome_io.load_controller(model)
    conns = 2 * build_plan(genome, cfg).num_inputs
    out = {"name": f"emlearn {version} (eml_net, loadable)", "instructions": peer_instr,
           "instructions_per_connection": round(peer_instr / conns, 2), "flash_bytes": sizes["peer"]["flash"],
           "ram_bytes": sizes["peer"]["ram"], "bit_exact_vectors": f"{exact} of {len(rows)}",
           "max_abs_output_deviation": deviation, "header_warnings_under_our_flags": warnings,
           "ours": {"instructions": ours_instr, "instructions_per_connection": round(ours_instr / conns, 2),
                    "flash_bytes": sizes["ours"]["flash"]},
           "ratio_peer_over_ours_instructions": round(peer_instr / ours_instr, 2)}
    log(f"  emlearn {version}: {peer_instr} instructions ({out['instructions_per_connection']} a connection) against "
        f"our {ours_instr}; flash {out['flash_bytes']} B against {out['ours']['flash_bytes']}; bit-exact on "
        f"{out['bit_exact_vectors']} vectors, max deviation {deviation:.3g}; {warnings} warnings from its headers")
    return out


def onnx2c() -> dict:
    path = shutil.which("onnx2c")
    if path is None:
        return {"name": "onnx2c", "available": False,
                "why": "no onnx2c here: it is not in Debian's or PyPI's index, and building it needs its git "
                       "sources (with the onnx protobuf submodule) and cmake, which this machine cannot fetch"}
    return {"name": "onnx2c", "available": True, "path": path, "measured": False,
            "why": "found, but exporting the network to ONNX needs the onnx package: not measured"}


def run(model: Path, log=print) -> list[dict]:
    return [measure_emlearn(model, log=log), onnx2c()]
