"""The C (gcc, through ctypes) against the twin: bit for bit; both against neat-python.

Tolerance against neat-python's float64 ``activate``: for the paper's affine networks,
|twin - neat| <= 2e-5 * (1 + sum |w_ij x_j| along the network) per output: float32 carries
24 bits, and a sum of n terms of that size can lose n/2 ulp. For networks with every
activation, rtol 1e-3 and atol 1e-3: exp and friends amplify the float32 rounding of their
argument by the slope.
"""

import ctypes
import math
import random

import neat
import numpy as np
import pytest

from exporting import (
    CtrlState,
    bits,
    build_shared,
    c_net,
    config_file,
    export,
    genomes,
    load_twin,
    save,
)
from snakeneat import contract
from snakeneat.export.plan import build_plan, fold_affine
from snakeneat.neat_config import load_neat_config


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    """Net-only exports of genomes that carry every activation and aggregation."""
    tmp = tmp_path_factory.mktemp("mixed")
    ini = config_file(tmp, inputs=7, outputs=3, everything=True)
    cfg = load_neat_config(ini, controller_shape=False)
    out = []
    for k, g in enumerate(genomes(cfg, seed=21, count=5, every_function=True)):
        code, c = export(tmp, save(tmp, g, ini, f"g{k}.pkl"), "--net-only", out_dir=f"o{k}")
        assert code == 0
        out.append((g, cfg, c))
    return out


def net_inputs(n, rng):
    yield [0.0] * n
    yield [1.0] * n
    yield [-1.0] * n
    yield [1e-3 * (i + 1) for i in range(n)]
    for _ in range(60):
        yield [rng.uniform(-3, 3) for _ in range(n)]


def within_float32(net, limit=1e30):
    """Whether every node value, running sum/product and pre-activation of the last
    ``activate`` stayed inside float32's range."""
    for node, _act, agg, bias, response, links in net.node_evals:
        terms = [net.values[i] * w for i, w in links]
        s, p = 0.0, 1.0
        for t in terms:
            s, p = s + t, p * t
            if not (abs(t) < limit and abs(s) < limit and abs(p) < limit):
                return False
        pre = bias + response * agg(terms)
        if not (abs(pre) < limit and abs(net.values[node]) < limit):
            return False
    return True


def test_every_function_is_covered(mixed):
    from snakeneat.export.plan import ACTIVATIONS, AGGREGATIONS, build_plan
    acts, aggs = set(), set()
    for g, cfg, _c in mixed:
        plan = build_plan(g, cfg)
        acts |= {n.activation for n in plan.nodes}
        aggs |= {n.aggregation for n in plan.nodes}
    assert acts == set(ACTIVATIONS) and aggs == set(AGGREGATIONS)


@pytest.mark.parametrize("opt", ["-O0", "-O2", "-Os"])
def test_c_equals_twin_bit_for_bit_every_function(mixed, opt):
    rng = random.Random(5)
    for g, cfg, c in mixed:
        run_c = c_net(build_shared(c, opt), 7, 3)
        twin = load_twin(c.with_name("controller_twin.py"))
        for x in net_inputs(7, rng):
            assert bits(run_c(x)) == bits(twin.net_eval(x)), (c, x)


def test_twin_close_to_neat_every_function(mixed):
    rng = random.Random(6)
    compared = 0
    for g, cfg, c in mixed:
        twin = load_twin(c.with_name("controller_twin.py"))
        net = neat.nn.FeedForwardNetwork.create(g, cfg)
        for x in net_inputs(7, rng):
            x32 = [float(np.float32(v)) for v in x]
            ref = net.activate(x32)
            got = twin.net_eval(x32)
            # where a float64 intermediate leaves float32's range, float32 overflows by design
            if within_float32(net):
                compared += 1
                for a, b in zip(got, ref):
                    assert a == pytest.approx(b, rel=1e-3, abs=1e-3), (c, x)
    assert compared > 100


