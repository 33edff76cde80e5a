"""The trained-controller files: best.pkl (genome + configs) and best.json (the same, plain).

best.pkl holds a dict of builtins and one ``neat.DefaultGenome``: the NEAT config as ini text,
the task config as a dict, the arena spec. Loading uses a restricted unpickler that admits
only neat-python's genome and gene classes, plain builtins and numpy's numeric scalars
(a genome pickled by plain neat-python often has a numpy fitness; they are read as Python
numbers), so a crafted pickle cannot run code.

neat-python's own files are read too: a pickled ``neat.DefaultGenome`` (with its NEAT config)
and the network JSON of ``neat.export.export_network_json`` (format 1.0, feed-forward
networks), which carries its config's shape in itself (``network_json_genome``).
"""

from __future__ import annotations

import gzip
import io
import json
import os
import pickle
import tempfile
from pathlib import Path
from typing import Any

import neat

from snakeneat.neat_config import neat_config_from_text

FORMAT = "snake-neat-controller/1"


class GenomeFileError(ValueError):
    """A controller file is missing, unreadable, unsafe or not what it should be."""


_ALLOWED = {
    ("neat.genome", "DefaultGenome"),
    ("neat.genes", "DefaultNodeGene"),
    ("neat.genes", "DefaultConnectionGene"),
    ("builtins", "set"),
    ("builtins", "frozenset"),
    ("collections", "OrderedDict"),
}


_NUMPY_SCALAR = {("numpy._core.multiarray", "scalar"), ("numpy.core.multiarray", "scalar")}  # numpy 2, numpy 1
_NUMPY_DTYPE = {("numpy", "dtype")}
NUMERIC_KINDS = "biuf"  # bool, int, unsigned, float: numpy scalars that are plain data


def _numpy_dtype(*args: Any) -> Any:
    import numpy as np
    dtype = np.dtype(*args)
    if dtype.kind not in NUMERIC_KINDS:
        raise GenomeFileError(f"refusing to unpickle a numpy {dtype} value: only numeric scalars are data")
    return dtype


def _numpy_scalar(dtype: Any, data: bytes = b"") -> Any:
    """numpy's scalar constructor for a numeric dtype only, read as the Python number it is."""
    import numpy as np
    if not isinstance(dtype, np.dtype) or dtype.kind not in NUMERIC_KINDS or not isinstance(data, bytes):
        raise GenomeFileError("refusing to unpickle a numpy scalar that is not a number")
    return np.frombuffer(data, dtype=dtype, count=1)[0].item()


class _SafeUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _ALLOWED:
            return super().find_class(module, name)
        if (module, name) in _NUMPY_SCALAR:
            return _numpy_scalar
        if (module, name) in _NUMPY_DTYPE:
            return _numpy_dtype
        raise GenomeFileError(f"refusing to unpickle {module}.{name}: only neat-python genomes, builtins and "
                              "numeric numpy scalars are allowed")


def safe_load_pickle(path: str | Path) -> Any:
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise GenomeFileError(f"{path}: {e.strerror}") from None
    try:
        return _SafeUnpickler(io.BytesIO(data)).load()
    except GenomeFileError as e:
        raise GenomeFileError(f"{path}: {e}") from None
    except Exception as e:
        raise GenomeFileError(f"{path}: not a readable pickle ({type(e).__name__}: {e})") from None


def plain_file_mode() -> int:
    """The mode a plain ``open`` gives a new file: 0666 less the umask. mkstemp's temp file
    is 0600, which renamed over as it is would leave every result readable by its owner only."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def read_json(path: Path) -> dict[str, Any]:
    """A JSON file, plain or gzipped (``.gz``: how protocol records are committed); a file that
    cannot be read as JSON is a ValueError naming it."""
    opener = gzip.open if path.suffix == ".gz" else open
    try:
        with opener(path, "rt") as fh:
            doc: dict[str, Any] = json.load(fh)
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: cannot read it as JSON ({e})") from None
    return doc


def write_atomic(path: str | Path, data: bytes | str) -> None:
    """Write to a temp file beside ``path`` and rename it over, so a failure leaves no half file.

    The file gets the mode a plain ``open`` would give it (``plain_file_mode``).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, plain_file_mode())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def genome_to_dict(genome: Any) -> dict[str, Any]:
    nodes = {str(k): {"bias": n.bias, "response": n.response, "activation": n.activation, "aggregation": n.aggregation,
                      "time_constant": getattr(n, "time_constant", 1.0)}
             for k, n in sorted(genome.nodes.items())}
    conns = [{"in": k[0], "out": k[1], "weight": c.weight, "enabled": bool(c.enabled),
              "innovation": getattr(c, "innovation", None)} for k, c in genome.connections.items()]
    return {"key": genome.key, "fitness": genome.fitness, "nodes": nodes, "connections": conns}


