"""A genome's exported C compiled for the host and stepped through ctypes: training scores
the firmware's own source.

``snake-export --fold-when-affine`` would write this controller.c for the genome and task
(export.generate, the same call); gcc builds it as a shared library (train/sim/native.py),
and ``step`` is one call of ``snake_ctrl_step``. The float32 twin computes the same bits
(tests/test_export_parity.py), so a genome scores the same either way, some 100 us a step
faster here (snake-bench sim).
"""

from __future__ import annotations

import _ctypes
import ctypes
import weakref

import numpy as np

from snakeneat import __version__, contract
from snakeneat.export.generate import generate
from snakeneat.export.plan import NetPlan
from snakeneat.task import TaskConfig
from snakeneat.train.sim import native


class _State(ctypes.Structure):
    """snake_ctrl_t: theta, omega, phi0, then the travelling offsets where the task has them
    (room to spare otherwise)."""
    _fields_ = [("theta", ctypes.c_float), ("omega", ctypes.c_float), ("phi0", ctypes.c_float),
                ("offset", ctypes.c_float * contract.NUM_JOINTS)]


class _Goal(ctypes.Structure):
    """snake_goal_t."""
    _fields_ = [("bearing", ctypes.c_int16), ("distance_mm", ctypes.c_uint16), ("head_yaw", ctypes.c_int16)]


class CompiledController:
    """``snake_ctrl_step`` of the genome's controller.c; None from ``build`` without gcc."""

    def __init__(self, lib: ctypes.CDLL):
        self._step = lib.snake_ctrl_step
        self._step.argtypes = [ctypes.POINTER(_State), ctypes.c_void_p, ctypes.c_int16, ctypes.POINTER(_Goal),
                               ctypes.c_int16 * contract.NUM_JOINTS]
        self._step.restype = None
        self._init = lib.snake_ctrl_init
        self._init.argtypes = [ctypes.POINTER(_State)]
        self._state, self._goal = _State(), _Goal()
        self._state_ref, self._goal_ref = ctypes.byref(self._state), ctypes.byref(self._goal)
        self._servo = (ctypes.c_int16 * contract.NUM_JOINTS)()
        # ctypes never closes a library: each genome's would stay mapped for the process's life
        weakref.finalize(self, _ctypes.dlclose, lib._handle)
        self.reset()

    @classmethod
    def build(cls, plan: NetPlan, task: TaskConfig) -> "CompiledController | None":
        files = generate(plan, c_name="controller.c", header_name="controller.h", twin_name="controller_twin.py",
                         provenance=[f"tool snake-export {__version__}, built for training"], task=task.to_dict(),
                         net_only=False, folded=plan.affine)
        lib = native.load(files["controller.c"], "controller", headers={"controller.h": files["controller.h"]},
                          cached=False)
        return None if lib is None else cls(lib)

    def reset(self) -> None:
        self._init(self._state_ref)

    def step(self, scan_mm: np.ndarray, heading_counts: int, goal) -> list[int]:
        scan = np.ascontiguousarray(scan_mm, dtype=np.uint16)
        if len(scan) != contract.LIDAR_USED_RAYS:
            raise ValueError(f"step takes {contract.LIDAR_USED_RAYS} ranges, not {len(scan)}")
        g = self._goal
        g.bearing, g.distance_mm, g.head_yaw = goal if goal is not None else (0, 0, 0)
        self._step(self._state_ref, scan.__array_interface__["data"][0], heading_counts, self._goal_ref, self._servo)
        return self._servo[:]

    @property
    def telemetry(self) -> tuple[float, float]:
        return self._state.omega, self._state.phi0
