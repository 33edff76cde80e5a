"""The application core's C unit tests (firmware/tests/test_snake_app.c) through a fake port,
under ASan and UBSan: reordered, late, duplicate and malformed frames, lost segments and
goal vectors, late ticks, failed sends."""

import subprocess

from conftest import ROOT


def test_core_unit_tests_pass():
    r = subprocess.run(["make", "-s", "-C", str(ROOT / "firmware"), "check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "all passed (0 failed checks)" in r.stdout