def genome_from_dict(d: dict[str, Any], genome_config: Any) -> neat.DefaultGenome:
    """Rebuild a genome; connection order is kept (neat-python evaluates links in it)."""
    g = neat.DefaultGenome(d["key"])
    g.fitness = d.get("fitness")
    for k, n in d["nodes"].items():
        node = neat.genes.DefaultNodeGene(int(k))
        node.bias, node.response = float(n["bias"]), float(n["response"])
        node.activation, node.aggregation = n["activation"], n["aggregation"]
        node.time_constant = float(n.get("time_constant", 1.0))
        g.nodes[int(k)] = node
    for c in d["connections"]:
        key = (int(c["in"]), int(c["out"]))
        cg = neat.genes.DefaultConnectionGene(key, innovation=c.get("innovation"))
        cg.weight, cg.enabled = float(c["weight"]), bool(c["enabled"])
        g.connections[key] = cg
    return g


def controller_record(genome: Any, neat_config_text: str, task: dict[str, Any] | None, arena: str) -> dict[str, Any]:
    return {"format": FORMAT, "genome": genome, "neat_config": neat_config_text, "task": task, "arena": arena}


def save_controller(out_dir: Path, genome: Any, neat_config_text: str, task: dict[str, Any] | None, arena: str) -> None:
    rec = controller_record(genome, neat_config_text, task, arena)
    write_atomic(out_dir / "best.pkl", pickle.dumps(rec, protocol=4))
    save_controller_json(out_dir / "best.json", genome, neat_config_text, task, arena)


def save_controller_json(path: Path, genome: Any, neat_config_text: str, task: dict[str, Any] | None,
                         arena: str) -> None:
    """The controller as best.json (loadable wherever best.pkl is)."""
    plain = dict(controller_record(genome, neat_config_text, task, arena), genome=genome_to_dict(genome))
    write_atomic(path, json.dumps(plain, indent=1) + "\n")


NETWORK_JSON_VERSION = "1.0"
_NETWORK_CONFIG = """# The shape of a network read from neat-python's network JSON (snakeneat.genome_io).
[NEAT]
fitness_criterion = max
fitness_threshold = 1
no_fitness_termination = True
pop_size = 2
reset_on_extinction = False

[DefaultGenome]
num_inputs = {num_inputs}
num_outputs = {num_outputs}
num_hidden = 0
feed_forward = True
initial_connection = unconnected
activation_default = {activation_default}
activation_options = {activations}
activation_mutate_rate = 0.0
aggregation_default = {aggregation_default}
aggregation_options = {aggregations}
aggregation_mutate_rate = 0.0
bias_init_mean = 0.0
bias_init_stdev = 1.0
bias_max_value = 1e30
bias_min_value = -1e30
bias_mutate_power = 0.0
bias_mutate_rate = 0.0
bias_replace_rate = 0.0
response_init_mean = 1.0
response_init_stdev = 0.0
response_max_value = 1e30
response_min_value = -1e30
response_mutate_power = 0.0
response_mutate_rate = 0.0
response_replace_rate = 0.0
weight_init_mean = 0.0
weight_init_stdev = 1.0
weight_max_value = 1e30
weight_min_value = -1e30
weight_mutate_power = 0.0
weight_mutate_rate = 0.0
weight_replace_rate = 0.0
enabled_default = True
enabled_mutate_rate = 0.0
compatibility_disjoint_coefficient = 1.0
compatibility_weight_coefficient = 0.5
conn_add_prob = 0.0
conn_delete_prob = 0.0
node_add_prob = 0.0
node_delete_prob = 0.0

[DefaultSpeciesSet]
compatibility_threshold = 3.0

[DefaultStagnation]
species_fitness_func = max
max_stagnation = 20
species_elitism = 0

[DefaultReproduction]
elitism = 0
survival_threshold = 0.2
"""


