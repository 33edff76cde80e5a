"""Choosing and opening the CAN transport, and starting the firmware on it."""

from __future__ import annotations

import dataclasses
import functools
import os
import socket
import subprocess
import sys
from pathlib import Path
from typing import Callable

import can

from snakeneat.hil_sim.socketpair_bus import spawn_firmware


class TransportError(RuntimeError):
    """The transport or the firmware could not be set up; the message says how to fix it."""


FIRMWARE = Path(__file__).resolve().parents[1] / "firmware"


def make_firmware(rule: str, ctrl_dir: Path | None = None, build_dir: Path | None = None, board: str | None = None) -> Path:
    """make -C firmware RULE (for another exported controller with ``ctrl_dir``, into
    ``build_dir``, for the target ``board`` of firmware/Makefile's table); the build folder.
    One line of make's output on failure."""
    extra = [f"CTRL={Path(ctrl_dir).resolve()}"] if ctrl_dir else []
    extra += [f"BUILD={Path(build_dir).resolve()}"] if build_dir else []
    extra += [f"TARGET={board}"] if board else []
    r = subprocess.run(["make", "-s", "-C", str(FIRMWARE), rule, *extra], capture_output=True, text=True)
    if r.returncode:
        raise TransportError(f"make -C firmware {rule} failed: {(r.stdout + r.stderr).strip().splitlines()[-1]}")
    return Path(build_dir).resolve() if build_dir else FIRMWARE / "build"


@functools.cache
def firmware_value(rule: str, board: str) -> str:
    """What firmware/Makefile's ``rule`` prints for target ``board`` (qemu-args: how its image
    runs; mcu-tool: its binutils prefix): the Makefile's table is the one definition."""
    r = subprocess.run(["make", "-s", "-C", str(FIRMWARE), rule, f"TARGET={board}"], capture_output=True, text=True)
    if r.returncode:
        raise TransportError(f"make -C firmware {rule} TARGET={board} failed: "
                             f"{(r.stdout + r.stderr).strip().splitlines()[-1]}")
    return r.stdout.strip()


def build_host_firmware(ctrl_dir: Path | None = None, build_dir: Path | None = None) -> Path:
    """make -C firmware host: the host build (of firmware/generated unless ``ctrl_dir``),
    brought up to date (a binary left from an earlier export would run another controller);
    the binary."""
    return make_firmware("host", ctrl_dir, build_dir) / "host" / "snake_ctrl"


@dataclasses.dataclass
class Link:
    """The firmware's process and the bus to it. ``close`` ends both on every exit path and
    returns the process's exit code."""

    proc: subprocess.Popen
    bus: can.BusABC
    name: str
    stop: Callable[[subprocess.Popen], int] = lambda proc: proc.wait(5)  # the host firmware ends when the bus closes

    def close(self) -> int:
        try:
            self.bus.shutdown()
        except can.CanError:
            pass  # the other end is gone already
        try:
            return self.stop(self.proc)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait(5)
        finally:
            if self.proc.poll() is None:  # an exception (Ctrl-C) inside stop: never leave it running
                self.proc.kill()
                self.proc.wait(5)


def pin_to_cpu(link: Link, cpu: int) -> None:
    """Run this process and the firmware's on CPU ``cpu``. In lockstep they never run at once,
    and a wake-up on the same CPU is a plain context switch where one across CPUs waits for
    the other CPU to leave its idle state: most of the round trip on an idle machine."""
    if cpu not in os.sched_getaffinity(0):
        raise TransportError(f"--pin-cpu {cpu}: this process may run on CPUs {sorted(os.sched_getaffinity(0))} only")
    os.sched_setaffinity(0, {cpu})
    os.sched_setaffinity(link.proc.pid, {cpu})


def kernel_can_interface(name: str) -> bool:
    """Whether ``name`` is a CAN interface this process can open (vcan or real)."""
    if not Path(f"/sys/class/net/{name}").exists():
        return False
    try:
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    except (OSError, AttributeError):  # errno 97 where the kernel has no CAN
        return False
    s.close()
    return True


def open_link(can_spec: str, firmware: str, log=lambda s: print(s, file=sys.stderr)) -> Link:
    """Start the host ``firmware`` on the transport ``can_spec``."""
    if not Path(firmware).is_file():
        raise TransportError(f"firmware {firmware} is not built: run make -C firmware")
    if can_spec == "auto":
        can_spec = "vcan0" if kernel_can_interface("vcan0") else "socketpair"
        log(f"snake-sil: --can auto chose {can_spec}" + ("" if can_spec == "vcan0" else " (no kernel CAN interface vcan0)"))
    if can_spec == "socketpair":
        proc, bus = spawn_firmware(firmware)
        return Link(proc, bus, "socketpair")
    if not kernel_can_interface(can_spec):
        raise TransportError(f"no CAN interface {can_spec}: modprobe vcan; ip link add dev {can_spec} type vcan; "
                             f"ip link set up {can_spec} (or use --can socketpair)")
    try:
        bus = can.Bus(interface="socketcan", channel=can_spec)
    except (OSError, can.CanError) as e:
        raise TransportError(f"cannot open {can_spec}: {e}") from e
    proc = subprocess.Popen([firmware, "--can", can_spec], stdin=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return Link(proc, bus, f"socketcan {can_spec}")
