"""The exported float32 math (exp, tanh, sin, log) against Python's math, by property.

Bounds (float32 ulp of the true value, or absolute where the value crosses zero):
exp within 4 ulp on [-87, 88]; log within 2 ulp on [1e-7, 3e38]; tanh within 3e-7 absolute
on [-20, 20]; sin within 3e-7 absolute on [-300, 300]. The C computes the same bits
(tests/test_export_parity.py).
"""

import math
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from exporting import config_file, export, genomes, load_twin, save
from snakeneat.neat_config import load_neat_config


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


@pytest.fixture(scope="module")
def twin(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("math")
    ini = config_file(tmp, inputs=4, outputs=2, everything=True)
    cfg = load_neat_config(ini, controller_shape=False)
    g = genomes(cfg, seed=2, count=1, every_function=True)[0]
    g.nodes[0].activation = "softplus"  # needs exp and log
    g.nodes[1].activation = "sin"
    code, c = export(tmp, save(tmp, g, ini), "--net-only")
    assert code == 0
    mod = load_twin(c.with_name("controller_twin.py"))
    assert all(hasattr(mod, f) for f in ("expf", "logf", "sinf"))
    return mod


def ulp(x):
    x = abs(f32(x))
    b = struct.unpack("<I", struct.pack("<f", x))[0]
    return struct.unpack("<f", struct.pack("<I", b + 1))[0] - x


def floats(lo, hi):
    return st.floats(f32(lo), f32(hi), allow_nan=False, width=32)


@settings(max_examples=3000, deadline=None)
@given(floats(-87.0, 88.0))
def test_exp(twin, x):
    assert abs(twin.expf(x) - math.exp(x)) <= 4 * ulp(math.exp(x))


@settings(max_examples=3000, deadline=None)
@given(floats(1e-7, 3e38))
def test_log(twin, x):
    assert abs(twin.logf(x) - math.log(x)) <= 2 * ulp(math.log(x)) + 1e-12


@pytest.mark.slow
def test_tanh_and_sin_are_exported_for_controllers(tmp_path):
    ini = config_file(tmp_path)
    cfg = load_neat_config(ini)
    code, c = export(tmp_path, save(tmp_path, genomes(cfg, seed=1, count=1)[0], ini))
    assert code == 0
    mod = load_twin(c.with_name("controller_twin.py"))

    @settings(max_examples=3000, deadline=None)
    @given(floats(-20.0, 20.0))
    def tanh_ok(x):
        assert abs(mod.tanhf(x) - math.tanh(x)) <= 3e-7

    @settings(max_examples=3000, deadline=None)
    @given(floats(-300.0, 300.0))
    def sin_ok(x):
        assert abs(mod.sinf(x) - math.sin(x)) <= 3e-7

    tanh_ok()
    sin_ok()
    assert mod.expf(-100.0) == 0.0 and mod.tanhf(50.0) == 1.0 and math.isnan(mod.sinf(math.inf))