def shape_config(num_inputs: int, num_outputs: int, activations: list[str], aggregations: list[str]) -> str:
    """The NEAT config of a network read from outside (neat-python's network JSON, a dense-MLP
    file): its shape and the functions its nodes use, nothing to evolve."""
    acts = sorted(set(activations)) or ["identity"]
    aggs = sorted(set(aggregations)) or ["sum"]
    return _NETWORK_CONFIG.format(num_inputs=num_inputs, num_outputs=num_outputs, activations=" ".join(acts),
                                  aggregations=" ".join(aggs), activation_default=acts[0], aggregation_default=aggs[0])


def network_json_genome(path: Path, doc: dict[str, Any]) -> dict[str, Any]:
    """A controller record from neat-python's network JSON: the genome of its nodes and
    connections (each node's links in the file's order, which is neat-python's evaluation
    order) and a NEAT config of its shape. GenomeFileError for anything but format 1.0 of a
    feed-forward network of neat-python's built-in functions with neat's key convention."""
    if doc.get("format_version") != NETWORK_JSON_VERSION:
        raise GenomeFileError(f"{path}: neat-python network JSON format {doc.get('format_version')!r}: "
                              f"snake-export reads format {NETWORK_JSON_VERSION}")
    if doc.get("network_type") != "feedforward":
        raise GenomeFileError(f"{path}: a {doc.get('network_type')} network: snake-export reads feed-forward networks "
                              "(neat.nn.FeedForwardNetwork) only")
    try:
        topo = doc["topology"]
        n_in, n_out = int(topo["num_inputs"]), int(topo["num_outputs"])
        if list(topo["input_keys"]) != [-k for k in range(1, n_in + 1)] or list(topo["output_keys"]) != list(range(n_out)):
            raise GenomeFileError(f"{path}: input keys {topo['input_keys']} and output keys {topo['output_keys']} are not "
                                  "neat-python's -1..-n and 0..m-1")
        nodes = [n for n in doc["nodes"] if n["type"] != "input"]
        for n in nodes:
            for kind in ("activation", "aggregation"):
                if n[kind].get("custom"):
                    raise GenomeFileError(f"{path}: node {n['id']} has the custom {kind} {n[kind]['name']!r}: only "
                                          f"neat-python's built-in {kind} functions can be exported")
        text = shape_config(n_in, n_out, [n["activation"]["name"] for n in nodes], [n["aggregation"]["name"] for n in nodes])
        meta = doc.get("metadata", {})
        genome = {"key": int(meta.get("genome_id", 0) or 0), "fitness": meta.get("fitness"),
                  "nodes": {str(int(n["id"])): {"bias": float(n["bias"]), "response": float(n["response"]),
                                                "activation": n["activation"]["name"],
                                                "aggregation": n["aggregation"]["name"]} for n in nodes},
                  # the file has no innovation numbers: the order of the connections stands in for them
                  "connections": [{"in": int(c["from"]), "out": int(c["to"]), "weight": float(c["weight"]),
                                   "enabled": bool(c.get("enabled", True)), "innovation": k + 1}
                                  for k, c in enumerate(doc["connections"])]}
    except (KeyError, TypeError, ValueError) as e:
        if isinstance(e, GenomeFileError):
            raise
        raise GenomeFileError(f"{path}: malformed network JSON ({type(e).__name__}: {e})") from None
    return {"format": FORMAT, "genome": genome, "neat_config": text, "task": None, "arena": None}


