"""Reading and checking a neat-python config file: for training, export and evaluation alike.

neat-python 2.0 silently ignores misspelled keys in [DefaultGenome]; a run with a typo
would train something other than what the file says. ``load_neat_config`` refuses any key
neat-python does not read there, a network that is not feed-forward, and a shape that does
not match the task's input set.

One project key lives beside neat-python's, in its own section: ``[SnakeNEAT]
hidden_activation`` is the activation a node gets when a mutation adds it (neat-python gives
every new node ``activation_default``, the outputs' too, so a config cannot otherwise grow
nonlinear hidden nodes under linear outputs). It is kept on the genome config as
``hidden_activation`` (None: neat-python's rule).
"""

from __future__ import annotations

import configparser
import functools
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

import neat

from snakeneat import contract

NEAT_TANH_SCALE = 2.5  # neat-python's tanh_activation: tanh(2.5 z)


class NeatConfigError(ValueError):
    """A NEAT config file is wrong; the message names the file and the problem."""


def load_neat_config(path: str | Path, controller_shape: bool = True, num_inputs: int = contract.LIDAR_USED_RAYS) -> neat.Config:
    """Read and validate ``path``. ``controller_shape``: insist on ``num_inputs`` inputs (the
    task's input set: 120 rays for ``paper``) and 2 outputs."""
    path = Path(path)
    if not path.is_file():
        raise NeatConfigError(f"{path}: no such NEAT config file")
    parser = configparser.ConfigParser()
    try:
        parser.read(path)
    except configparser.Error as e:
        raise NeatConfigError(f"{path}: not a valid ini file: {e.message.splitlines()[0]}") from None
    if parser.has_section("DefaultGenome"):
        known = _genome_keys()
        for key in parser["DefaultGenome"]:
            if key not in known:
                raise NeatConfigError(f"{path}: unknown key '{key}' in [DefaultGenome]")
    config = _neat_config(path)
    g = config.genome_config
    g.hidden_activation = _hidden_activation(parser, path, g.activation_options)
    if not g.feed_forward:
        raise NeatConfigError(f"{path}: feed_forward must be True (the exported controller is feed-forward)")
    if controller_shape and (g.num_inputs != num_inputs or g.num_outputs != 2):
        raise NeatConfigError(
            f"{path}: num_inputs = {g.num_inputs}, num_outputs = {g.num_outputs}; the task's input set needs "
            f"{num_inputs} inputs and 2 outputs (omega, phi0)")
    return config


def neat_config_from_text(text: str, controller_shape: bool = True,
                          num_inputs: int = contract.LIDAR_USED_RAYS) -> neat.Config:
    """``load_neat_config`` of a config held as text (as controller records hold theirs)."""
    fd, tmp = tempfile.mkstemp(suffix=".ini")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        return load_neat_config(tmp, controller_shape, num_inputs)
    finally:
        os.unlink(tmp)


PROJECT_SECTION = "SnakeNEAT"


def _hidden_activation(parser: configparser.ConfigParser, path: Path, options: Iterable[str]) -> str | None:
    if not parser.has_section(PROJECT_SECTION):
        return None
    section = parser[PROJECT_SECTION]
    unknown = next((k for k in section if k != "hidden_activation"), None)
    if unknown is not None:
        raise NeatConfigError(f"{path}: unknown key '{unknown}' in [{PROJECT_SECTION}] (it knows hidden_activation)")
    value = section.get("hidden_activation")
    if value is None:
        return None
    if value not in options:
        raise NeatConfigError(f"{path}: [{PROJECT_SECTION}] hidden_activation = {value} is not one of "
                              f"activation_options ({' '.join(options)})")
    return value


@functools.cache
def _genome_keys() -> frozenset[str]:
    """Every key neat-python reads in [DefaultGenome]. DefaultGenomeConfig lists its parameters
    before it reads them: constructed from nothing, it fails on the first, with the list built."""
    cls = neat.genome.DefaultGenomeConfig
    probe = cls.__new__(cls)
    try:
        cls.__init__(probe, {"node_gene_type": neat.genes.DefaultNodeGene,
                             "connection_gene_type": neat.genes.DefaultConnectionGene})
    except RuntimeError:
        pass
    return frozenset(p.name for p in probe._params)


def _neat_config(path: Path) -> neat.Config:
    try:
        return neat.Config(neat.DefaultGenome, neat.DefaultReproduction, neat.DefaultSpeciesSet,
                           neat.DefaultStagnation, str(path))
    except Exception as e:  # neat raises RuntimeError, ValueError, KeyError ... with multi-line text
        raise NeatConfigError(f"{path}: {str(e).splitlines()[0] if str(e) else type(e).__name__}") from None
