"""A controller by name: a trained genome (best.pkl / best.json), a baseline, or an exported twin.

``load(spec)`` returns the controller and the task it runs with, the one way every command
that runs controllers (snake-eval, its protocol, snake-train pick) turns a spec into them.
"""

from __future__ import annotations

from pathlib import Path

from snakeneat import genome_io
from snakeneat import task as task_mod
from snakeneat.train.neat_controller import NeatController
from snakeneat.train.sim.baselines import BASELINES


def split_spec(spec: str) -> tuple[str, str | None]:
    """``CONTROLLER@TASK`` -> (CONTROLLER, TASK): a controller run with another task (a preset
    name or a TOML file), e.g. ``models/nav/best.pkl@nav-brisk`` to rank gait values of one
    genome without storing copies. A spec without ``@``, or naming a file that exists, is
    returned whole."""
    head, sep, tail = spec.rpartition("@")
    if not sep or not head or not tail or Path(spec).exists():
        return spec, None
    return head, tail


def load(spec: str, task: str | None = None, neat_config: str | None = None):
    """(controller, task) for ``spec``: a baseline name (its own task preset, ``paper``
    unless it names one), ``twin:PATH`` (the task the twin records) or a genome file (the
    task stored with it). ``task`` overrides the task; ``neat_config`` is the NEAT config
    of a bare pickled genome; ``CONTROLLER@TASK`` names the task in the spec (``split_spec``).
    Raises ValueError or OSError on one line."""
    spec, spec_task = split_spec(spec)
    task = task or spec_task
    if spec in BASELINES:
        cls = BASELINES[spec]
        return cls(), task_mod.load_task(task or str(getattr(cls, "TASK", "paper")))
    if spec.startswith("twin:"):
        from snakeneat.export.twin_loader import TwinController, twin_task
        c = TwinController(spec[5:])
        return c, task_mod.resolve_task(task, twin_task(c.module), spec[5:])
    genome, config, _text, task_dict, _arena = genome_io.load_controller(spec, neat_config)
    resolved = task_mod.resolve_task(task, task_dict, spec)
    gc = config.genome_config
    if gc.num_inputs != resolved.num_inputs or gc.num_outputs != 2:
        raise genome_io.GenomeFileError(f"{spec}: config has {gc.num_inputs} inputs and {gc.num_outputs} outputs; "
                                        f"a controller of input set {resolved.inputs.set} needs {resolved.num_inputs} and 2")
    return NeatController(genome, config, resolved), resolved