def load_controller(path: str | Path, neat_config_path: str | Path | None = None) -> tuple[Any, neat.Config, str, Any, Any]:
    """Read best.pkl, best.json, neat-python's network JSON, a dense-MLP file (.npz,
    snakeneat/mlp_file.py), or a bare pickled genome plus ``neat_config_path``.

    Returns (genome, neat.Config, neat config text, task dict or None, arena or None).
    """
    path = Path(path)
    if not path.is_file():
        raise GenomeFileError(f"{path}: no such file")
    if path.suffix == ".npz":
        from snakeneat import mlp_file  # it writes with this module's helpers
        rec = mlp_file.record(path)
    elif path.suffix == ".json":
        try:
            rec = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise GenomeFileError(f"{path}: not valid JSON ({e})") from None
        if isinstance(rec, dict) and "network_type" in rec:
            rec = network_json_genome(path, rec)
        if not isinstance(rec, dict) or rec.get("format") != FORMAT:
            raise GenomeFileError(f"{path}: not a snake-neat controller file (format {FORMAT}) nor neat-python's "
                                  "network JSON")
    else:
        rec = safe_load_pickle(path)
        if isinstance(rec, neat.DefaultGenome):
            if neat_config_path is None:
                raise GenomeFileError(f"{path}: a bare genome needs its NEAT config: pass --config FILE")
            rec = {"format": FORMAT, "genome": rec, "neat_config": Path(neat_config_path).read_text(), "task": None, "arena": None}
        if not isinstance(rec, dict) or rec.get("format") != FORMAT or not isinstance(rec.get("genome"), neat.DefaultGenome):
            raise GenomeFileError(f"{path}: not a snake-neat controller file nor a neat-python genome")
    text = rec["neat_config"] if neat_config_path is None else Path(neat_config_path).read_text()
    config = neat_config_from_text(text, controller_shape=False)
    genome = rec["genome"]
    if isinstance(genome, dict):
        try:
            genome = genome_from_dict(genome, config.genome_config)
        except (KeyError, TypeError, ValueError) as e:
            raise GenomeFileError(f"{path}: malformed genome ({type(e).__name__}: {e})") from None
    gc = config.genome_config
    wanted = set(gc.output_keys)
    if not wanted <= set(genome.nodes):
        raise GenomeFileError(f"{path}: genome lacks output nodes {sorted(wanted - set(genome.nodes))} of its config")
    bad_inputs = {k[0] for k in genome.connections if k[0] < 0} - set(gc.input_keys)
    if bad_inputs:
        raise GenomeFileError(f"{path}: genome uses inputs {sorted(bad_inputs)} its config ({gc.num_inputs} inputs) does not have")
    return genome, config, text, rec.get("task"), rec.get("arena")


def controller_size(genome: Any, config: Any) -> dict[str, Any]:
    """Parameters as the paper counts them: enabled weights, biases and responses in use."""
    net = neat.nn.FeedForwardNetwork.create(genome, config)
    weights = sum(len(links) for *_, links in net.node_evals)
    nodes = len(net.node_evals)
    params = weights + 2 * nodes
    return {"parameters": params, "weights": weights, "nodes": nodes, "size_kb": round(params * 4 / 1024, 2)}


def store(controller: str | Path, out_dir: Path, task: str | None = None) -> None:
    """Write ``controller`` (best.pkl, best.json or a run's generations/NNNN.json) as
    out_dir/best.pkl and best.json, with ``task`` (a preset or TOML) instead of its own."""
    from snakeneat import task as task_mod
    genome, config, text, own_task, arena = load_controller(controller)
    if task:
        new = task_mod.load_task(task)
        if new.num_inputs != config.genome_config.num_inputs:
            raise task_mod.ConfigError(f"task {task} feeds {new.num_inputs} inputs; the genome's config has "
                                       f"{config.genome_config.num_inputs}")
        own_task = new.to_dict()
    save_controller(out_dir, genome, text, own_task, arena or "paper")


def main(argv: list[str] | None = None) -> int:
    """``python -m snakeneat.genome_io CONTROLLER OUT_DIR [--task TASK]``: write CONTROLLER
    (best.pkl or best.json, e.g. a run's generations/NNNN.json) as OUT_DIR/best.pkl and
    best.json; with ``--task``, on that task instead of its own (the same genome with, say, a
    retuned gait: the task is baked into its export)."""
    import argparse

    from snakeneat.cli_options import fail
    prog = "python -m snakeneat.genome_io"
    parser = argparse.ArgumentParser(prog=prog, description=(main.__doc__ or "").split("\n\n")[0].replace("``", ""))
    parser.add_argument("controller", help="best.pkl, best.json or a run's generations/NNNN.json")
    parser.add_argument("out_dir", type=Path, help="folder to write best.pkl and best.json into")
    parser.add_argument("--task", help="task preset or TOML to store with the genome instead of its own")
    args = parser.parse_args(argv)
    try:
        store(args.controller, args.out_dir, args.task)
    except (ValueError, OSError) as e:
        return fail(prog, e)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
