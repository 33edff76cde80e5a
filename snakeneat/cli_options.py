"""The options every snake-* command spells the same way, as argparse parent parsers.

``parents(json=True, seed=1, workers=True)`` returns the parent parsers for those options,
with that default where one is given; a command passes them to its own
``ArgumentParser(parents=...)``. Bad input is reported by ``fail`` on one line and exits
with ``EXIT_BAD_INPUT`` (2, as argparse itself does) in every command.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import textwrap

from snakeneat.task import START_JITTER, preset_names

EXIT_BAD_INPUT = 2
JITTER_TEXT = "%g,%g" % START_JITTER


def parents(*, json: bool = False, seed: int | None = None, workers: bool = False, arena: str | None = None,
            task: str | None | bool = False, jitter: bool = False) -> list[argparse.ArgumentParser]:
    """Parent parsers for the options asked for (``task=None``: a --task without default)."""
    out = []

    def parent() -> argparse.ArgumentParser:
        p = argparse.ArgumentParser(add_help=False)
        out.append(p)
        return p

    if arena is not None:
        parent().add_argument("--arena", default=arena,
                              help=f"paper, random:SEED, a layout file, or a comma list such as paper,random:1-5 "
                                   f"where the command takes several (default: {arena})")
    if task is not False:
        parent().add_argument("--task", default=task,
                              help=f"task preset ({', '.join(preset_names())}) or a task TOML"
                                   + (f" (default: {task})" if task else " (default: the controller's own)"))
    if jitter:
        parent().add_argument("--jitter", default=JITTER_TEXT, metavar="M,DEG",
                              help=f"bounds of jittered starts: metres, degrees, uniform (default: {JITTER_TEXT})")
    if seed is not None:
        parent().add_argument("--seed", type=int, default=seed, help=f"random seed (default: {seed})")
    if workers:
        parent().add_argument("--workers", type=int, default=os.cpu_count() or 1,
                              help="worker processes (default: all cores); 1 = in this process")
    if json:
        parent().add_argument("--json", action="store_true", help="one JSON object on stdout, progress on stderr")
    return out


def summary(doc: str | None) -> str:
    """A module docstring's first paragraph as one line of --help (reST's ``x`` as `x`)."""
    return " ".join((doc or "").split("\n\n")[0].split()).replace("``", "`")


def with_commands(doc: str | None, commands: dict[str, tuple[str, str]], without: str) -> str:
    """--help's description for a command that has commands of its own (``commands``: name to
    its module and what it does): the docstring, a line for each command, then what it does
    without one. For ``argparse.RawDescriptionHelpFormatter``, which keeps these lines."""
    paragraphs = [textwrap.fill(summary(par), 79) for par in (doc or "").strip().split("\n\n")]
    table = "".join(f"  {name:<12}{what}\n" for name, (_, what) in commands.items())
    return "\n\n".join(paragraphs) + "\n\ncommands (each has its own --help):\n" + table + "\n" + textwrap.fill(without, 79)


def run_command(argv: list[str], commands: dict[str, tuple[str, str]]) -> int | None:
    """The exit code of the command ``argv`` begins with, run from its module's ``main``;
    None when its first word names none of ``commands``."""
    if not argv or argv[0] not in commands:
        return None
    code: int = importlib.import_module(commands[argv[0]][0]).main(argv[1:])
    return code


def no_command(prog: str, word: str, commands: dict[str, tuple[str, str]], also: str = "") -> int:
    """One line for an argument that names no command (``also``: what else it could have been)."""
    return fail(prog, f"no command{also} {word!r}; the commands are {', '.join(commands)} ({prog} --help)")


def nothing_named(prog: str, commands: dict[str, tuple[str, str]], without: str) -> int:
    """One line for a command run with no arguments at all: what it takes (``without``: what
    it runs without a command)."""
    return fail(prog, f"name a command ({', '.join(commands)}) or {without} ({prog} --help)")


def parse_jitter(text: str) -> tuple[float, float]:
    """``M,DEG`` to (metres, degrees), both >= 0; ValueError otherwise."""
    try:
        m, deg = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--jitter takes metres,degrees (like {JITTER_TEXT}), not {text!r}") from None
    if m < 0 or deg < 0:
        raise ValueError("--jitter bounds must be 0 or more")
    return m, deg


def error_text(e: BaseException) -> str:
    """An exception as a user reads it: an OSError as ``file: reason`` (not ``[Errno 2] ...``)."""
    if isinstance(e, OSError) and e.strerror:
        return f"{e.filename}: {e.strerror}" if e.filename else e.strerror
    return str(e)


def fail(prog: str, message: str | BaseException) -> int:
    """Print ``prog: error: message`` on one line to stderr (an exception by ``error_text``);
    the exit code for bad input."""
    text = message if isinstance(message, str) else error_text(message)
    print(f"{prog}: error: {text}", file=sys.stderr, flush=True)
    return EXIT_BAD_INPUT