@pytest.fixture(scope="module")
def paper_genomes(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("paper")
    ini = config_file(tmp)
    cfg = load_neat_config(ini)
    out = []
    for k, g in enumerate(genomes(cfg, seed=31, count=3)):
        f = save(tmp, g, ini, f"p{k}.pkl")
        code, c = export(tmp, f, out_dir=f"o{k}")
        assert code == 0
        code, cf = export(tmp, f, "--fold-affine", out_dir=f"f{k}")
        assert code == 0
        out.append((g, cfg, c, cf))
    return out


def scans(rng):
    max_mm = 5000
    yield [0] * 120
    yield [max_mm] * 120
    yield [contract.LIDAR_NO_RETURN] * 120
    near = [contract.LIDAR_NO_RETURN] * 120
    near[3] = 180
    yield near
    for _ in range(25):
        yield [rng.choice([rng.randrange(0, 6000), contract.LIDAR_NO_RETURN]) for _ in range(120)]


def test_controller_c_equals_twin_and_neat(paper_genomes):
    rng = random.Random(7)
    for g, cfg, c, cf in paper_genomes:
        for path in (c, cf):
            lib = build_shared(path)
            twin = load_twin(path.with_name("controller_twin.py"))
            run_c = c_net(lib, 120, 2)
            net = neat.nn.FeedForwardNetwork.create(g, cfg)
            folded = fold_affine(build_plan(g, cfg))
            A, c0 = np.array(folded.A, dtype=np.float64), np.array(folded.c, dtype=np.float64)
            for scan in scans(rng):
                x = [float(v) for v in contract.scan_to_inputs(np.array(scan), 5000)]
                out_c, out_t = run_c(x), twin.net_eval(x)
                assert bits(out_c) == bits(out_t)
                ref = net.activate(x)
                scale = 1 + np.abs(A) @ np.abs(np.array(x)) + np.abs(c0)
                assert np.all(np.abs(np.array(out_t) - ref) <= 2e-5 * scale), (path, scan[:4])


@pytest.mark.slow
def test_gait_10000_steps_identical(tmp_path):
    """omega and phi0 change every step (a thin genome reading random scans, a swinging heading)."""
    ini = config_file(tmp_path)
    cfg = load_neat_config(ini)
    g = genomes(cfg, seed=41, count=1, keep_connections=300)[0]
    for key in g.nodes:
        g.nodes[key].response = 1.0
    task = None
    for placement in ("all", "head", "travel"):
        from snakeneat.task import load_preset
        task = load_preset("paper").replace(gait={"offset_joints": placement, "offset_scale": 0.3}).to_dict()
        code, c = export(tmp_path, save(tmp_path, g, ini, f"thin-{placement}.pkl", task=task), out_dir=placement)
        assert code == 0
        lib = build_shared(c)
        twin = load_twin(c.with_name("controller_twin.py")).Controller()
        state = CtrlState()
        lib.snake_ctrl_init(ctypes.byref(state))
        rng = random.Random(8)
        omegas, phis = set(), set()
        for step in range(10_000):
            scan = [rng.randrange(0, 5200) for _ in range(120)]
            heading = int(9000 * math.sin(step / 50.0))
            servo = (ctypes.c_int16 * 8)()
            lib.snake_ctrl_step(ctypes.byref(state), (ctypes.c_uint16 * 120)(*scan), ctypes.c_int16(heading), None, servo)
            expected = twin.step(scan, heading)
            assert list(servo) == expected, (placement, step)
            assert bits([state.theta, state.omega, state.phi0]) == bits([twin.theta, twin.omega, twin.phi0])
            if placement == "travel":
                assert bits(list(state.offset)) == bits(twin.offsets), step
            assert all(abs(s) <= contract.SERVO_LIMIT_COUNTS for s in expected)
            omegas.add(round(twin.omega, 3))
            phis.add(round(twin.phi0, 3))
        assert len(omegas) > 20 and len(phis) > 20  # the inputs really moved both


class Goal(ctypes.Structure):
    _fields_ = [("bearing", ctypes.c_int16), ("distance_mm", ctypes.c_uint16), ("head_yaw", ctypes.c_int16)]


@pytest.mark.parametrize("sector_range_m", [5.0, 1.5])
def test_nav_controller_c_equals_twin_and_trainer(tmp_path, sector_range_m):
    """Input set nav: the C, the twin and the trainer's controller give the same servo counts
    and state bits over 3,000 steps of random ranges and goal vectors (every head yaw, so
    every ray rotation, and distances past the goal range), table-driven and folded; with
    the sectors' proximity over the LiDAR's 5 m and over a nearer 1.5 m."""
    from snakeneat.task import load_preset
    from snakeneat.train.neat_controller import NeatController

    task = load_preset("nav").replace(inputs={"sector_range_m": sector_range_m})
    from snakeneat.train.neat_setup import CONFIGS_DIR

    ini = CONFIGS_DIR / "nav.ini"
    cfg = load_neat_config(ini, num_inputs=task.num_inputs)
    g = genomes(cfg, seed=43, count=1)[0]
    f = save(tmp_path, g, ini, "nav.pkl", task=task.to_dict())
    trained = NeatController(g, cfg, task)
    for mode in ((), ("--fold-affine",)):
        code, c = export(tmp_path, f, *mode, out_dir="fold" if mode else "table")
        assert code == 0
        assert f"#define SNAKE_PROXIMITY_RANGE_MM {round(sector_range_m * 1000)}u" in c.read_text()
        lib = build_shared(c)
        twin = load_twin(c.with_name("controller_twin.py")).Controller()
        state = CtrlState()
        lib.snake_ctrl_init(ctypes.byref(state))
        trained.reset()
        rng = random.Random(9)
        phis = set()
        for step in range(3000):
            scan = [rng.choice([rng.randrange(0, 6000), contract.LIDAR_NO_RETURN]) for _ in range(120)]
            goal = (rng.randrange(-31416, 31417), rng.choice([rng.randrange(0, 9000), contract.GOAL_BEYOND]),
                    rng.randrange(-31416, 31417))
            servo = (ctypes.c_int16 * 8)()
            lib.snake_ctrl_step(ctypes.byref(state), (ctypes.c_uint16 * 120)(*scan), ctypes.c_int16(0),
                                ctypes.byref(Goal(*goal)), servo)
            expected = twin.step(scan, 0, goal)
            assert list(servo) == expected, (mode, step)
            assert bits([state.theta, state.omega, state.phi0]) == bits([twin.theta, twin.omega, twin.phi0])
            if mode:  # the trainer runs the folded form
                assert trained.step_counts(np.array(scan, dtype=np.uint16), 0, goal) == expected, step
            phis.add(round(twin.phi0, 2))
        assert len(phis) > 20
    with pytest.raises(ValueError, match="goal vector"):
        twin.step(scan, 0)
