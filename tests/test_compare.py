"""snake-eval compare: the side-by-side table of learners, read from their records."""

import json

import pytest

from conftest import ROOT, run_cli
from snakeneat import genome_io
from snakeneat.export.plan import build_plan

pytestmark = pytest.mark.slow  # a real protocol run


@pytest.fixture(scope="module")
def protocol_run(tmp_path_factory):
    """A real protocol run of models/nav and the gap follower, 3 episodes each."""
    out = tmp_path_factory.mktemp("protocol")
    r = run_cli("snake-eval", "protocol", "models/nav/best.pkl", "gap", "--starts", "1", "--layouts", "1",
                "--conditions", "nominal,layouts,loss-5%", "--workers", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr[-500:]
    return out / "protocol.json"


def learners_file(tmp_path, protocol, extra: str = "") -> str:
    path = tmp_path / "learners.toml"
    path.write_text(f'''
[[learner]]
name = "NEAT"
controller = "models/nav/best.pkl"
protocol = "{protocol}"
control_steps = 1234567
wall_s = 600
training = "stated for the test"
mcu = "models/nav/mcu.json"
{extra}
[[learner]]
name = "gap"
controller = "gap"
protocol = "{protocol}"
''')
    return str(path)


def test_every_figure_comes_from_its_record(tmp_path, protocol_run):
    out = tmp_path / "table.md"
    r = run_cli("snake-eval", "compare", learners_file(tmp_path, protocol_run), "--out", str(out))
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.with_suffix(".json").read_text())
    rows = {(row["controller"], row["condition"]): row for row in json.loads(protocol_run.read_text())["rows"]}
    neat, gap = doc["learners"]
    for cond in ("nominal", "layouts", "loss-5%"):
        assert neat["rows"][cond] == rows[("models/nav/best.pkl", cond)]
        assert gap["rows"][cond] == rows[("gap", cond)]
    genome, cfg, *_ = genome_io.load_controller(ROOT / "models/nav/best.pkl")
    mcu = json.loads((ROOT / "models/nav/mcu.json").read_text())["table"]
    assert neat["parameters"] == build_plan(genome, cfg).parameters
    assert (neat["flash_bytes"], neat["step_instructions"]) == (mcu["flash_bytes"], mcu["instructions"]["controller_step"])
    assert (neat["control_steps"], neat["wall_s"]) == (1234567, 600)
    assert gap["parameters"] is None and gap["flash_bytes"] is None  # a baseline: nothing trained, nothing exported
    text = out.read_text()
    nominal = rows[("models/nav/best.pkl", "nominal")]
    assert f"| NEAT | {100 * nominal['success_rate']:.1f}% (" in text and "| 1.23 M | 10 min |" in text
    assert "| NEAT (the paper's Table III) |" in text and "4,897" in text  # the paper's rows, labelled


@pytest.mark.parametrize("extra,message", [
    ('in_protocol = "models/elsewhere.pkl"', "has no nominal, layouts, loss-5% row of 'models/elsewhere.pkl'"),
    ('colour = "red"', "unknown key 'colour'"),
    ('run = "models/nav/best.json"', "records no control_steps"),
])
def test_a_bad_entry_is_one_line_naming_the_file_and_the_entry(tmp_path, protocol_run, extra, message):
    out = tmp_path / "table.md"
    r = run_cli("snake-eval", "compare", learners_file(tmp_path, protocol_run, extra), "--out", str(out))
    assert r.returncode == 2
    err = [line for line in r.stderr.splitlines() if line.startswith("snake-eval compare")]
    assert len(err) == 1 and "learner 1" in err[0] and message in err[0], r.stderr
    assert not out.exists()  # nothing half-written


def test_stated_training_figures_need_their_source(tmp_path, protocol_run):
    path = tmp_path / "l.toml"
    path.write_text(f'[[learner]]\nname = "x"\ncontroller = "gap"\nprotocol = "{protocol_run}"\ncontrol_steps = 5\n')
    r = run_cli("snake-eval", "compare", str(path), "--out", str(tmp_path / "t.md"))
    assert r.returncode == 2 and "need a training key" in r.stderr


def test_the_committed_table_is_the_committed_records(tmp_path):
    """docs/learners.md is what models/learners.toml's records give today (no protocol run: they are committed)."""
    out = tmp_path / "learners.md"
    r = run_cli("snake-eval", "compare", "models/learners.toml", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert out.read_text() == (ROOT / "docs/learners.md").read_text()


def test_the_readme_shows_the_committed_table():
    table = [line for line in (ROOT / "docs/learners.md").read_text().splitlines() if line.startswith("|")]
    assert "\n".join(table) in (ROOT / "README.md").read_text()
