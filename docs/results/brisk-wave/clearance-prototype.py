"""The prototype behind docs/results/navigation.md's "omega slowed, or the amplitude
narrowed, near obstacles": a record, not part of the project (it patches the controller
layer in this process instead of changing the deployment contract).

    python docs/results/brisk-wave/clearance-prototype.py MODE FLOOR RANGE_M STARTS LAYOUTS

MODE omega or alpha (none: models/nav as it is): below RANGE_M of the nearest used ray the
value is scaled linearly from 1 down to FLOOR at contact. Runs models/nav-v6/best.pkl (models/nav when this was measured) on the
protocol's selection episodes (STARTS a paper condition, LAYOUTS random layouts; 20 10 are
the 110 of `snake-train pick`) in one process and prints one JSON line. Measured:
`none 1 0.5 20 10` 110/110, 1.03 collisions an episode, 41 clean, 715 steps; `omega 0.5 0.5
20 10` 110/110, 1.04, 45, 830; `alpha 0.6 0.5 20 10` 9/110; `alpha 0.5 0.8 20 10` 3/110.
"""
import json
import statistics
import sys
import time

from snakeneat.train import protocol
from snakeneat.train.neat_controller import NeatController

mode, s, R = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])  # mode: omega|alpha|none, floor s, range R m
starts, layouts = int(sys.argv[4]), int(sys.argv[5])
R_mm = R * 1000.0

_orig_reset = NeatController.reset
def reset(self):
    _orig_reset(self)
    ctrl, layer = self.ctrl, self.layer
    base_alpha = layer._F_ALPHA
    orig_step, orig_gait = ctrl.step, ctrl.gait_step
    def step(ranges_mm, heading, goal=None, inputs=None):
        d = min(float(min(int(v) for v in ranges_mm)), R_mm)
        g = s + (1.0 - s) * d / R_mm
        if mode == "alpha":
            layer._F_ALPHA = layer._f(base_alpha * g)
            return orig_step(ranges_mm, heading, goal, inputs)
        if mode == "omega":
            def gait(omega, phi0, h):
                return orig_gait(omega * g, phi0, h)
            ctrl.gait_step = gait
            try:
                return orig_step(ranges_mm, heading, goal, inputs)
            finally:
                ctrl.gait_step = orig_gait
        return orig_step(ranges_mm, heading, goal, inputs)
    ctrl.step = step
NeatController.reset = reset

t = time.time()
res = protocol.run(["models/nav-v6/best.pkl"], starts, layouts, which="select", workers=1)
rows = protocol.summarise(res, ["models/nav-v6/best.pkl"])
n = len(res); ok = [r for r in res if r["reached_goal"]]
out = {"mode": mode, "s": s, "R": R, "episodes": n, "reached": len(ok),
       "coll_per_ep": statistics.fmean(r["collisions"] for r in res),
       "coll_per_success": statistics.fmean(r["collisions"] for r in ok),
       "clean": sum(r["collisions"] == 0 for r in ok),
       "steps": statistics.fmean(r["steps"] for r in ok),
       "parts": protocol.body_parts([x for r in res for x in r["collision_segments"]]),
       "wall_s": round(time.time() - t)}
print(json.dumps(out))
