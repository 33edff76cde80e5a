"""The README's first code block is the set-up of a fresh machine, and CI runs its test command."""

import re
import subprocess

import pytest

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


@pytest.mark.parametrize("folder, prefix, main", [("", "make", {"demo", "test"}),
                                                  ("firmware", "make -C firmware", {"mcu", "mcu-test", "check"})])
def test_make_help_lists_targets_the_makefile_has(folder, prefix, main):
    """`make help` prints the Makefile's own list; every target it names is one of the file's."""
    shown = subprocess.run(["make", "-s", "-C", str(ROOT / folder), "help"], capture_output=True, text=True, check=True).stdout
    listed = set(re.findall(rf"^{re.escape(prefix)} ([a-z-]+)", shown, re.M))
    phony = set(re.search(r"^\.PHONY:(.*)$", (ROOT / folder / "Makefile").read_text(), re.M).group(1).split())
    assert main | {"help"} <= listed <= phony, (listed, phony)


def test_get_started_runs_as_written(tmp_path):
    """The README's "Get started" commands, run in their order as a newcomer would, in a
    folder holding the checkout's firmware, configs and virtualenv: the one recipe cut to one
    generation of one start and the SIL episode to 40 steps, nothing else changed. What one
    step writes must be what the next reads."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    section = (ROOT / "README.md").read_text().split("## Get started\n")[1].split("\n## ")[0]
    commands = [line for lang, block in re.findall(r"^```(\w*)\n(.*?)^```$", section, re.S | re.M)
                if not lang for line in block.splitlines() if line.strip()]  # not the ```c block
    assert [c.split()[0] for c in commands] == [".venv/bin/snake-train", ".venv/bin/snake-export", "make",
                                                ".venv/bin/snake-sil"], commands
    shutil.copytree(ROOT / "firmware", tmp_path / "firmware", ignore=shutil.ignore_patterns("build"))
    (tmp_path / ".venv").symlink_to(Path(sys.executable).parents[1])
    (tmp_path / "train").symlink_to(ROOT / "train")
    recipe = (ROOT / "recipes" / "quick.toml").read_text()
    small = re.sub(r"^generations = \d+", "generations = 1", recipe, flags=re.M)
    small = re.sub(r"^starts = 6$", "starts = 1", small, flags=re.M)
    small = re.sub(r"^starts = 10$", "starts = 2", small, flags=re.M)
    small = re.sub(r"^layouts = 5$", "layouts = 1", small, flags=re.M)
    assert small.count("= 1\n") >= 4, small
    (tmp_path / "recipes").mkdir()
    (tmp_path / "recipes" / "quick.toml").write_text(small)
    commands[-1] += " --max-steps 40"
    for command in commands:
        r = subprocess.run(command, shell=True, cwd=tmp_path, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, f"{command}\n{r.stderr[-2000:]}"
    report = dict(line.split(None, 1) for line in r.stdout.splitlines())  # snake-sil's report on stdout
    assert report["steps"] == "40" and report["firmware_exit_code"] == "0", r.stdout
