import dataclasses
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from snakeneat import task as config
from snakeneat.train.sim import arena

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
ARM_TOOLS = ("arm-none-eabi-gcc", "arm-none-eabi-nm", "qemu-system-arm")
needs_arm = pytest.mark.skipif(
    any(shutil.which(t) is None for t in ARM_TOOLS),
    reason="needs gcc-arm-none-eabi, libnewlib-arm-none-eabi and qemu-system-arm (apt-get install them)")
RISCV_TOOLS = ("riscv64-unknown-elf-gcc", "riscv64-unknown-elf-nm", "qemu-system-riscv32")
needs_riscv = pytest.mark.skipif(
    any(shutil.which(t) is None for t in RISCV_TOOLS),
    reason="needs gcc-riscv64-unknown-elf, picolibc-riscv64-unknown-elf and qemu-system-misc (apt-get install them)")
# make test runs the suite on every core (pytest-xdist, --dist loadgroup). Tests that build into
# firmware/build (make -C firmware, snake-sil's own builds) share that folder, and two makes
# writing one binary at once would race: this group keeps them on one worker, one at a time.
builds_in_firmware_tree = pytest.mark.xdist_group("firmware-tree")


def targets(*names: str) -> list:
    """firmware/Makefile's targets as pytest parameters, each skipped where its toolchain is missing."""
    return [pytest.param(t, marks=needs_riscv if t.startswith("rv32") else needs_arm, id=t)
            for t in names or ("m4f", "m3", "m0", "rv32", "rv32f")]


@pytest.fixture(scope="session")
def task():
    return config.load_preset("paper")


@pytest.fixture(scope="session")
def paper():
    return arena.load_layout("paper")


@pytest.fixture(scope="session")
def open_ground(paper):
    """A 80 m square with no cylinders: gait measurements without obstacles."""
    return dataclasses.replace(paper, name="open", cylinders=(), corridor_x=(-40.0, 40.0),
                               corridor_y=(-40.0, 40.0), start=(0.0, 0.0), goal=(0.0, 39.0))


def run_cli(name: str, *args: str, timeout: float = 600, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run an installed console script of this project."""
    exe = BIN / name
    assert exe.exists() or shutil.which(name), f"{name} is not installed in {BIN}"
    return subprocess.run([str(exe if exe.exists() else name), *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd or ROOT)


def terminate_when(cmd: list[str], ready, timeout: float = 300, cwd: Path | None = None) -> tuple[int, str]:
    """Start ``cmd``, send it SIGTERM once ``ready()`` is true (or it has ended, or ``timeout``
    seconds have passed), and return its exit code and stderr: a run killed mid-way."""
    import signal
    import time
    proc = subprocess.Popen(cmd, cwd=cwd or ROOT, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None and not ready():
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=120)[1]
    return proc.returncode, err
