"""The firmware's C unit tests under ASan and UBSan (make -C firmware check): the application
core through a fake port (firmware/tests/test_snake_app.c: reordered, late, duplicate and
malformed frames, lost segments and goal vectors, late ticks, failed sends) and the PIL
image's SLCAN codec (firmware/tests/test_slcan.c: commands, frames, and a seeded random
driver of a million bytes)."""

import subprocess

from conftest import ROOT, builds_in_firmware_tree

pytestmark = builds_in_firmware_tree


def test_core_unit_tests_pass():
    r = subprocess.run(["make", "-s", "-C", str(ROOT / "firmware"), "check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "snake_app core: all passed (0 failed checks)" in r.stdout
    assert "slcan: all passed (0 failed checks)" in r.stdout
    import re
    fuzz = re.search(r"fuzz: (\d+) lines \((\d+) valid frames\), (\d+) bytes, (\d+) malformed, 0 crashes", r.stdout)
    assert fuzz, r.stdout  # the fuzz driver ran to its end
    lines, valid, nbytes, malformed = (int(v) for v in fuzz.groups())
    assert nbytes >= 1_000_000 and 0 < valid < lines and 0 < malformed < lines  # a million bytes of both kinds
