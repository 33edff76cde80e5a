"""Choosing and opening the CAN transport, and starting the firmware on it."""

from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path

import can

from snakeneat.hil_sim.socketpair_bus import spawn_firmware


class TransportError(RuntimeError):
    """The transport or the firmware could not be set up; the message says how to fix it."""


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


def open_link(can_spec: str, firmware: str, log=lambda s: print(s, file=sys.stderr)):
    """Start ``firmware`` and return (process, python-can bus, transport name)."""
    if not Path(firmware).is_file():
        raise TransportError(f"firmware {firmware} is not built: run make -C firmware")
    if can_spec == "auto":
        can_spec = "vcan0" if kernel_can_interface("vcan0") else "socketpair"
        log(f"snake-sil: --can auto chose {can_spec}" + ("" if can_spec == "vcan0" else " (no kernel CAN interface vcan0)"))
    if can_spec == "socketpair":
        proc, bus = spawn_firmware(firmware)
        return proc, bus, "socketpair"
    if not kernel_can_interface(can_spec):
        raise TransportError(f"no CAN interface {can_spec}: modprobe vcan; ip link add dev {can_spec} type vcan; "
                             f"ip link set up {can_spec} (or use --can socketpair)")
    try:
        bus = can.Bus(interface="socketcan", channel=can_spec)
    except (OSError, can.CanError) as e:
        raise TransportError(f"cannot open {can_spec}: {e}") from e
    proc = subprocess.Popen([firmware, "--can", can_spec], stdin=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return proc, bus, f"socketcan {can_spec}"
