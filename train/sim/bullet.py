"""PyBullet, imported without its banner.

pybullet's C module writes "pybullet build time: ..." to the process's stderr when it is
imported: a line beside every command's one-line error and one a worker process in every
training log. The simulation imports pybullet from here, with file descriptor 2 pointed at
/dev/null for the import alone; an import that fails still raises, after stderr is back.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def _stderr_silenced() -> Iterator[None]:
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no stderr to silence
        yield
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


with _stderr_silenced():
    import pybullet
    import pybullet_data

__all__ = ["pybullet", "pybullet_data"]
