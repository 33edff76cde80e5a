"""The README's first code block is the set-up of a fresh machine, and CI runs its test command."""

import re

from conftest import ROOT


def first_block():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```\n(.*?)```", text, re.S).group(1)
    return [line for line in block.splitlines() if line.strip()]


def test_two_commands_main_job_then_tests():
    commands = first_block()
    assert len(commands) == 2
    assert commands[1].startswith("make test")


def test_ci_runs_exactly_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert ci[-1].strip() == first_block()[1]
    assert any("apt-get update" in line for line in ci)


def test_makefile_targets_build_their_own_venv():
    make = (ROOT / "Makefile").read_text()
    for target in ("demo:", "test:"):
        assert re.search(rf"^{target} \$\(STAMP\)", make, re.M)
