"""The deployed controller's float32 arithmetic, for the trainer: the same bits as the C.

``controller_layer(task)`` is the controller layer of an export (input scaling, the omega
and phi mapping, the head-angle rule, the serpenoid gait, servo quantisation): the twin
generated for that task, loaded once per process. ``FoldedNet`` evaluates an affine
genome's folded form ``y = A x + c`` with numpy exactly as the folded C does: float32
products, then a float32 running sum starting from c, in input order. ``TableNet``
evaluates a genome of any other shape as the table-driven C does: it is the network of the
twin ``snake-export`` writes for it. Together they make training run the controller the
export puts on the chip, bit for bit, whatever the genome's shape.
"""

from __future__ import annotations

import json
import sys
import types
from functools import cache

import numpy as np

from snakeneat import contract
from snakeneat.export.generate import generate
from snakeneat.export.plan import NetPlan, fold_affine
from snakeneat.task import TaskConfig


class FoldedNet:
    def __init__(self, plan: NetPlan):
        folded = fold_affine(plan)
        self.A = np.array(folded.A, dtype=np.float64).astype(np.float32)
        self.c = np.array(folded.c, dtype=np.float64).astype(np.float32)
        self._buf = np.empty((self.A.shape[0], self.A.shape[1] + 1), dtype=np.float32)

    def __call__(self, x) -> list[float]:
        buf = self._buf
        buf[:, 0] = self.c
        np.multiply(self.A, np.asarray(x, dtype=np.float32), out=buf[:, 1:])
        total = np.add.accumulate(buf, axis=1, dtype=np.float32)[:, -1]  # sequential, in float32
        return [float(total[0]), float(total[1])]


class TableNet:
    """A genome with nonlinear nodes, node by node in float32 in neat-python's connection
    order: the ``net_eval`` of its table-mode twin (the same source ``snake-export`` writes),
    so what training evaluates is what the C computes."""

    def __init__(self, plan: NetPlan):
        files = generate(plan, c_name="controller.c", header_name="controller.h", twin_name="controller_twin.py",
                         provenance=["network for the trainer"], task=None, net_only=True, folded=False)
        module = types.ModuleType("snake_table_net")
        exec(compile(files["controller_twin.py"], "<table net>", "exec"), module.__dict__)
        self._eval = module.net_eval

    def __call__(self, x) -> list[float]:
        return self._eval(x)  # net_eval rounds each input to float32 itself


@cache
def _layer_source(task_json: str) -> str:
    task = json.loads(task_json)
    inputs = task.get("inputs") or {"set": "paper"}
    n_in = inputs["sectors"] + 3 if inputs["set"] == "nav" else contract.LIDAR_USED_RAYS
    empty = NetPlan(n_in, 2, (), (-1, -1))
    files = generate(empty, c_name="controller.c", header_name="controller.h", twin_name="controller_twin.py",
                     provenance=["controller layer for the trainer"], task=task, net_only=False, folded=False)
    return files["controller_twin.py"]


def layer_of(task: TaskConfig) -> types.ModuleType:
    """The controller layer of ``task`` (cached per task)."""
    return controller_layer(json.dumps(task.to_dict(), sort_keys=True))


@cache
def controller_layer(task_json: str) -> types.ModuleType:
    """The twin of an export for this task (its network unused), as a module."""
    name = f"snake_controller_layer_{abs(hash(task_json))}"
    module = types.ModuleType(name)
    exec(compile(_layer_source(task_json), f"<controller layer {name}>", "exec"), module.__dict__)
    sys.modules.setdefault(name, module)
    return module
