"""A prototype behind docs/results/navigation.md's "amplitude tapered along the body": a
record, not part of the project (it patches the controller layer in this process instead of
changing the deployment contract).

    python docs/results/joint-taper/taper-prototype.py CONTROLLER S1,S2,...,S8 STARTS LAYOUTS

Joint i's serpenoid amplitude is alpha x S_i (joint 1 at the head; 1,1,1,1,1,1,1,1 is the
controller as it is). models/nav-v6's collisions begin at the head link and at the tail link
(82 and 80 of 168 in the protocol's nominal condition, almost none between): a smaller wave
at the ends sweeps the ends less far. Runs CONTROLLER on the protocol's selection episodes
(STARTS a paper condition, LAYOUTS random layouts; 20 10 are the 110 of `snake-train pick`)
in one process and prints one JSON line.
"""
import json
import statistics
import sys
import time

from snakeneat.train import protocol
from snakeneat.train.neat_controller import NeatController

controller, scales = sys.argv[1], [float(v) for v in sys.argv[2].split(",")]
starts, layouts = int(sys.argv[3]), int(sys.argv[4])

_orig_init = NeatController.__init__


def __init__(self, *a, **kw):
    _orig_init(self, *a, **kw)
    L = self.layer
    if getattr(L, "_tapered", None) == scales:
        return
    assert len(scales) == len(L.JOINT_PHASE)
    alpha = [L._f(L._F_ALPHA * s) for s in scales]
    orig = L.Controller.gait_step

    def gait_step(ctrl, omega, phi0, heading):
        # the layer's own step with alpha = 1, then each joint's wave scaled: the offset and
        # the slew are the layer's (target = alpha_i sin(...) + offset for every joint)
        saved = L._F_ALPHA
        L._F_ALPHA = L._f(1.0)
        try:
            unit = orig(ctrl, omega, phi0, heading)
        finally:
            L._F_ALPHA = saved
        offset = L._f(ctrl.phi0 * L._F_OFFSET_SCALE)
        servo = []
        for i in range(len(L.JOINT_PHASE)):
            target = L._f(L._f(alpha[i] * L.sinf(L._f(ctrl.theta - L.JOINT_PHASE[i]))) + offset)
            q = L._f(target * L._F_SERVO_PER_RAD)
            counts = L._trunc(L._f(q + (0.5 if q >= 0.0 else -0.5)))
            servo.append(max(-L.SERVO_LIMIT, min(L.SERVO_LIMIT, counts)))
        return servo

    L.Controller.gait_step = gait_step
    L._tapered = scales


NeatController.__init__ = __init__

t = time.time()
res = protocol.run([controller], starts, layouts, which="select", workers=1)
ok = [r for r in res if r["reached_goal"]]
print(json.dumps({"controller": controller, "scales": scales, "episodes": len(res), "reached": len(ok),
                  "coll_per_ep": round(statistics.fmean(r["collisions"] for r in res), 3),
                  "clean": sum(r["collisions"] == 0 for r in ok),
                  "steps": round(statistics.fmean(r["steps"] for r in ok)),
                  "parts": protocol.body_parts([x for r in res for x in r["collision_segments"]]),
                  "wall_s": round(time.time() - t)}))
