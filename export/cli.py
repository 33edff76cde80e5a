"""snake-export: a trained genome to dependency-free C99 (controller.c/.h) and its float32 twin."""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

from snakeneat import __version__, genome_io
from snakeneat import task as task_mod
from snakeneat.cli_options import fail
from snakeneat.export.generate import generate
from snakeneat.export.plan import ExportError, build_plan, fold_affine


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-export", description=__doc__)
    ap.add_argument("genome", help="best.pkl or best.json from snake-train, a dense-MLP policy.npz (docs/porting.md), "
                                   "neat-python's network JSON, or a pickled neat.DefaultGenome with --config")
    ap.add_argument("-o", "--output", type=Path, default=Path("firmware/controller.c"), help="C source (default: firmware/controller.c)")
    ap.add_argument("--header", type=Path, help="header path (default: beside the C file, .h)")
    ap.add_argument("--twin", type=Path, help="Python twin path (default: beside the C file, controller_twin.py)")
    ap.add_argument("--config", help="NEAT config of a bare pickled genome")
    ap.add_argument("--task", help="task preset or TOML for a bare genome (default: the genome file's own, else paper)")
    ap.add_argument("--net-only", action="store_true", help="only snake_net_eval, for a genome of any shape")
    form = ap.add_mutually_exclusive_group()
    form.add_argument("--fold-affine", action="store_true", help="emit y = A x + c (every node identity/sum)")
    form.add_argument("--fold-when-affine", action="store_true",
                      help="the firmware's form: folded when every node is identity/sum, else table-driven")
    ap.add_argument("--quantize", choices=["int8"], default=None,
                    help="int8: the network in int8 with int32 sums (TensorFlow Lite's requantisation), for parts "
                         "without an FPU; identity, relu and tanh hidden nodes, identity outputs, sum aggregation (export/quantize.py)")
    ap.add_argument("--report", action="store_true", help="print the network's size figures and write nothing")
    ap.add_argument("--json", action="store_true", help="with --report: one JSON object on stdout")
    return ap


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def report(plan, folded: bool) -> dict:
    nodes, conns = len(plan.nodes), plan.connections
    out = {"inputs": plan.num_inputs, "outputs": plan.num_outputs, "nodes": nodes, "enabled_connections": conns,
           "parameters": plan.parameters, "size_kb_at_4_bytes": round(plan.parameters * 4 / 1024, 2),
           "mode": "fold-affine" if folded else "table"}
    if folded:
        fp = fold_affine(plan)
        out["folded_parameters"] = fp.parameters
        out["table_bytes"] = {"weights": 4 * fp.num_inputs * fp.num_outputs, "biases": 4 * fp.num_outputs}
    else:
        out["table_bytes"] = {"node_records": 12 * nodes, "source_indices": 2 * conns, "weights": 4 * conns,
                              "output_indices": 2 * plan.num_outputs}
    out["table_bytes_total"] = sum(out["table_bytes"].values())
    return out


def _write_all(files: dict[Path, str]) -> None:
    """Write every file to a temp name first; rename only when all are written."""
    temps = []
    try:
        for path, text in files.items():
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
            temps.append((tmp, path))
            os.fchmod(fd, genome_io.plain_file_mode())
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
        for tmp, path in temps:
            os.replace(tmp, path)
    except BaseException:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
        raise


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    argv = sys.argv[1:] if argv is None else argv
    try:
        genome, neat_config, neat_text, task_dict, _arena = genome_io.load_controller(args.genome, args.config)
        plan = build_plan(genome, neat_config)
        if args.quantize and args.fold_affine:
            raise ExportError("--quantize int8 is table-driven: it does not go with --fold-affine")
        if args.fold_affine:
            fold_affine(plan)  # refuses a network that is not affine
        args.fold_affine = not args.quantize and (args.fold_affine or (args.fold_when_affine and plan.affine))
        task = task_mod.resolve_task(args.task, task_dict, args.genome)
        if not args.net_only and (plan.num_inputs != task.num_inputs or plan.num_outputs != 2):
            raise ExportError(f"a controller of input set {task.inputs.set} needs {task.num_inputs} inputs and 2 outputs; "
                              f"this genome has {plan.num_inputs} and {plan.num_outputs}"
                              + ("" if task_dict else " (no task is stored with it: give --task)")
                              + ": or use --net-only")
    except (ValueError, OSError) as e:
        return fail("snake-export", e)
    if args.report:
        r = report(plan, args.fold_affine)
        print(json.dumps(r) if args.json else "\n".join(f"{k:22s} {v}" for k, v in r.items()))
        return 0
    c_path = args.output
    h_path = args.header or c_path.with_suffix(".h")
    twin_path = args.twin or c_path.with_name("controller_twin.py")
    task_json = json.dumps(task.to_dict(), sort_keys=True)
    genome_json = json.dumps(genome_io.genome_to_dict(genome), sort_keys=True)
    provenance = [
        f"genome sha256 {_sha(genome_json)} (key {genome.key}, {len(plan.nodes)} nodes, {plan.connections} connections)",
        f"NEAT config sha256 {_sha(neat_text)}",
        f"task config sha256 {_sha(task_json)}",
        f"tool snake-export {__version__}",
        "command snake-export " + " ".join(argv),
    ]
    try:
        files = generate(plan, c_name=c_path.name, header_name=h_path.name, twin_name=twin_path.name, provenance=provenance,
                         task=task.to_dict(), net_only=args.net_only, folded=args.fold_affine,
                         quantized=args.quantize == "int8")
        _write_all({c_path: files[c_path.name], h_path: files[h_path.name], twin_path: files[twin_path.name]})
    except (ValueError, OSError) as e:
        return fail("snake-export", e)
    print(f"snake-export: wrote {c_path}, {h_path}, {twin_path} ({plan.parameters} parameters, "
          f"{'int8' if args.quantize else 'folded' if args.fold_affine else 'table'} mode)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
