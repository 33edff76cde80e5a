"""C builds of the simulator's hot loops: compiled once with the host's gcc, loaded with ctypes.

A control step spends most of its time in PyBullet; of the rest, the LiDAR caster and the
float32 controller are Python and numpy doing a few hundred small operations. Their C
forms compute the same IEEE 754 double and float operations in the same order (no FMA
contraction, no fast-math), so they return the same bits, and the tests hold them to the
Python forms on random inputs (tests/test_native.py).

A fixed source (lidar.c) is built into the ``native/`` folder of a cache
(``SNAKE_NEAT_CACHE``, else ``~/.cache/snake-neat``), named by the sha256 of the source, the
compiler and its flags, written to a temporary name and renamed, so parallel workers never
load a half-written file; a genome's controller, built once, goes to a temporary folder
that is gone once the library is open. Without a compiler (``CC``, default gcc) ``load`` returns None and the callers use
their Python forms; ``SNAKE_NEAT_NATIVE=0`` asks for those too.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from functools import cache
from pathlib import Path

# the C is IEEE 754 as written: -ffp-contract=off keeps a * b + c two roundings, as numpy
# and the float32 twin compute it
CFLAGS = ["-std=c99", "-O1", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math", "-Wall", "-Werror"]


class NativeBuildError(RuntimeError):
    """The compiler was found but rejected the source."""


def cache_dir() -> Path:
    return Path(os.environ.get("SNAKE_NEAT_CACHE") or Path.home() / ".cache" / "snake-neat") / "native"


@cache
def compiler() -> str | None:
    """The C compiler's path, or None when native builds are off or there is none."""
    if os.environ.get("SNAKE_NEAT_NATIVE", "1") == "0":
        return None
    return shutil.which(os.environ.get("CC", "gcc"))


@cache
def describe() -> dict | None:
    """What a run records of its C forms: the compiler and its version, or None when the
    Python forms run."""
    cc = compiler()
    if cc is None:
        return None
    version = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout.splitlines()
    return {"compiler": cc, "version": version[0] if version else None, "cflags": CFLAGS}


def _compile(cc: str, source: str, name: str, headers: dict[str, str], out: Path) -> None:
    """Compile ``source`` into the shared library ``out`` by way of a temporary name."""
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{name}.") as tmp:
        src = Path(tmp) / f"{name}.c"
        src.write_text(source)
        for header, text in headers.items():
            (Path(tmp) / header).write_text(text)
        lib = Path(tmp) / f"{name}.so"
        done = subprocess.run([cc, *CFLAGS, f"-I{tmp}", "-o", str(lib), str(src), "-lm"], capture_output=True, text=True)
        if done.returncode != 0:
            raise NativeBuildError(f"{cc} could not build {name}: {done.stderr.strip()[:2000]}")
        os.replace(lib, out)


def load(source: str, name: str, headers: dict[str, str] | None = None, cached: bool = True) -> ctypes.CDLL | None:
    """The shared library of ``source`` (C99), opened; None without a compiler. ``headers``:
    files the source includes. ``cached``: keep the library in ``cache_dir()`` for the next
    process (a fixed source); False builds it in a temporary folder that is gone once it is
    open (a genome's controller, built once)."""
    cc = compiler()
    if cc is None:
        return None
    headers = headers or {}
    if not cached:
        with tempfile.TemporaryDirectory(prefix=f"snake-neat-{name}.") as tmp:
            path = Path(tmp) / f"{name}.so"
            _compile(cc, source, name, headers, path)
            return ctypes.CDLL(str(path))
    key = hashlib.sha256("\0".join([cc, *CFLAGS, source, *(f"{k}\0{v}" for k, v in sorted(headers.items()))]).encode())
    path = cache_dir() / f"{name}-{key.hexdigest()[:20]}.so"
    if not path.is_file():
        _compile(cc, source, name, headers, path)
    return ctypes.CDLL(str(path))
