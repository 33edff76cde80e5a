"""Static analysis is part of the suite: ruff (lint, import order) and mypy over the Python
(strict on snakeneat/'s shared modules; pyproject.toml), cppcheck over firmware/ and over the
generated C in each of its forms, float and int8 (firmware/cppcheck.suppress). Zero findings."""

import shutil
import subprocess
import sys

import pytest

from conftest import BIN, ROOT
from exporting import export


def _tool(name):
    exe = BIN / name
    return str(exe) if exe.exists() else shutil.which(name)


@pytest.mark.skipif(_tool("ruff") is None, reason="needs ruff (pip install -e '.[test]')")
def test_ruff_finds_nothing():
    r = subprocess.run([_tool("ruff"), "check", "."], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.slow
@pytest.mark.skipif(_tool("mypy") is None, reason="needs mypy (pip install -e '.[test]')")
def test_mypy_finds_nothing():
    r = subprocess.run([sys.executable, "-m", "mypy"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.skipif(shutil.which("cppcheck") is None, reason="needs cppcheck (apt-get install cppcheck)")
@pytest.mark.parametrize("form", ["shipped", "table", "folded", "int8", "int8-mlp"])
def test_cppcheck_finds_nothing(tmp_path, form):
    ctrl = "generated"
    if form != "shipped":  # the folded form of an affine nav genome (models/nav's stage 2); int8 of NEAT's and of a PPO MLP
        model = ROOT / "models" / {"folded": "nav/stage2/best.pkl", "int8-mlp": "ppo-robust-contact/best.json"}.get(
            form, "nav/best.pkl")
        args = {"folded": ["--fold-affine"], "int8": ["--quantize", "int8"], "int8-mlp": ["--quantize", "int8"]}.get(form, [])
        code, c = export(tmp_path, model, *args, out_dir=form)
        assert code == 0
        ctrl = str(c.parent)
    r = subprocess.run(["make", "-s", "-C", str(ROOT / "firmware"), "lint", f"CTRL={ctrl}"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
